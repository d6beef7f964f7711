/*
 * cmd_sensitivity.c -- `sidetrack sensitivity`: Morris screening or Sobol'
 * indices of the [design] factors, of the [uncertain] parameters (on their
 * distributions, sidetrack_uncertain_factor) or of both, evaluated on the
 * batch evaluator. With [design] factors the outputs may be statistics over
 * the [uncertain] samples (each point then is a design on the samples).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void print_table(FILE *f, const sidetrack_problem pb, const char *problem, const char *const *factors,
                        const size_t *mi, const sidetrack_sa_result *r, double wall, long cached,
                        int nranks) {
  int sobol = r->method == SIDETRACK_SOBOL;
  size_t k = r->nfactors;
  fprintf(f,
          "sidetrack sensitivity %s: %s, %zu factors, %ld evaluations (%ld %s, %ld failed), "
          "%.2f s, %d rank(s)\n",
          problem, sobol ? "Sobol'" : "Morris", k, r->evaluations, cached, cli_cached_words(),
          r->failed_evaluations, wall, nranks);
  int stats = 0;
  for (size_t m = 0; m < r->nmetrics; m++) stats |= mi[m] >= sidetrack_metric_count();
  if (stats)
    fprintf(f,
            "  statistics over %ld [uncertain] samples: each point is %ld evaluations (nominal + samples)\n",
            sidetrack_problem_uq_options(pb)->samples, sidetrack_problem_uq_options(pb)->samples + 1);
  for (size_t m = 0; m < r->nmetrics; m++) {
    if (r->index[m * k].constant) { /* the same words for either method */
      fprintf(f, "\n  %s: constant (its variation is below %g of its magnitude: no effect to analyse)\n",
              sidetrack_study_metric_name(pb, mi[m]), SIDETRACK_CONSTANT_RTOL);
      continue;
    }
    fprintf(f, "\n  %s\n", sidetrack_study_metric_name(pb, mi[m]));
    if (sobol)
      fprintf(f, "    %-28s %10s %10s %10s %10s\n", "factor", "S1", "+-", "ST", "+-");
    else
      fprintf(f, "    %-28s %12s %12s %12s %12s\n", "factor", "mu", "mu*", "sigma", "mu* +-");
    for (size_t i = 0; i < k; i++) {
      const sidetrack_sa_index *e = &r->index[m * k + i];
      if (sobol)
        fprintf(f, "    %-28s %10.4f %10.4f %10.4f %10.4f%s\n", factors[e->factor], e->S1, e->S1_conf, e->ST,
                e->ST_conf, e->wide ? "  *" : "");
      else
        fprintf(f, "    %-28s %12.5g %12.5g %12.5g %12.5g%s\n", factors[e->factor], e->mu, e->mu_star,
                e->sigma, e->mu_star_conf, e->wide ? "  *" : "");
    }
  }
}

typedef struct {
  progress_state ps;
  long failed;
} sa_progress;

static void on_row(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                   int feasible) {
  sa_progress *sp = ud;
  (void)best, (void)feasible;
  if (ev->status != SIDETRACK_EVAL_OK) sp->failed++;
  char text[48];
  snprintf(text, sizeof text, "%ld failed", sp->failed);
  progress_line(&sp->ps, done, limit, 0, text);
}

/* Run the study with the progress line; every rank learns whether any rank
 * failed or was stopped; rank 0 merges the ranks' journals. 0, or the exit
 * status with msg set (2: bad input or journal, 1: evaluation plumbing or
 * the analysis failed, 130: stopped). */
