/*
 * cmd_sweep.c -- `sidetrack sweep`: every point of a grid (or a list of
 * designs) evaluated on the batch evaluator; operating maps.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The operating window: how many points meet every [constraints] line,
 * and per row of the grid the feasible range of the other axis. */
static void print_window(FILE *f, const sidetrack_problem pb, const sidetrack_sweep_data *d) {
  size_t nc = sidetrack_problem_nconstraints(pb);
  if (nc == 0) {
    fprintf(f, "  operating window: no [constraints], nothing assessed\n");
    return;
  }
  sidetrack_sweep_window_row *rows = d->naxes ? malloc((size_t)d->axes[0].n * sizeof *rows) : NULL;
  size_t nrows = 0, nfeas = sidetrack_sweep_window(pb, d, NULL, rows, &nrows);
  fprintf(f, "  operating window: %zu of %zu points meet", nfeas, d->npoints);
  for (size_t c = 0; c < nc; c++) {
    const sidetrack_constraint *con = sidetrack_problem_constraint(pb, c);
    fprintf(f, "%s %s %s %.6g", c ? "," : "", con->metric, con->op == SIDETRACK_LE ? "<=" : ">=", con->bound);
  }
  fprintf(f, "\n");
  if (rows && nrows > 0) {
    const sidetrack_sweep_axis *ranged = &d->axes[d->naxes - 1];
    const sidetrack_param_info *ri = sidetrack_param_find(ranged->key);
    const sidetrack_param_info *ci = d->naxes == 2 ? sidetrack_param_find(d->axes[0].key) : NULL;
    char a[64], b[64], c[64];
    if (d->naxes == 2) fprintf(f, "    %-24s feasible  %s\n", d->axes[0].key, ranged->key);
    for (size_t r = 0; r < nrows; r++) {
      if (d->naxes == 2)
        fprintf(f, "    %-24s %3zu/%-4zu ",
                cli_eng(a, sizeof a, ci ? ci->dim : SIDETRACK_DIM_SI, rows[r].value), rows[r].feasible,
                rows[r].points);
      else
        fprintf(f, "    %s: %zu/%zu feasible, ", ranged->key, rows[r].feasible, rows[r].points);
      if (rows[r].feasible == 0)
        fprintf(f, " none\n");
      else
        fprintf(f, " %s to %s%s\n", cli_eng(b, sizeof b, ri ? ri->dim : SIDETRACK_DIM_SI, rows[r].lower),
                cli_eng(c, sizeof c, ri ? ri->dim : SIDETRACK_DIM_SI, rows[r].upper),
                rows[r].gaps ? " (with infeasible points between)" : "");
    }
  }
  free(rows);
}

static void print_summary(FILE *f, const sidetrack_problem pb, const char *problem,
                          const sidetrack_sweep_data *d, long cached, double wall, int nranks) {
  fprintf(f, "sidetrack sweep %s: %zu points over", problem, d->npoints);
  for (size_t k = 0; k < d->nkeys; k++) fprintf(f, "%s %s", k ? "," : "", d->keys[k]);
  if (d->naxes) {
    fprintf(f, " (");
    for (size_t a = 0; a < d->naxes; a++) fprintf(f, "%s%d", a ? " x " : "", d->axes[a].n);
    fprintf(f, ")");
  }
  fprintf(f, ", %d rank(s)\n", nranks);
  size_t nm = sidetrack_study_metric_count(pb);
  fprintf(f, "  %-22s %16s %16s\n", "metric", "min", "max");
  for (size_t i = 0; i < nm; i++) {
    double lo = INFINITY, hi = -INFINITY;
    for (size_t p = 0; p < d->npoints; p++)
      if (d->status[p] == SIDETRACK_EVAL_OK && isfinite(d->metrics[p * nm + i]))
        lo = fmin(lo, d->metrics[p * nm + i]), hi = fmax(hi, d->metrics[p * nm + i]);
    if (lo <= hi)
      fprintf(f, "  %-22s %16.8g %16.8g%s\n", sidetrack_study_metric_name(pb, i), lo, hi,
              sidetrack_is_constant(lo, hi) ? "  constant (not plotted)" : "");
  }
  print_window(f, pb, d);
  if (nm > sidetrack_metric_count())
    fprintf(f,
            "  statistics over %ld [uncertain] samples: each point is %ld evaluations (nominal + samples)\n",
            sidetrack_problem_uq_options(pb)->samples, sidetrack_problem_uq_options(pb)->samples + 1);
  fprintf(f, "  %ld evaluations (%ld %s, %ld failed), %.2f s, %.2f evaluations/s\n", d->evaluations, cached,
          cli_cached_words(), d->failed_evaluations, wall,
          wall > 0 ? (double)(d->evaluations - cached) / wall : 0.0);
  if (d->failed_evaluations > 0) {
    for (size_t p = 0, shown = 0; p < d->npoints && shown < 3; p++)
      if (d->status[p] != SIDETRACK_EVAL_OK)
        fprintf(f, "  point %zu failed: %s\n", p, d->reasons[p]), shown++;
  }
  fprintf(f, "  journal %s\n", d->journal[0] ? d->journal : "(none)");
}

