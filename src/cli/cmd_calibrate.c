/*
 * cmd_calibrate.c -- `sidetrack calibrate`: fit the [parameters] of a
 * problem to the measurements of its [calibrate] data file.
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

static void print_summary(FILE *f, const sidetrack_problem pb, const sidetrack_cal_result *r,
                          const char *journal) {
  fprintf(f, "\nsidetrack calibrate %s: %s after %d iterations (start %d of %d)\n",
          sidetrack_problem_path(pb), r->status, r->iterations, r->best_start + 1, r->starts);
  fprintf(f, "  %-24s %14s %14s %14s %14s  %s\n", "parameter (SI)", "value", "std error", "ci95 low",
          "ci95 high", "");
  for (size_t k = 0; k < r->nparams; k++) {
    const sidetrack_cal_param *p = &r->params[k];
    fprintf(f, "  %-24s %14.8g %14.4g %14.8g %14.8g  %s%s\n", p->key, p->value, p->std_error, p->ci95[0],
            p->ci95[1], p->identifiable ? "" : "NOT IDENTIFIABLE", p->at_bound ? " at bound" : "");
  }
  if (r->nparams > 1) {
    fprintf(f, "\n  correlation\n");
    for (size_t a = 0; a < r->nparams; a++) {
      fprintf(f, "  %-24s", r->params[a].key);
      for (size_t b = 0; b < r->nparams; b++) fprintf(f, " %7.3f", r->correlation[a * r->nparams + b]);
      fputc('\n', f);
    }
  }
  fprintf(f, "\n  %-6s %-20s %14s %14s %12s %10s\n", "line", "metric", "measured", "predicted", "sigma",
          "residual");
  for (size_t i = 0; i < r->nresiduals; i++) {
    const sidetrack_cal_residual *e = &r->residuals[i];
    fprintf(f, "  %-6d %-20s %14.8g %14.8g %12.4g %10.3g\n", e->row, e->metric, e->measured, e->predicted,
            e->sigma, e->normalised);
  }
  fprintf(f, "\n  chi2 %.6g, %ld degrees of freedom, reduced chi2 %.4g (sigmas %s)\n", r->chi2, r->dof,
          r->reduced_chi2,
          r->sigmas_given ? "given" : "= RMS of each metric's measurements; errors scaled by it");
  fprintf(f, "  condition number of the scaled J^T J %.3g; finite-difference step %.3g of each range\n",
          r->condition_number, r->fd_step);
  if (r->warnings[0]) {
    fprintf(f, "\n");
    const char *p = r->warnings;
    while (*p) {
      const char *nl = strchr(p, '\n');
      size_t len = nl ? (size_t)(nl - p) : strlen(p);
      fprintf(f, "  warning: %.*s\n", (int)len, p);
      p += len + (nl ? 1 : 0);
    }
  }
  fprintf(f, "\n  %ld simulations (%ld %s, %ld failed), %.2f s\n  journal %s\n", r->evaluations,
          r->cached_evaluations, cli_cached_words(), r->failed_evaluations, r->wall_s, journal);
}

extern const cli_command cli_cmd_calibrate;

/* The progress line: start, Levenberg-Marquardt iteration and the lowest
 * chi2 so far, simulations counted over the whole run. */
typedef struct {
  progress_state ps;
  sidetrack_cal cal;
  int starts;
} cal_progress;

static void on_cal_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                            int feasible) {
  cal_progress *c = ud;
  (void)ev, (void)limit, (void)feasible;
  int start = 0, iter = sidetrack_cal_progress_iteration(c->cal, &start);
  char text[128], s[32] = "";
  if (c->starts > 1) snprintf(s, sizeof s, "start %d/%d  ", start + 1, c->starts);
  if (isnan(best))
    snprintf(text, sizeof text, "%siteration %d  chi2 -", s, iter);
  else
    snprintf(text, sizeof text, "%siteration %d  chi2 %.6g", s, iter, best);
  progress_line(&c->ps, done, 0, 0, text);
}

