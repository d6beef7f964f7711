/*
 * cmd_uq.c -- `sidetrack uq`: propagate the [uncertain] distributions of a
 * problem at one design (the model values after --set) and report the
 * statistics of every metric.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char *const stat_cols[] = {"mean", "std", "min", "p05", "p50", "p90", "p95", "max"};
#define NCOLS (sizeof stat_cols / sizeof stat_cols[0])

static void print_summary(FILE *f, const sidetrack_problem pb, const sidetrack_uq uq,
                          const sidetrack_uq_result *r, const char *journal) {
  const sidetrack_uq_options *o = sidetrack_uq_options_of(uq);
  fprintf(f, "\nsidetrack uq %s: %zu %s samples (seed %lu) of", sidetrack_problem_path(pb), r->nsamples,
          sidetrack_sampling_name(o->sampling), o->seed);
  for (size_t k = 0; k < r->nuncertain; k++)
    fprintf(f, " %s", sidetrack_uq_key(uq, sidetrack_uq_nkeys(uq) - r->nuncertain + k));
  fprintf(f, "\n  %-20s %12s", "metric", "nominal");
  for (size_t c = 0; c < NCOLS; c++) fprintf(f, " %12s", stat_cols[c]);
  fputc('\n', f);
  for (size_t m = 0; m < r->nmetrics; m++) {
    fprintf(f, "  %-20s %12.6g", sidetrack_metric_name(m), r->nominal_ok ? r->nominal[m] : NAN);
    double lo = NAN, hi = NAN;
    sidetrack_uq_stat(r, m, "min", &lo);
    sidetrack_uq_stat(r, m, "max", &hi);
    if (sidetrack_is_constant(lo, hi)) { /* rounding noise is not uncertainty */
      fprintf(f, "  constant over the samples (range %.2g, below %g of the value)\n", hi - lo,
              SIDETRACK_CONSTANT_RTOL);
      continue;
    }
    for (size_t c = 0; c < NCOLS; c++) {
      double v = NAN;
      sidetrack_uq_stat(r, m, stat_cols[c], &v);
      fprintf(f, " %12.6g", v);
    }
    fputc('\n', f);
  }
  size_t nc = sidetrack_problem_nconstraints(pb);
  if (nc > 0) {
    fprintf(f, "\n  %-26s %4s %10s %14s %s\n", "constraint", "", "bound", "value", "ok   samples violating");
    for (size_t i = 0; i < nc; i++) {
      const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
      int base = -1;
      sidetrack_metric_parse(c->metric, &base, NULL, 0);
      const char *dot = strchr(c->metric, '.');
      double v = NAN;
      if (dot)
        sidetrack_uq_stat(r, (size_t)base, dot + 1, &v);
      else if (r->nominal_ok)
        v = r->nominal[base];
      long viol = 0, nok = 0;
      for (size_t s = 0; s < r->nsamples; s++) {
        if (r->status[s] != SIDETRACK_EVAL_OK) continue;
        double x = r->metrics[s * r->nmetrics + (size_t)base];
        nok++;
        viol += c->op == SIDETRACK_LE ? x > c->bound : x < c->bound;
      }
      int ok = c->op == SIDETRACK_LE ? v <= c->bound : v >= c->bound;
      fprintf(f, "  %-26s %4s %10.6g %14.8g %-4s %ld of %ld (%s)\n", c->metric, sidetrack_op_name(c->op),
              c->bound, v, ok ? "yes" : "NO", viol, nok, dot ? "of the base metric" : "nominal value shown");
    }
  }
  fprintf(f, "\n  %ld evaluations (%ld %s, %ld failed; %ld failed samples), %.2f s\n", r->evaluations,
          r->cached_evaluations, cli_cached_words(), r->failed_evaluations, r->failed_samples, r->wall_s);
  fprintf(f, "  journal %s\n", journal);
}

extern const cli_command cli_cmd_uq;

enum { OPT_SAMPLES = CLI_OPT_COMMAND, OPT_SAMPLING, OPT_PLOT };