extern const cli_command cli_cmd_sweep;

enum { OPT_GRID = CLI_OPT_COMMAND, OPT_DESIGNS, OPT_CSV, OPT_PLOT, OPT_METRICS };

static const cli_option options[] = {
    {"grid", 0, OPT_GRID, "KEY=LO:HI:N[:log]",
     "an axis, values in the key's units (\"operation.wob=15 kN:60 kN:16\"), N >= 2\npoints, log spacing "
     "with :log; repeatable; replaces the [sweep] section"},
    {"designs", 0, OPT_DESIGNS, "FILE",
     "a CSV file: a header of keys, one design per row (SI, or with a unit)"},
    CLI_OPTION_SET,
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    {"journal", 0, CLI_OPT_JOURNAL, "FILE",
     "SQLite journal (default NAME.sweep.journal.sqlite beside --json, else in the\nworking directory)"},
    {"resume", 0, CLI_OPT_RESUME, NULL,
     "answer the points already in the journal from it (an interrupted sweep\ncontinues; a study over the "
     "same "
     "keys reuses them)"},
    CLI_OPTION_JSON,
    {"csv", 0, OPT_CSV, "PATH|-", "one row per point"},
    {"plot", 0, OPT_PLOT, "DIR",
     "sweep_METRIC.png/.svg: curves (1 axis), contour maps with the [constraints]\nas the operating window "
     "(2 "
     "axes), slices (more)"},
    {"metrics", 0, OPT_METRICS, "METRIC,...",
     "the metrics to plot (default: [sweep] metrics = ..., else all)"},
    CLI_OPTION_QUIET,
    {"seed", 0, CLI_OPT_SEED, "S", "accepted for symmetry with the other studies (a grid has no randomness)"},
    CLI_OPTION_HELP,
    {0},
};

typedef struct {
  progress_state ps;
  long failed;
} sweep_progress;

static void on_row(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                   int feasible) {
  sweep_progress *sp = ud;
  (void)best, (void)feasible;
  if (ev->status != SIDETRACK_EVAL_OK) sp->failed++;
  char text[48];
  snprintf(text, sizeof text, "%ld failed", sp->failed);
  progress_line(&sp->ps, done, limit, 0, text);
}

/* Run the sweep with the progress line; every rank learns whether any rank
 * failed or was stopped; rank 0 merges the ranks' journals. 0, or the exit
 * status with msg set (2: bad input or journal, 1: evaluation plumbing
 * failed, 130: stopped). */