enum { OPT_STARTS = CLI_OPT_COMMAND, OPT_PLOT };

static const cli_option options[] = {
    {"starts", 0, OPT_STARTS, "N", "N fits: the START values, then seeded uniform points (1)"},
    {"seed", 0, CLI_OPT_SEED, "S", "seed of the extra starts (1)"},
    CLI_OPTION_SET,
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    {"journal", 0, CLI_OPT_JOURNAL, "FILE",
     "SQLite journal of every simulation (default NAME.journal.sqlite beside --json,\nelse in the working "
     "directory)"},
    CLI_OPTION_RESUME,
    {"json", 0, CLI_OPT_JSON, "PATH|-", "the fit as JSON"},
    {"plot", 0, OPT_PLOT, "DIR", "measured against predicted (PNG, SVG)"},
    CLI_OPTION_QUIET,
    CLI_OPTION_HELP,
    {0},
};

/* Lines of a text file (its data rows are fewer); 1 when unreadable. */
static size_t count_lines(const char *path) {
  FILE *f = path ? fopen(path, "rb") : NULL;
  size_t n = 1;
  char buf[65536];
  for (size_t got; f && (got = fread(buf, 1, sizeof buf, f)) > 0;)
    for (size_t i = 0; i < got; i++) n += buf[i] == '\n';
  if (f) fclose(f);
  return n;
}