static const cli_option options[] = {
    {"samples", 0, OPT_SAMPLES, "N", "sample count (default: the problem's [uncertain] samples, 32)"},
    {"sampling", 0, OPT_SAMPLING, "sobol|lhs|random", "sobol (default), lhs or random"},
    {"seed", 0, CLI_OPT_SEED, "S", "seed of the sample set (default: the problem's seed, 1)"},
    CLI_OPTION_SET,
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    {"journal", 0, CLI_OPT_JOURNAL, "FILE",
     "SQLite journal of the samples' simulations, shared with robust optimise runs\n(default "
     "NAME.journal.sqlite beside --json, else in the working directory)"},
    CLI_OPTION_RESUME,
    {"json", 0, CLI_OPT_JSON, "PATH|-", "the statistics and every sample as JSON"},
    {"plot", 0, OPT_PLOT, "DIR", "histogram and empirical CDF of every metric (PNG, SVG)"},
    CLI_OPTION_QUIET,
    CLI_OPTION_HELP,
    {0},
};

static int cmd_uq(int argc, char **argv) {
  const char *json = NULL, *journal = NULL, *plot = NULL, *sampling = NULL;
  unsigned long long samples = 0, seed = 0, jobs = 0;
  int have_seed = 0, resume = 0, quiet = 0;
  char msg[2048];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_uq, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    long v = 0;
    if (o == OPT_SAMPLES) {
      if (cli_long_arg("--samples", arg, 2, 100000, &v)) /* the study's own range (a spread needs 2) */
        cp.stop = EXIT_USAGE;
      else
        samples = (unsigned long long)v;
    } else if (o == OPT_SAMPLING)
      sampling = arg;
    else if (o == OPT_PLOT && !cli_path_arg("--plot", arg, 0))
      plot = arg;
    else if (o == OPT_PLOT)
      cp.stop = EXIT_USAGE;
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  const char *problem = cp.pos[0];
  json = cp.common.json, journal = cp.common.journal;
  jobs = cp.common.jobs > 0 ? (unsigned long long)cp.common.jobs : 0;
  resume = cp.common.resume, quiet = cp.common.quiet;
  if (cp.common.have_seed) seed = cp.common.seed, have_seed = 1;

  int rank = 0, nranks = 1;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_uq uq = NULL;
  int code = load_problem(pb, problem, &cp.common, 1);
  if (code) goto done;
  if (sidetrack_problem_nuncertain(pb) == 0) {
    snprintf(msg, sizeof msg, "%s: no [uncertain] section: nothing to propagate", problem);
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  sidetrack_uq_options uo = *sidetrack_problem_uq_options(pb);
  if (samples) uo.samples = (long)samples;
  if (have_seed) uo.seed = (unsigned long)seed;
  if (sampling) {
    char why[256];
    if (sidetrack_sampling_parse(sampling, &uo.sampling) != SIDETRACK_OK) {
      snprintf(why, sizeof why, "--sampling %s: not sobol, lhs or random", sampling);
      code = cli_fail(EXIT_USAGE, why);
      goto done;
    }
  }
  if (sidetrack_uq_options_validate(&uo, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  {
    /* every sample and the nominal point: its values, the base metrics
     * twice (the batch's and the study's), status and reason; the --json
     * tree holds every sample */
    double nu = (double)sidetrack_problem_nuncertain(pb), nb = (double)sidetrack_metric_count();
    double per = 8.0 * (nu + 2 * nb) + 32 + (json ? STUDY_JSON_BYTES * (nu + nb) : 0);
    if (cli_check_memory((double)uo.samples + 1, per, 0, "samples", "--samples", msg, sizeof msg) != 0) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
  }
  char jpath[4096], myjournal[4200];
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    default_journal(problem, json, jpath, sizeof jpath);
  cli_note_journal(jpath);
  if (probe_journal(journal, msg, sizeof msg) != 0 || probe_journal_path(jpath, msg, sizeof msg) != 0 ||
      (json && probe_file(json, msg, sizeof msg) != 0) || (plot && probe_dir(plot, msg, sizeof msg) != 0)) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  uq = sidetrack_uq_create(pb);
  if (!uq || sidetrack_uq_set_options(uq, &uo) != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, uq ? sidetrack_uq_errmsg(uq) : "cannot create the uq study");
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  cli_mpi_begin(&rank, &nranks);
  cli_rank_journal(jpath, rank, myjournal, sizeof myjournal);
  sidetrack_uq_set_jobs(uq, (int)jobs);
  sidetrack_uq_set_journal(uq, myjournal, resume);
  if (resume && rank > 0) sidetrack_uq_set_journal_seed(uq, jpath); /* the earlier run's merged rows */
  if (nranks > 1) sidetrack_uq_set_ranks(uq, rank, nranks, cli_mpi_allgather, NULL);
  progress_state ps;
  progress_begin(&ps, quiet, rank);
  sidetrack_uq_set_progress(uq, on_progress, &ps);
  /* Ctrl-C, SIGTERM, SIGHUP: main.c's cli_install_signals() handler calls
   * sidetrack_interrupt(): the batch under the study stops within a step */
  sidetrack_uq_result res;
  sidetrack_status st = sidetrack_uq_run(uq, NULL, &res);
  progress_end(&ps);
  if (cli_mpi_any(st != SIDETRACK_OK)) {
    snprintf(msg, sizeof msg, "%s: %s", problem,
             st != SIDETRACK_OK ? sidetrack_uq_errmsg(uq) : "another rank failed");
    code = cli_fail(st == SIDETRACK_EIO || st == SIDETRACK_EINVAL ? EXIT_USAGE : EXIT_FAIL, msg);
    goto done;
  }
  if (res.stopped) {
    code = cli_fail(cli_interrupt_code(),
                    "interrupted: the journal keeps every finished sample; rerun with --resume");
    goto done;
  }
  if (rank == 0) {
    int json_stdout = json && strcmp(json, "-") == 0;
    if (json && sidetrack_write_uq_json(json, pb, uq, &res, msg, sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    if (plot && sidetrack_write_uq_plots(plot, pb, &res, msg, sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    print_summary(json_stdout ? stderr : stdout, pb, uq, &res, jpath);
    if (!res.nominal_ok || res.failed_samples == (long)res.nsamples)
      code = cli_fail(EXIT_FAIL, !res.nominal_ok ? "the nominal model failed" : "every sample failed");
    else if (res.failed_samples > 0)
      fprintf(stderr, "sidetrack: warning: %ld of %zu samples failed (statistics are over the others)\n",
              res.failed_samples, res.nsamples);
  }
  if (nranks > 1) {
    /* every rank closes its journal (destroy), then rank 0 merges them
     * into the problem's robust journal (the uq batch's digest and keys) */
    cli_journal_id id;
    (void)cli_problem_journal_id(pb, &id); /* a uq of pb exists: it cannot fail */
    sidetrack_uq_destroy(uq);
    uq = NULL;
    if (cli_merge_after_run(jpath, rank, nranks, &id, msg, sizeof msg) != 0) code = cli_fail(EXIT_USAGE, msg);
  }
done:
  sidetrack_uq_destroy(uq);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_uq = {
    "uq",
    NULL,
    "PROBLEM",
    "propagate the [uncertain] parameters at one design: statistics of every metric",
    "Evaluates PROBLEM at one design -- its model values, the [design] keys\n"
    "included, after --set -- on the sample set of its [uncertain] section (plus\n"
    "the nominal model) and prints the statistics of every metric (mean, std, min,\n"
    "max, percentiles, a 95 % interval of the mean). The samples' simulations go to\n"
    "the journal; under mpirun the samples are spread over the ranks.\n"
    "A distribution is uniform(LOWER, UPPER), triangular(LOWER, MODE, UPPER),\n"
    "normal(MEAN, SD [, LO, HI]) or lognormal(MEDIAN, LOG_SD [, LO, HI]); every\n"
    "value it can give must be a valid model value, so a normal or lognormal of a\n"
    "key with a bounded range needs its truncation to [LO, HI] (the key's unit).",
    options,
    "sidetrack uq problems/robust-min-overcut.ini --json uq.json --plot uq\n"
    "sidetrack uq problems/robust-min-overcut.ini --samples 64 --sampling lhs",
    "0 ok\n"
    "1 the nominal model or every sample failed\n"
    "2 bad input (problem file, [uncertain], options, output paths)\n"
    "130 interrupted (the journal is kept, --resume continues)",
    cmd_uq,
};