static int run_sweep(sidetrack_sweep s, const char *journal, int quiet, int rank, int nranks,
                     sidetrack_batch_result *res, char *msg, size_t msglen) {
  sweep_progress sp;
  memset(&sp, 0, sizeof sp);
  progress_begin(&sp.ps, quiet, rank);
  sidetrack_sweep_set_progress(s, on_row, &sp);
  /* Ctrl-C, SIGTERM, SIGHUP: main.c's cli_install_signals() handler calls
   * sidetrack_interrupt(), which stops the rows under way within a step
   * and the batch after them (unfinished rows are not journaled) */
  sidetrack_status st = sidetrack_sweep_run(s, res);
  progress_end(&sp.ps);
  int bad = st != SIDETRACK_OK, stopped = res->stopped;
  int anybad = cli_mpi_any(bad), anystop = cli_mpi_any(stopped);
  if (anybad) {
    snprintf(msg, msglen, "%s", bad ? sidetrack_sweep_errmsg(s) : "another rank failed");
    if (!msg[0]) snprintf(msg, msglen, "%s", sidetrack_strerror(st)); /* never "no reason given" */
    return st == SIDETRACK_EIO || st == SIDETRACK_EINVAL || !bad ? EXIT_USAGE : EXIT_FAIL;
  }
  if (rank == 0 && nranks > 1 && journal && journal[0] &&
      cli_merge_rank_journals_into(sidetrack_sweep_batch(s), journal, nranks, msg, msglen) != 0)
    fprintf(stderr, "sidetrack: warning: merging the rank journals: %s\n", msg);
  if (anystop) {
    /* points, not simulations (a robust point is many): the rows that
     * finished here (another rank's rows are not counted) */
    const sidetrack_eval_status *status = sidetrack_sweep_status(s);
    size_t finished = 0, n = sidetrack_sweep_npoints(s);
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

static int cmd_sweep(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *csv = NULL, *plot = NULL, *journal = NULL, *designs_csv = NULL,
             *metric_list = NULL;
  const char *grids[SIDETRACK_MAX_AXES + 1];
  size_t ngrid = 0;
  long jobs = 0;
  int resume = 0, quiet = 0, code = 0;
  char msg[2048];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_sweep, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    if (o == OPT_GRID) {
      if (ngrid >= SIDETRACK_MAX_AXES) {
        snprintf(msg, sizeof msg, "--grid: at most %d axes", SIDETRACK_MAX_AXES);
        cp.stop = cli_fail(EXIT_USAGE, msg);
      } else
        grids[ngrid++] = arg;
    } else if (o == OPT_DESIGNS)
      designs_csv = arg;
    else if (o == OPT_CSV && !cli_path_arg("--csv", arg, 1))
      csv = arg;
    else if (o == OPT_PLOT && !cli_path_arg("--plot", arg, 0))
      plot = arg;
    else if (o == OPT_METRICS)
      metric_list = arg;
    else if (o == OPT_CSV || o == OPT_PLOT)
      cp.stop = EXIT_USAGE;
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  problem = cp.pos[0], json = cp.common.json, journal = cp.common.journal;
  jobs = cp.common.jobs, resume = cp.common.resume, quiet = cp.common.quiet;

  int rank = 0, nranks = 1;
  cli_mpi_begin(&rank, &nranks);
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_sweep s = NULL;
  sidetrack_sweep_axis axes[SIDETRACK_MAX_AXES];
  size_t naxes = 0;
  char jpath[4096] = "";

  if (!pb) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if ((code = load_problem(pb, problem, &cp.common, 0)) != 0) goto done;
  if (!(s = sidetrack_sweep_create(pb))) {
    code = cli_fail(EXIT_FAIL, "out of memory");
    goto done;
  }
  if (designs_csv && ngrid > 0) {
    code = cli_fail(EXIT_USAGE, "--designs and --grid exclude each other");
    goto done;
  }
  if (designs_csv) {
    if (sidetrack_sweep_read_designs(s, designs_csv) != SIDETRACK_OK) {
      code = cli_fail(EXIT_USAGE, sidetrack_sweep_errmsg(s));
      goto done;
    }
    if (plot) {
      code = cli_fail(EXIT_USAGE, "--plot needs a grid ([sweep] or --grid), not --designs");
      goto done;
    }
  } else {
    for (size_t g = 0; g < ngrid; g++) {
      const char *eq = strchr(grids[g], '=');
      char key[SIDETRACK_NAME_MAX + 8], why[1024] = "";
      size_t kl = eq ? (size_t)(eq - grids[g]) : 0;
      while (kl > 0 && grids[g][kl - 1] == ' ') kl--;
      if (!eq || kl == 0 || kl >= SIDETRACK_NAME_MAX) {
        snprintf(msg, sizeof msg, "--grid %s: expected KEY=LO:HI:N[:log]", grids[g]);
        code = cli_fail(EXIT_USAGE, msg);
        goto done;
      }
      memcpy(key, grids[g], kl);
      key[kl] = '\0';
      if (sidetrack_sweep_axis_parse(key, eq + 1, ':', &axes[naxes], why, sizeof why) != SIDETRACK_OK) {
        snprintf(msg, sizeof msg, "--grid %s: %s: %s", grids[g], key, why);
        code = cli_fail(EXIT_USAGE, msg);
        goto done;
      }
      for (size_t a = 0; a < naxes; a++)
        if (strcmp(axes[a].key, axes[naxes].key) == 0) {
          snprintf(msg, sizeof msg, "--grid %s: %s: swept twice", grids[g], key);
          code = cli_fail(EXIT_USAGE, msg);
          goto done;
        }
      naxes++;
    }
    if (ngrid == 0 && sidetrack_problem_nsweep(pb) == 0) {
      snprintf(msg, sizeof msg, "%s: no [sweep] section, --grid or --designs: nothing to sweep", problem);
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    sidetrack_sweep_set_axes(s, naxes, axes); /* 0: the [sweep] section */
    sidetrack_status gst = sidetrack_sweep_prepare(s);
    if (gst == SIDETRACK_EINTERRUPTED) {
      code = cli_fail(cli_interrupt_code(), sidetrack_sweep_errmsg(s));
      goto done;
    }
    if (gst != SIDETRACK_OK) {
      /* name where the axes came from */
      if (ngrid)
        snprintf(msg, sizeof msg, "--grid: %s", sidetrack_sweep_errmsg(s));
      else
        snprintf(msg, sizeof msg, "%s: [sweep]: %s", problem, sidetrack_sweep_errmsg(s));
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
  }
  if (sidetrack_sweep_prepare(s) != SIDETRACK_OK) {
    code = cli_fail(EXIT_FAIL, sidetrack_sweep_errmsg(s));
    goto done;
  }
  size_t n = sidetrack_sweep_npoints(s), nkeys = sidetrack_sweep_nkeys(s);
  /* the journal path, and outputs that cannot be written fail now, before
   * computing (rank 0 writes) */
  if ((code = study_prepare_outputs(problem, "sweep", journal, json, csv, plot, rank, jpath, sizeof jpath)) !=
      0)
    goto done;

  /* --metrics may name statistics the problem does not list yet: parsed
   * (and added) before the row width is known */
  size_t plot_idx[SIDETRACK_MAX_METRICS], nplot = 0;
  const char *plot_list = metric_list ? metric_list : sidetrack_problem_sweep_metrics(pb);
  if (plot_list[0] && study_parse_metrics(pb, metric_list ? "--metrics" : "[sweep] metrics =", plot_list, 1,
                                          plot_idx, &nplot, msg, sizeof msg) != 0) {
    code = cli_fail(EXIT_USAGE, msg);
    goto done;
  }
  study_run_options ro = {(int)jobs, jpath, resume, quiet, rank, nranks, 0};
  char where[4200];
  snprintf(where, sizeof where, "%s%s",
           designs_csv ? "--designs "
           : ngrid     ? "--grid"
                       : problem,
           designs_csv ? designs_csv
           : ngrid     ? ""
                       : ": [sweep]");
  int toobig = rank == 0 && study_check_memory(pb, n, nkeys, &ro, json != NULL, where, msg, sizeof msg) != 0;
  if (cli_mpi_any(toobig)) { /* every rank stops: none waits for the others */
    code = toobig ? cli_fail(EXIT_USAGE, msg) : EXIT_USAGE;
    goto done;
  }
  /* this rank's journal; resuming under mpirun it also learns the merged
   * rows of every rank of the earlier run */
  char rpath[4200] = "";
  cli_rank_journal(jpath, rank, nranks, rpath, sizeof rpath);
  sidetrack_sweep_set_jobs(s, (int)jobs);
  sidetrack_sweep_set_journal(s, rpath, resume);
  if (resume && rank > 0) sidetrack_sweep_set_journal_seed(s, jpath);
  if (nranks > 1) sidetrack_sweep_set_ranks(s, rank, nranks, cli_mpi_allgather, NULL);
  if (!quiet && rank == 0 && (isatty(2) || cli_progress_forced))
    fprintf(stderr, "  sweeping %zu points over %zu key(s), %d rank(s) ...\n", n, nkeys, nranks);
  sidetrack_batch_result br;
  if ((code = run_sweep(s, jpath, quiet, rank, nranks, &br, msg, sizeof msg)) != 0) {
    code = rank == 0 || code != 130 ? cli_fail(code, msg) : code;
    goto done;
  }
  /* the merged journal's path (every rank's is PATH.rankN), the metrics to plot */
  sidetrack_sweep_data d = *sidetrack_sweep_result(s);
  d.journal = jpath, d.nplot = nplot, d.plot = nplot ? plot_idx : NULL;
  if (rank == 0) {
    if ((json && sidetrack_write_sweep_json(json, pb, &d, msg, sizeof msg) != SIDETRACK_OK) ||
        (csv && sidetrack_write_sweep_csv(csv, pb, &d, msg, sizeof msg) != SIDETRACK_OK) ||
        (plot && sidetrack_write_sweep_plots(plot, pb, &d, msg, sizeof msg) != SIDETRACK_OK)) {
      /* no partial set of outputs: main.c aborts the run's transaction */
      code = cli_fail(EXIT_USAGE, msg);
      goto done;
    }
    int to_stdout = (json && strcmp(json, "-") == 0) || (csv && strcmp(csv, "-") == 0);
    if (!quiet || !to_stdout)
      print_summary(to_stdout ? stderr : stdout, pb, problem, &d, br.cached_evaluations, br.wall_s, nranks);
  }
  size_t points_ok = 0;
  for (size_t p = 0; p < n; p++) points_ok += d.status[p] == SIDETRACK_EVAL_OK;
  if (points_ok == 0)
    code = rank == 0 ? cli_fail(EXIT_FAIL, "no point of the sweep succeeded (see the reasons)") : EXIT_FAIL;
done:
  sidetrack_sweep_destroy(s);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_sweep = {
    "sweep",
    NULL,
    "PROBLEM",
    "evaluate every point of a grid or a list of designs: operating maps",
    "Evaluates every point of a full-factorial grid -- the [sweep] section of PROBLEM\n"
    "(KEY = LOWER, UPPER, N [, log]) or the --grid axes, which replace it -- or every\n"
    "row of --designs, each one full evaluation as in `simulate`. A failed point is\n"
    "kept with its reason (a hole in the maps) and never stops the sweep. Points are\n"
    "in row-major order, the last axis varying fastest. Under mpirun the points are\n"
    "dealt over the ranks; rank 0 merges and writes the output of a serial run.",
    options,
    "sidetrack sweep problems/map-wob-speed.ini --json map.json --plot maps\n"
    "sidetrack sweep problems/paper.ini --grid \"tool.L2=250 mm:450 mm:9\" --csv l2.csv",
    "0 ok\n"
    "1 no point succeeded\n"
    "2 bad input (problem file, axes, designs CSV, output paths)\n"
    "130 interrupted (Ctrl-C: the journal is kept, --resume continues)",
    cmd_sweep,
};
