/*
 * cmd_sensitivity.c -- `sidetrack sensitivity`: Morris screening or Sobol'
 * indices of the [design] factors, evaluated on the batch evaluator.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define MAXK 64

static void print_table(FILE *f, const sidetrack_problem pb, const char *problem, const char *const *factors,
                        const size_t *mi, const sidetrack_sa_result *r, double wall, long cached,
                        int nranks) {
  int sobol = r->method == SIDETRACK_SOBOL;
  size_t k = r->nfactors;
  fprintf(f,
          "sidetrack sensitivity %s: %s, %zu factors, %ld evaluations (%ld from the journal, %ld failed), "
          "%.2f s, %d rank(s)\n",
          problem, sobol ? "Sobol'" : "Morris", k, r->evaluations, cached, r->failed_evaluations, wall,
          nranks);
  for (size_t m = 0; m < r->nmetrics; m++) {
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

extern const cli_command cli_cmd_sensitivity;

enum { OPT_METHOD = CLI_OPT_COMMAND, OPT_TRAJ, OPT_LEVELS, OPT_SAMPLES, OPT_METRICS, OPT_CSV, OPT_PLOT };

static const cli_option options[] = {
    {"method", 0, OPT_METHOD, "M",
     "morris: elementary effects (default; R (k + 1) evaluations); sobol: S1\n(Saltelli 2010) and ST (Jansen "
     "1999) indices, N (k + 2) evaluations"},
    {"trajectories", 0, OPT_TRAJ, "R",
     "Morris trajectories (10), chosen among max(10 R, 50) for spread (Campolongo\net al. 2007)"},
    {"levels", 0, OPT_LEVELS, "P", "Morris grid levels, even (4)"},
    {"samples", 0, OPT_SAMPLES, "N", "Sobol' base points (256)"},
    {"metrics", 0, OPT_METRICS, "A,B", "the metrics to analyse (default: all)"},
    CLI_OPTION_SET,
    CLI_OPTION_JOBS,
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
  int resume = 0, quiet = 0, code = 0;
  char msg[2048];
  sidetrack_sa_options so;
  sidetrack_sa_options_preset(&so, "default");
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_sensitivity, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    if (o == OPT_METHOD) {
      if (strcmp(arg, "morris") == 0)
        so.method = SIDETRACK_MORRIS;
      else if (strcmp(arg, "sobol") == 0)
        so.method = SIDETRACK_SOBOL;
      else {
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
  sidetrack_batch b = NULL;
  double *x = NULL, *y = NULL, *ysel = NULL;
  sidetrack_eval_status *status = NULL;
  int *ok = NULL;
  size_t n = 0, k = 0, nsel = 0, sel[64];
  const char *factors[MAXK];
  double lo[MAXK], hi[MAXK];
  char jpath[4096] = "";
  sidetrack_sa_result r;
  memset(&r, 0, sizeof r);

  if (!pb) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if ((code = load_problem(pb, problem, &cp.common, 0)) != 0) goto done;
  k = sidetrack_problem_ndesign(pb);
  if (k == 0) {
    snprintf(msg, sizeof msg, "%s: no [design] variables: they are the factors of a sensitivity study",
             problem);
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  for (size_t i = 0; i < k && i < MAXK; i++) {
    const sidetrack_design_var *dv = sidetrack_problem_design(pb, i);
    factors[i] = dv->key, lo[i] = dv->lower, hi[i] = dv->upper;
  }
  size_t nm = sidetrack_study_metric_count(pb);
  if (metric_list) {
    if (study_parse_metrics(pb, "--metrics", metric_list, sel, &nsel, msg, sizeof msg) != 0) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
  } else {
    for (size_t i = 0; i < nm && i < 64; i++) sel[nsel++] = i;
  }
  if (sidetrack_sa_options_validate(&so, k, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    study_default_journal(problem, json, "sensitivity", jpath, sizeof jpath);
  int bad =
      rank == 0 &&
      ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_file(csv, msg, sizeof msg) != 0) ||
       (plot && probe_dir(plot, msg, sizeof msg) != 0) ||
       (json && csv && strcmp(json, "-") == 0 && strcmp(csv, "-") == 0 &&
        snprintf(msg, sizeof msg, "--json - and --csv -: only one can be standard output")));
  if (cli_mpi_any(bad)) {
    code = bad ? cli_fail(EXIT_USAGE, msg) : EXIT_USAGE;
    goto done;
  }
  if (sidetrack_sa_sample(&so, k, lo, hi, &n, &x, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  y = malloc(n * nm * sizeof *y);
  ysel = malloc(n * nsel * sizeof *ysel);
  status = malloc(n * sizeof *status);
  ok = malloc(n * sizeof *ok);
  if (!y || !ysel || !status || !ok) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if (!quiet && rank == 0 && isatty(2))
    fprintf(stderr, "  %s: %zu evaluations of %zu factors, %d rank(s) ...\n",
            so.method == SIDETRACK_SOBOL ? "Sobol'" : "Morris", n, k, nranks);
  study_run_options ro = {(int)jobs, jpath, resume, quiet, rank, nranks};
  sidetrack_batch_result br;
  b = study_run(pb, k, factors, n, x, y, status, &ro, &br, &code, msg, sizeof msg);
  if (!b) {
    code = rank == 0 || code != 130 ? cli_fail(code, msg) : code;
    goto done;
  }
  for (size_t i = 0; i < n; i++) {
    ok[i] = status[i] == SIDETRACK_EVAL_OK;
    for (size_t m = 0; m < nsel; m++) ysel[i * nsel + m] = y[i * nm + sel[m]];
  }
  if (sidetrack_sa_analyse(&so, k, n, x, nsel, ysel, ok, &r, msg, sizeof msg) != SIDETRACK_OK) {
    code = cli_fail(EXIT_FAIL, msg);
    goto done;
  }
  if (rank == 0) {
    if ((json && sidetrack_write_sa_json(json, pb, factors, sel, &r, msg, sizeof msg) != SIDETRACK_OK) ||
        (csv && sidetrack_write_sa_csv(csv, pb, factors, sel, &r, msg, sizeof msg) != SIDETRACK_OK) ||
        (plot && sidetrack_write_sa_plots(plot, pb, factors, sel, &r, msg, sizeof msg) != SIDETRACK_OK)) {
      if (json && strcmp(json, "-") != 0) remove(json);
      if (csv && strcmp(csv, "-") != 0) remove(csv);
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    int to_stdout = (json && strcmp(json, "-") == 0) || (csv && strcmp(csv, "-") == 0);
    if (!quiet || !to_stdout)
      print_table(to_stdout ? stderr : stdout, pb, problem, factors, sel, &r, br.wall_s,
                  br.cached_evaluations, nranks);
    long wide = 0;
    for (size_t i = 0; i < nsel * k; i++) wide += r.index[i].wide;
    fflush(stdout);
    if (wide)
      fprintf(stderr,
              "sidetrack: warning: %ld of %zu indices have a confidence interval wider than the index "
              "(marked *); "
              "more %s narrow them\n",
              wide, nsel * k, so.method == SIDETRACK_SOBOL ? "--samples" : "--trajectories");
  }
  if (r.used == 0)
    code = rank == 0
               ? cli_fail(EXIT_FAIL, "no usable evaluation: every trajectory or base point has a failure")
               : EXIT_FAIL;
done:
  sidetrack_sa_result_free(&r);
  sidetrack_batch_destroy(b);
  free(x), free(y), free(ysel), free(status), free(ok);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_sensitivity = {
    "sensitivity",
    NULL,
    "PROBLEM",
    "Morris screening or Sobol' indices of the [design] factors",
    "Global sensitivity of the metrics to the [design] variables of PROBLEM (the\n"
    "factors, uniform over their bounds); every sample point is one full evaluation.\n"
    "Morris: mu, mu* and sigma per factor in the metric's unit per factor range, with\n"
    "a bootstrap interval of mu*. Sobol: S1 and ST with bootstrap intervals, and a\n"
    "warning when an interval is wider than its index. Under mpirun the points are\n"
    "dealt over the ranks; rank 0 analyses and writes.",
    options,
    "sidetrack sensitivity problems/min-overcut.ini --json morris.json --plot sa\n"
    "sidetrack sensitivity problems/min-overcut.ini --method sobol --samples 64 --metrics overcut_mm",
    "0 ok\n"
    "1 no usable evaluation\n"
    "2 bad input (problem file, options, output paths)\n"
    "130 interrupted (Ctrl-C: the journal is kept, --resume continues)",
    cmd_sensitivity,
};