static int run_sensitivity(sidetrack_sensitivity s, const char *journal, int quiet, int rank, int nranks,
                           sidetrack_batch_result *res, char *msg, size_t msglen) {
  sa_progress sp;
  memset(&sp, 0, sizeof sp);
  progress_begin(&sp.ps, quiet, rank);
  sidetrack_sensitivity_set_progress(s, on_row, &sp);
  /* Ctrl-C, SIGTERM, SIGHUP: main.c's cli_install_signals() handler calls
   * sidetrack_interrupt(), which stops the rows under way within a step
   * and the batch after them (unfinished rows are not journaled) */
  sidetrack_status st = sidetrack_sensitivity_run(s, res);
  progress_end(&sp.ps);
  int bad = st != SIDETRACK_OK, stopped = res->stopped;
  int anybad = cli_mpi_any(bad), anystop = cli_mpi_any(stopped);
  if (anybad) {
    snprintf(msg, msglen, "%s", bad ? sidetrack_sensitivity_errmsg(s) : "another rank failed");
    if (!msg[0]) snprintf(msg, msglen, "%s", sidetrack_strerror(st)); /* never "no reason given" */
    return st == SIDETRACK_EIO || st == SIDETRACK_EINVAL || !bad ? EXIT_USAGE : EXIT_FAIL;
  }
  if (rank == 0 && nranks > 1 && journal && journal[0] &&
      cli_merge_rank_journals_into(sidetrack_sensitivity_batch(s), journal, nranks, msg, msglen) != 0)
    fprintf(stderr, "sidetrack: warning: merging the rank journals: %s\n", msg);
  if (anystop) {
    /* points, not simulations (a robust point is many): the rows that
     * finished here (another rank's rows are not counted) */
    const sidetrack_eval_status *status = sidetrack_sensitivity_status(s);
    size_t finished = 0, n = sidetrack_sensitivity_npoints(s);
    for (size_t p = 0; status && p < n; p++) finished += status[p] != SIDETRACK_EVAL_SKIPPED;
    snprintf(
        msg, msglen,
        "interrupted after %zu of %zu points (%ld simulations): the journal keeps every finished one; rerun "
        "with --resume",
        finished, n, res->evaluations);
    return cli_interrupt_code();
  }
  return 0;
}

extern const cli_command cli_cmd_sensitivity;

enum {
  OPT_METHOD = CLI_OPT_COMMAND,
  OPT_TRAJ,
  OPT_LEVELS,
  OPT_SAMPLES,
  OPT_METRICS,
  OPT_CSV,
  OPT_PLOT,
  OPT_FACTORS
};

enum { FACTORS_DESIGN = 1, FACTORS_UNCERTAIN = 2, FACTORS_ALL = 3 };

static const cli_option options[] = {
    {"method", 0, OPT_METHOD, "morris|sobol",
     "morris: elementary effects (default; R (k + 1) evaluations); sobol: S1\n(Saltelli 2010) and ST (Jansen "
     "1999) indices, N (k + 2) evaluations"},
    {"trajectories", 0, OPT_TRAJ, "R",
     "Morris trajectories (10), chosen among max(10 R, 50) for spread (Campolongo\net al. 2007)"},
    {"levels", 0, OPT_LEVELS, "P", "Morris grid levels, even (4)"},
    {"samples", 0, OPT_SAMPLES, "N", "Sobol' base points (256)"},
    {"factors", 0, OPT_FACTORS, "design|uncertain|all",
     "design: the [design] variables, uniform over their bounds (default);\nuncertain: the [uncertain] "
     "parameters over their distributions (normal and\nlognormal cut at 0.1 % and 99.9 %), the design at its "
     "model values; all: both"},
    {"metrics", 0, OPT_METRICS, "METRIC,...",
     "the metrics to analyse (default: all); with --factors design also\nstatistics over the [uncertain] "
     "samples, e.g. overcut_mm.p90"},
    CLI_OPTION_SET,
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    {"journal", 0, CLI_OPT_JOURNAL, "FILE",
     "SQLite journal (default NAME.sensitivity.journal.sqlite; a sweep's journal\nwith --resume reuses its "
     "points: same keys, same order)"},
    CLI_OPTION_RESUME,
    CLI_OPTION_JSON,
    {"csv", 0, OPT_CSV, "PATH|-", "the indices, one row per metric and factor"},
    {"plot", 0, OPT_PLOT, "DIR", "morris_METRIC (mu* against sigma) or sobol_METRIC (S1/ST bars)"},
    CLI_OPTION_QUIET,
    {"seed", 0, CLI_OPT_SEED, "S", "Morris trajectories and the bootstrap (1)"},
    CLI_OPTION_HELP,
    {0},
};