static int cmd_calibrate(int argc, char **argv) {
  const char *json = NULL, *journal = NULL, *plot = NULL;
  unsigned long long starts = 1, seed = 1, jobs = 0;
  int resume = 0, quiet = 0, have_seed = 0;
  char msg[2048];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_calibrate, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    long v = 0;
    if (o == OPT_STARTS) {
      if (cli_long_arg("--starts", arg, 1, 1024, &v))
        cp.stop = EXIT_USAGE;
      else
        starts = (unsigned long long)v;
    } else if (o == OPT_PLOT && !cli_path_arg("--plot", arg, 0))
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
  (void)have_seed;

  int rank = 0, nranks = 1;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_cal cal = NULL;
  int code = load_problem(pb, problem, &cp.common, 1);
  if (code) goto done;
  /* the outputs and the journal first: refused before the data is read */
  char jpath[4096], myjournal[4200];
  if (journal)
    snprintf(jpath, sizeof jpath, "%s", journal);
  else
    default_journal(problem, json, jpath, sizeof jpath);
  cli_note_journal(jpath);
  const char *data = sidetrack_problem_calibrate_data(pb);
  if (probe_journal(journal, msg, sizeof msg) != 0 || probe_journal_path(jpath, msg, sizeof msg) != 0 ||
      (data && sidetrack_output_claim(data, "[calibrate] data", msg, sizeof msg) != SIDETRACK_OK) ||
      (json && probe_file(json, msg, sizeof msg) != 0) || (plot && probe_dir(plot, msg, sizeof msg) != 0)) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  sidetrack_status st = sidetrack_cal_create(&cal, pb, msg, sizeof msg);
  if (st != SIDETRACK_OK) {
    code = cli_fail(st == SIDETRACK_ENOMEM ? EXIT_FAIL : EXIT_USAGE, msg);
    goto done;
  }
  {
    /* a Jacobian is one batch of (P + 1) x ROWS simulations per start (P
     * parameters, ROWS data rows: at most the data file's lines), each row
     * its design and metrics twice, status and reason; GSL keeps about three
     * residual x parameter matrices (residuals: at most ROWS x metrics) */
    double rows = (double)count_lines(data), np = (double)sidetrack_problem_ncalibrate(pb),
           nb = (double)sidetrack_metric_count();
    double per = cli_evaluation_bytes(pb) + 8.0 * (np + 16);
    if (cli_check_memory((np + 1) * rows * (double)starts, per, 3 * 8.0 * rows * nb * np * (double)starts,
                         "simulations (([parameters] + 1) x data rows x --starts)", "[calibrate] data", msg,
                         sizeof msg) != 0) {
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
  }
  cli_mpi_begin(&rank, &nranks);
  cli_rank_journal(jpath, rank, myjournal, sizeof myjournal);
  sidetrack_cal_set_jobs(cal, (int)jobs);
  sidetrack_cal_set_journal(cal, myjournal, resume);
  if (resume && rank > 0) sidetrack_cal_set_journal_seed(cal, jpath); /* the earlier run's merged rows */
  sidetrack_cal_set_starts(cal, (int)starts, (unsigned long)seed);
  if (nranks > 1) sidetrack_cal_set_ranks(cal, rank, nranks, cli_mpi_allgather, NULL);
  cal_progress cp_ = {{0}, cal, (int)starts};
  progress_begin(&cp_.ps, quiet, rank);
  sidetrack_cal_set_progress(cal, on_cal_progress, &cp_);
  /* Ctrl-C, SIGTERM, SIGHUP: main.c's cli_install_signals() handler calls
   * sidetrack_interrupt(): the batch under the study stops within a step */
  sidetrack_cal_result res;
  st = sidetrack_cal_run(cal, &res);
  progress_end(&cp_.ps);
  if (res.stopped) {
    code = cli_fail(cli_interrupt_code(),
                    "interrupted: the journal keeps every finished simulation; rerun with --resume");
  } else if (st != SIDETRACK_OK) {
    snprintf(msg, sizeof msg, "%s: %s", problem, sidetrack_cal_errmsg(cal));
    code = cli_fail(st == SIDETRACK_EIO ? EXIT_USAGE : EXIT_FAIL, msg);
  } else if (rank == 0) {
    int json_stdout = json && strcmp(json, "-") == 0;
    if (json && sidetrack_write_cal_json(json, pb, &res, msg, sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_USAGE, msg);
    } else if (plot && sidetrack_write_cal_plot(plot, &res, msg, sizeof msg) != SIDETRACK_OK) {
      code = cli_fail(EXIT_USAGE, msg);
    } else {
      print_summary(json_stdout ? stderr : stdout, pb, &res, jpath);
      if (!res.converged) code = cli_fail(EXIT_FAIL, "the fit did not converge (see the iterations)");
    }
  }
  if (nranks > 1) {
    /* every rank closes its journal (destroy), then rank 0 merges them */
    cli_journal_id id = {"", 0, {""}, 0};
    snprintf(id.digest, sizeof id.digest, "%s", sidetrack_cal_digest(cal));
    for (size_t k = 0; k < sidetrack_cal_nkeys(cal); k++) cli_journal_id_add(&id, sidetrack_cal_key(cal, k));
    sidetrack_cal_destroy(cal);
    cal = NULL;
    if (cli_merge_after_run(jpath, rank, nranks, &id, msg, sizeof msg) != 0) code = cli_fail(EXIT_USAGE, msg);
  }
done:
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_calibrate = {
    "calibrate",
    NULL,
    "PROBLEM",
    "fit the [parameters] to measured jobs by weighted nonlinear least squares",
    "Fits the [parameters] (KEY = LOWER, UPPER [, START]) of PROBLEM to the jobs of\n"
    "its [calibrate] data = FILE.csv by weighted nonlinear least squares (GSL's\n"
    "trust-region Levenberg-Marquardt, bounds by a sine map, finite-difference\n"
    "Jacobian of step sqrt(simulation.rtol) of each range, its columns simulated as\n"
    "one batch) and reports each value with its standard error and 95 % interval,\n"
    "their correlations and the residuals; warns of parameters the data cannot fix.\n"
    "Under mpirun the simulations of each step are spread over the ranks.",
    options,
    "sidetrack calibrate problems/calibrate-damping.ini --json fit.json --plot fit",
    "0 fitted\n"
    "1 a simulation failed or the fit did not converge\n"
    "2 bad input (problem file, data CSV, options, output paths)\n"
    "130 interrupted (the journal is kept, --resume continues)",
    cmd_calibrate,
};
