/*
 * cmd_pareto.c -- `sidetrack pareto`: the front of two objectives, threads and MPI ranks.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

extern const cli_command cli_cmd_pareto;

enum {
  OPT_POINTS = CLI_OPT_COMMAND,
  OPT_METHOD,
  OPT_ALGORITHM,
  OPT_MAXEVAL,
  OPT_PLOT,
  OPT_CSV,
  OPT_RESOLUTION
};

static const cli_option options[] = {
    {"points", 0, OPT_POINTS, "N", "sub-problems: the two anchors and N - 2 between them (default 8)"},
    {"method", 0, OPT_METHOD, "epsilon|weighted",
     "epsilon (epsilon-constraint, default) or weighted (weighted sums)"},
    {"resolution", 0, OPT_RESOLUTION, "R",
     "keep one point per box of R times each objective's range on the front (epsilon-dominance; the "
     "sub-problem optima are always kept; 0 keeps every non-dominated point; default 1e-3)"},
    CLI_OPTION_JOBS,
    CLI_OPTION_MAX_MEMORY,
    CLI_OPTION_JOURNAL,
    CLI_OPTION_RESUME,
    CLI_OPTION_JSON,
    {"csv", 0, OPT_CSV, "PATH", "write the front as CSV"},
    {"plot", 0, OPT_PLOT, "PATH", "draw the front (PATH.png and PATH.svg)"},
    {"algorithm", 0, OPT_ALGORITHM, "A",
     "NLopt algorithm of every sub-problem (default: [optimiser] algorithm)"},
    {"max-evaluations", 0, OPT_MAXEVAL, "N", "evaluation budget of each sub-problem (default: [optimiser])"},
    CLI_OPTION_SET,
    CLI_OPTION_QUIET,
    CLI_OPTION_HELP,
    {0},
};

static int cmd_pareto(int argc, char **argv) {
  const char *plot = NULL, *csv = NULL, *algorithm = NULL;
  long points = 8, maxeval = 0;
  double resolution = 1e-3;
  sidetrack_pareto_method method = SIDETRACK_PARETO_EPSILON;
  char msg[1024];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_pareto, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    if (o == OPT_POINTS && cli_long_arg("--points", arg, 2, 1000, &points))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_MAXEVAL && cli_long_arg("--max-evaluations", arg, 1, 100000000, &maxeval))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_RESOLUTION && cli_double_arg("--resolution", arg, 0, 1, &resolution))
      cp.stop = EXIT_USAGE;
    else if ((o == OPT_CSV || o == OPT_PLOT) && cli_path_arg(o == OPT_CSV ? "--csv" : "--plot", arg, 0))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_CSV)
      csv = arg;
    else if (o == OPT_PLOT)
      plot = arg;
    else if (o == OPT_ALGORITHM && cli_algorithm_arg("--algorithm", arg))
      cp.stop = EXIT_USAGE;
    else if (o == OPT_ALGORITHM)
      algorithm = arg;
    else if (o == OPT_METHOD) {
      if (sidetrack_pareto_method_parse(arg, &method) != SIDETRACK_OK) {
        snprintf(msg, sizeof msg, "--method %.200s: expected epsilon or weighted", arg);
        cp.stop = cli_fail(EXIT_USAGE, msg);
      }
    }
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  const char *problem = cp.pos[0], *json = cp.common.json, *journal = cp.common.journal;
  long jobs = cp.common.jobs;
  int resume = cp.common.resume, quiet = cp.common.quiet;
  int rank = 0, nranks = 1;
  cli_mpi_begin(&rank, &nranks);
  int code = 0;
  sidetrack_problem pb = sidetrack_problem_create();
  if (!code) code = load_problem(pb, problem, &cp.common, 1);
  if (!code && (sidetrack_problem_nobjectives(pb) != 2 || sidetrack_problem_ndesign(pb) == 0)) {
    snprintf(msg, sizeof msg, "%s: a Pareto problem needs [design] variables and two [objective] lines",
             problem);
    code = cli_fail(EXIT_USAGE, msg);
  }
  sidetrack_optimiser_options *oo = code ? NULL : sidetrack_problem_optimiser_mut(pb);
  if (!code && algorithm) snprintf(oo->algorithm, sizeof oo->algorithm, "%s", algorithm);
  if (!code && maxeval) oo->max_evaluations = maxeval;
  if (!code && sidetrack_optimiser_options_validate(oo, msg, sizeof msg) != SIDETRACK_OK)
    code = cli_fail(EXIT_USAGE, msg);
  /* every evaluation of every sub-problem is kept for the front: its status,
   * design and metrics (the record array grows by doubling) */
  if (!code) {
    double rec =
        2 * 8.0 * (1 + (double)sidetrack_problem_ndesign(pb) + (double)sidetrack_study_metric_count(pb));
    if (cli_check_memory((double)points * (double)oo->max_evaluations, rec + cli_evaluation_bytes(pb) / 8, 0,
                         "evaluations (--points x --max-evaluations)", "--max-evaluations", msg,
                         sizeof msg) != 0)
      code = cli_fail(EXIT_USAGE, msg);
  }
  char jpath[4096] = "";
  if (!code) {
    if (journal)
      snprintf(jpath, sizeof jpath, "%s", journal);
    else
      default_journal(problem, json, jpath, sizeof jpath);
  }
  if (!code && rank == 0 &&
      ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_file(csv, msg, sizeof msg) != 0) ||
       (plot && probe_file(plot, msg, sizeof msg) != 0) || probe_journal(journal, msg, sizeof msg) != 0 ||
       probe_journal_path(jpath, msg, sizeof msg) != 0))
    code = cli_fail(EXIT_USAGE, msg);
  /* a refused output on rank 0 stops every rank before any work */
  if (nranks > 1 && cli_mpi_any(code != 0) && !code) code = EXIT_FAIL;
  sidetrack_pareto_options po = {method, (int)points, (int)jobs, rank, nranks, NULL, NULL, resolution};
  sidetrack_pareto pt = NULL;
  sidetrack_status st = SIDETRACK_OK;
  if (!code) {
    pt = sidetrack_pareto_create(pb);
    if (!pt || sidetrack_pareto_set_options(pt, &po) != SIDETRACK_OK) {
      snprintf(msg, sizeof msg, "%s: %s", problem, pt ? sidetrack_pareto_errmsg(pt) : "out of memory");
      code = cli_fail(EXIT_USAGE, msg);
    }
  }
  if (!code) {
    sidetrack_pareto_set_journal(pt, jpath, resume);
    /* the sub-problems spread over the ranks; every rank ends with the
     * whole front (anchors and records exchanged by the allgather) */
    if (nranks > 1) sidetrack_pareto_set_ranks(pt, rank, nranks, cli_mpi_allgather, NULL);
    if (!quiet && rank == 0 && (isatty(2) || cli_progress_forced))
      fprintf(stderr, "  tracing %ld points (%s), %d rank(s) ...\n", points,
              method == SIDETRACK_PARETO_WEIGHTED ? "weighted sums" : "epsilon-constraint", nranks);
    st = sidetrack_pareto_trace(pt);
    if (st != SIDETRACK_OK) snprintf(msg, sizeof msg, "%s", sidetrack_pareto_errmsg(pt));
  }
  const sidetrack_pareto_result *res = pt ? sidetrack_pareto_result_of(pt) : NULL;
  if (nranks > 1) {
    /* every rank learns whether any failed, so nobody waits forever */
    int bad = code || st != SIDETRACK_OK;
    if (cli_mpi_any(bad)) {
      if (bad && !code) code = cli_fail(EXIT_FAIL, msg);
      if (!code) code = EXIT_FAIL; /* another rank failed and said so */
    } else {
      /* merge the ranks' journals into rank 0's (each rank closed its own
       * at the end of the trace): a robust front's journal is its uq
       * batch's (sample simulations), another one's the designs' */
      cli_journal_id id;
      if (cli_problem_journal_id(pb, &id) != 0) {
        if (rank == 0)
          fprintf(stderr,
                  "sidetrack: warning: the ranks' journals are not merged: cannot make the uncertainty "
                  "study of %s\n",
                  problem);
      } else if (cli_merge_after_run(jpath, rank, nranks, &id, msg, sizeof msg) != 0)
        fprintf(stderr, "sidetrack: warning: the ranks' journals are not merged: %s\n", msg);
    }
  }
  if (!code && cli_interrupted()) /* no outputs from a front cut short */
    code = cli_fail(cli_interrupt_code(),
                    "interrupted: the journal keeps every finished evaluation; rerun with --resume");
  if (!code && rank == 0) {
    if (st != SIDETRACK_OK) {
      code = cli_fail(cli_status_code(st), msg);
    } else if ((json && sidetrack_write_pareto_json(json, pb, sidetrack_pareto_options_of(pt), res, jpath,
                                                    msg, sizeof msg)) ||
               (csv && sidetrack_write_pareto_csv(csv, pb, res, msg, sizeof msg)) ||
               (plot && sidetrack_write_pareto_plot(plot, pb, res, msg, sizeof msg))) {
      /* no partial set of outputs: main.c aborts the run's transaction */
      code = cli_fail(EXIT_USAGE, msg);
    } else if (!json || strcmp(json, "-") != 0) {
      const sidetrack_objective *o1 = sidetrack_problem_objective(pb, 0),
                                *o2 = sidetrack_problem_objective(pb, 1);
      int i1 = sidetrack_problem_metric_index(pb, o1->metric),
          i2 = sidetrack_problem_metric_index(pb, o2->metric);
      printf("sidetrack pareto %s: %s %s vs %s %s, %d points (%s), %d rank(s)\n", problem,
             o1->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o1->metric,
             o2->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o2->metric, po.points,
             sidetrack_pareto_method_name(method), nranks);
      /* each point with its design, in engineering units */
      size_t nd = sidetrack_problem_ndesign(pb);
      printf("  %5s %20s %20s", "point", o1->metric, o2->metric);
      for (size_t k = 0; k < nd; k++) printf("  %-20s", sidetrack_problem_design(pb, k)->key);
      printf("\n");
      for (size_t i = 0; i < res->npoints; i++) {
        printf("  %5zu %20.10g %20.10g", i, res->front[i].metrics[i1], res->front[i].metrics[i2]);
        for (size_t k = 0; k < nd; k++) {
          const sidetrack_param_info *info = sidetrack_param_find(sidetrack_problem_design(pb, k)->key);
          char v[64];
          printf("  %-20s",
                 cli_eng(v, sizeof v, info ? info->dim : SIDETRACK_DIM_SI, res->front[i].design[k]));
        }
        printf("%s\n", (long)i == res->knee ? "   <- knee" : "");
      }
      size_t nnd = res->nondominated ? res->nnondominated : res->npoints;
      if (resolution > 0)
        printf("  front of %zu points, one per box of %g of each objective's range, of %zu non-dominated\n",
               res->npoints, resolution, nnd);
      else
        printf("  front of %zu points (every non-dominated evaluation)\n", res->npoints);
      printf("  from %ld distinct feasible designs; %ld evaluations (%ld failed), %.2f s\n  journal %s\n",
             res->feasible_evaluations, res->evaluations, res->failed_evaluations, res->wall_s, jpath);
    }
  }
  sidetrack_pareto_destroy(pt);
  sidetrack_problem_destroy(pb);
  cli_mpi_end();
  cli_end(&cp);
  return code;
}

const cli_command cli_cmd_pareto = {
    "pareto",
    NULL,
    "PROBLEM",
    "trace the Pareto front of PROBLEM's two objectives (threads, MPI ranks)",
    "Traces the front of PROBLEM's two [objective] lines: the anchors (each\n"
    "objective alone), then --points - 2 sub-problems (epsilon bounds or weights\n"
    "between them) on --jobs threads; under mpirun the sub-problems are spread over\n"
    "the ranks and rank 0 merges. The front shown keeps one point per --resolution\n"
    "box; the JSON also holds every non-dominated evaluation (\"nondominated\").",
    options,
    "sidetrack pareto problems/pareto-overcut-vs-clearance.ini --points 8 \\\n"
    "    --json front.json --csv front.csv --plot front\n"
    "mpirun -n 2 sidetrack pareto problems/pareto-overcut-vs-clearance.ini --jobs 1",
    "0 a front was traced\n"
    "1 a sub-problem failed, or no feasible design\n"
    "2 bad input (options, problem file, journal of another problem, output paths)",
    cmd_pareto,
};