static int cmd_sensitivity(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *csv = NULL, *plot = NULL, *journal = NULL, *metric_list = NULL;
  long jobs = 0, v = 0;
  int resume = 0, quiet = 0, code = 0, which = FACTORS_DESIGN;
  char msg[2048];
  sidetrack_sa_options so;
  sidetrack_sa_options_preset(&so, "default");
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_sensitivity, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    if (o == OPT_METHOD) {
      if (sidetrack_sa_method_parse(arg, &so.method) != SIDETRACK_OK) {
        snprintf(msg, sizeof msg, "--method %s: expected morris or sobol", arg);
        cp.stop = cli_fail(EXIT_USAGE, msg);
      }
    } else if (o == OPT_TRAJ) {
      if (study_parse_long("--trajectories", arg, 2, 100000, &v, msg, sizeof msg))
        cp.stop = cli_fail(EXIT_USAGE, msg);
      so.trajectories = (int)v;
    } else if (o == OPT_LEVELS) {
      if (study_parse_long("--levels", arg, 2, 1000, &v, msg, sizeof msg) ||
          (v % 2 != 0 && snprintf(msg, sizeof msg, "--levels %s: expected an even number", arg)))
        cp.stop = cli_fail(EXIT_USAGE, msg);
      so.levels = (int)v;
    } else if (o == OPT_SAMPLES) {
      if (study_parse_long("--samples", arg, 2, 10000000, &v, msg, sizeof msg))
        cp.stop = cli_fail(EXIT_USAGE, msg);
      so.samples = v;
    } else if (o == OPT_FACTORS) {
      which = strcmp(arg, "design") == 0      ? FACTORS_DESIGN
              : strcmp(arg, "uncertain") == 0 ? FACTORS_UNCERTAIN
              : strcmp(arg, "all") == 0       ? FACTORS_ALL
                                              : 0;
      if (!which) {
        snprintf(msg, sizeof msg, "--factors %s: expected design, uncertain or all", arg);
        cp.stop = cli_fail(EXIT_USAGE, msg);
      }
    } else if (o == OPT_METRICS)
      metric_list = arg;
    else if (o == OPT_CSV && !cli_path_arg("--csv", arg, 1))
      csv = arg;
    else if (o == OPT_PLOT && !cli_path_arg("--plot", arg, 0))
      plot = arg;
    else if (o == OPT_CSV || o == OPT_PLOT)
      cp.stop = EXIT_USAGE;
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  problem = cp.pos[0], json = cp.common.json, journal = cp.common.journal;
  jobs = cp.common.jobs, resume = cp.common.resume, quiet = cp.common.quiet;
  if (cp.common.have_seed) so.seed = cp.common.seed;

  int rank = 0, nranks = 1;
  cli_mpi_begin(&rank, &nranks);
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_sensitivity s = NULL;
  size_t nsel = 0, sel[SIDETRACK_MAX_METRICS];
  char jpath[4096] = "";

  if (!pb) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if ((code = load_problem(pb, problem, &cp.common, 0)) != 0) goto done;
  if (!(s = sidetrack_sensitivity_create(pb))) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if (sidetrack_sensitivity_set_factors(s, (sidetrack_sa_factors)which) != SIDETRACK_OK) {
    /* the handle's reason, with the option that chose the factors */
    int none_design = (which & FACTORS_DESIGN) && sidetrack_problem_ndesign(pb) == 0;
    int none_unc = !none_design && (which & FACTORS_UNCERTAIN) && sidetrack_problem_nuncertain(pb) == 0;
    if (none_design)
      snprintf(msg, sizeof msg, "%s: %s%s", problem, sidetrack_sensitivity_errmsg(s),
               which == FACTORS_DESIGN ? " (or --factors uncertain)" : "");
    else if (none_unc)
      snprintf(msg, sizeof msg, "%s: --factors %s: %s", problem, which == FACTORS_ALL ? "all" : "uncertain",
               sidetrack_sensitivity_errmsg(s));
    else
      snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_sensitivity_errmsg(s));
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  size_t k = sidetrack_sensitivity_nfactors(s);
  const char *const *factors = sidetrack_sensitivity_factors(s);
  /* statistics over the samples are outputs only while the samples are not
   * themselves the factors */
  int nominal = sidetrack_sensitivity_nominal(s);
  study_run_options ro = {(int)jobs, jpath, resume, quiet, rank, nranks, nominal};
  if (metric_list) {
    if (study_parse_metrics(pb, "--metrics", metric_list, !nominal, sel, &nsel, msg, sizeof msg) != 0) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    sidetrack_sensitivity_set_metrics(s, nsel, sel);
  }
  if (sidetrack_sensitivity_set_options(s, &so) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, sidetrack_sensitivity_errmsg(s));
    goto done;
  }
  /* the journal path, and outputs that cannot be written fail now, before
   * computing (rank 0 writes) */
  if ((code = study_prepare_outputs(problem, "sensitivity", journal, json, csv, plot, rank, jpath,
                                    sizeof jpath)) != 0)
    goto done;
  sidetrack_status sst = sidetrack_sensitivity_prepare(s);
  if (sst != SIDETRACK_OK) {
    code = cli_fail(sst == SIDETRACK_EINTERRUPTED ? cli_interrupt_code() : EXIT_USAGE,
                    sidetrack_sensitivity_errmsg(s));
    goto done;
  }
  size_t n = sidetrack_sensitivity_npoints(s);
  int toobig = rank == 0 && study_check_memory(pb, n, k, &ro, json != NULL,
                                               so.method == SIDETRACK_SOBOL ? "--samples" : "--trajectories",
                                               msg, sizeof msg) != 0;
  if (cli_mpi_any(toobig)) { /* every rank stops: none waits for the others */
    code = toobig ? cli_fail(EXIT_USAGE, msg) : EXIT_USAGE;
    goto done;
  }
  /* this rank's journal; resuming under mpirun it also learns the merged
   * rows of every rank of the earlier run */
  char rpath[4200] = "";
  cli_rank_journal(jpath, rank, nranks, rpath, sizeof rpath);
  sidetrack_sensitivity_set_jobs(s, (int)jobs);
  sidetrack_sensitivity_set_journal(s, rpath, resume);
  if (resume && rank > 0) sidetrack_sensitivity_set_journal_seed(s, jpath);
  if (nranks > 1) sidetrack_sensitivity_set_ranks(s, rank, nranks, cli_mpi_allgather, NULL);
  if (!quiet && rank == 0 && (isatty(2) || cli_progress_forced))
    fprintf(stderr, "  %s: %zu evaluations of %zu factors, %d rank(s) ...\n",
            so.method == SIDETRACK_SOBOL ? "Sobol'" : "Morris", n, k, nranks);
  sidetrack_batch_result br;
  if ((code = run_sensitivity(s, jpath, quiet, rank, nranks, &br, msg, sizeof msg)) != 0) {
    code = rank == 0 || code != 130 ? cli_fail(code, msg) : code;
    goto done;
  }
  const size_t *mi = NULL;
  const sidetrack_sa_result *r = sidetrack_sensitivity_result(s, &mi);
  nsel = r->nmetrics;
  if (rank == 0) {
    if ((json && sidetrack_write_sa_json(json, pb, factors, mi, r, msg, sizeof msg) != SIDETRACK_OK) ||
        (csv && sidetrack_write_sa_csv(csv, pb, factors, mi, r, msg, sizeof msg) != SIDETRACK_OK) ||
        (plot && sidetrack_write_sa_plots(plot, pb, factors, mi, r, msg, sizeof msg) != SIDETRACK_OK)) {
      /* no partial set of outputs: main.c aborts the run's transaction */
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    int to_stdout = (json && strcmp(json, "-") == 0) || (csv && strcmp(csv, "-") == 0);
    if (!quiet || !to_stdout)
      print_table(to_stdout ? stderr : stdout, pb, problem, factors, mi, r, br.wall_s, br.cached_evaluations,
                  nranks);
    long wide = 0;
    for (size_t i = 0; i < nsel * k; i++) wide += r->index[i].wide;
    fflush(stdout);
    if (wide)
      fprintf(stderr,
              "sidetrack: warning: %ld of %zu indices have a confidence interval wider than the index "
              "(marked *); "
              "more %s narrow them\n",
              wide, nsel * k, so.method == SIDETRACK_SOBOL ? "--samples" : "--trajectories");
  }
  if (r->used == 0)
    code = rank == 0
               ? cli_fail(EXIT_FAIL, "no usable evaluation: every trajectory or base point has a failure")
               : EXIT_FAIL;
done:
  sidetrack_sensitivity_destroy(s);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_sensitivity = {
    "sensitivity",
    NULL,
    "PROBLEM",
    "Morris screening or Sobol' indices of the [design] or [uncertain] factors",
    "Global sensitivity of the metrics to the [design] variables of PROBLEM (the\n"
    "factors, uniform over their bounds), or with --factors uncertain to its\n"
    "[uncertain] parameters over their distributions; every sample point is one full\n"
    "evaluation, or with statistic outputs (overcut_mm.p90) a design on the samples.\n"
    "Morris: mu, mu* and sigma per factor in the metric's unit per factor range, with\n"
    "a bootstrap interval of mu*. Sobol: S1 and ST with bootstrap intervals, and a\n"
    "warning when an interval is wider than its index. Under mpirun the points are\n"
    "dealt over the ranks; rank 0 analyses and writes.",
    options,
    "sidetrack sensitivity problems/min-overcut.ini --json morris.json --plot sa\n"
    "sidetrack sensitivity problems/min-overcut.ini --method sobol --samples 64 --metrics overcut_mm\n"
    "sidetrack sensitivity problems/robust-min-overcut.ini --factors uncertain --method sobol",
    "0 ok\n"
    "1 no usable evaluation\n"
    "2 bad input (problem file, options, output paths)\n"
    "130 interrupted (Ctrl-C: the journal is kept, --resume continues)",
    cmd_sensitivity,
};
