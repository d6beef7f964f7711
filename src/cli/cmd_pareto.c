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

#ifdef SIDETRACK_HAVE_MPI
#include <mpi.h>
#endif

#ifdef SIDETRACK_HAVE_MPI
static int mpi_share(void *ud, double *buf, size_t n, int root) {
  (void)ud;
  return MPI_Bcast(buf, (int)n, MPI_DOUBLE, root, MPI_COMM_WORLD) == MPI_SUCCESS ? 0 : -1;
}
#endif

int cmd_pareto(int argc, char **argv) {
  const char *problem = NULL, *json = NULL, *journal = NULL, *plot = NULL, *csv = NULL, *algorithm = NULL;
  long points = 8, jobs = 0, maxeval = 0;
  int resume = 0, quiet = 0;
  sidetrack_pareto_method method = SIDETRACK_PARETO_EPSILON;
  char msg[1024];
  int rank = 0, nranks = 1;
#ifdef SIDETRACK_HAVE_MPI
  /* only under a launcher: a plain run stays free of MPI start-up */
  int use_mpi = getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK");
  if (use_mpi) {
    MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &nranks);
  }
#endif
  int code = 0;
  sidetrack_problem pb = sidetrack_problem_create();
  for (int i = 0; i < argc && !code; i++) {
    const char *a = argv[i];
    int takes = strcmp(a, "--set") == 0 || strcmp(a, "--json") == 0 || strcmp(a, "--journal") == 0 ||
                strcmp(a, "--plot") == 0 || strcmp(a, "--csv") == 0 || strcmp(a, "--points") == 0 ||
                strcmp(a, "--method") == 0 || strcmp(a, "--jobs") == 0 || strcmp(a, "--algorithm") == 0 ||
                strcmp(a, "--max-evaluations") == 0;
    if (takes) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        code = cli_fail(EXIT_USAGE, msg);
        break;
      }
      const char *v = argv[++i];
      if (strcmp(a, "--json") == 0)
        json = v;
      else if (strcmp(a, "--journal") == 0)
        journal = v;
      else if (strcmp(a, "--plot") == 0)
        plot = v;
      else if (strcmp(a, "--csv") == 0)
        csv = v;
      else if (strcmp(a, "--algorithm") == 0)
        algorithm = v;
      else if (strcmp(a, "--method") == 0) {
        if (strcmp(v, "epsilon") == 0)
          method = SIDETRACK_PARETO_EPSILON;
        else if (strcmp(v, "weighted") == 0)
          method = SIDETRACK_PARETO_WEIGHTED;
        else {
          snprintf(msg, sizeof msg, "--method %s: expected epsilon or weighted", v);
          code = cli_fail(EXIT_USAGE, msg);
        }
      } else if (strcmp(a, "--set") != 0) {
        char *end = NULL;
        errno = 0;
        long n = strtol(v, &end, 10);
        if (!*v || *end || errno || n < 1 || n > 100000000) {
          snprintf(msg, sizeof msg, "%s %s: expected a positive integer", a, v);
          code = cli_fail(EXIT_USAGE, msg);
        } else if (strcmp(a, "--points") == 0)
          points = n;
        else if (strcmp(a, "--jobs") == 0)
          jobs = n;
        else
          maxeval = n;
      }
    } else if (strcmp(a, "--resume") == 0) {
      resume = 1;
    } else if (strcmp(a, "--quiet") == 0) {
      quiet = 1;
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      code = cli_fail(EXIT_USAGE, msg);
    } else if (!problem) {
      problem = a;
    } else {
      snprintf(msg, sizeof msg, "%s: unexpected argument, PROBLEM is already %s", a, problem);
      code = cli_fail(EXIT_USAGE, msg);
    }
  }
  if (!code && !problem) code = cli_fail(EXIT_USAGE, "pareto: missing PROBLEM file (see sidetrack --help)");
  if (!code) code = load_problem(pb, problem, argc, argv, 1);
  if (!code && (sidetrack_problem_nobjectives(pb) != 2 || sidetrack_problem_ndesign(pb) == 0)) {
    snprintf(msg, sizeof msg, "%s: a Pareto problem needs [design] variables and two [objective] lines",
             problem);
    code = cli_fail(EXIT_USAGE, msg);
  }
  if (!code && points < 2) code = cli_fail(EXIT_USAGE, "--points: at least 2");
  sidetrack_optimiser_options *oo = code ? NULL : sidetrack_problem_optimiser_mut(pb);
  if (!code && algorithm) snprintf(oo->algorithm, sizeof oo->algorithm, "%s", algorithm);
  if (!code && maxeval) oo->max_evaluations = maxeval;
  if (!code && sidetrack_optimiser_options_validate(oo, msg, sizeof msg) != SIDETRACK_OK)
    code = cli_fail(EXIT_USAGE, msg);
  char jpath[4096] = "";
  if (!code) {
    if (journal)
      snprintf(jpath, sizeof jpath, "%s", journal);
    else
      default_journal(problem, json, jpath, sizeof jpath);
  }
  if (!code && rank == 0 &&
      ((json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_file(csv, msg, sizeof msg) != 0) ||
       (plot && probe_file(plot, msg, sizeof msg) != 0)))
    code = cli_fail(EXIT_USAGE, msg);
  sidetrack_pareto_options po = {method, (int)points, (int)jobs, rank, nranks, NULL, NULL};
#ifdef SIDETRACK_HAVE_MPI
  if (nranks > 1) po.share = mpi_share;
#endif
  sidetrack_pareto_result res;
  memset(&res, 0, sizeof res);
  sidetrack_status st = SIDETRACK_OK;
  if (!code) {
    if (!quiet && rank == 0 && isatty(2))
      fprintf(stderr, "  tracing %ld points (%s), %d rank(s) ...\n", points,
              method == SIDETRACK_PARETO_WEIGHTED ? "weighted sums" : "epsilon-constraint", nranks);
    st = sidetrack_pareto_run(pb, &po, jpath, resume, NULL, NULL, &res, msg, sizeof msg);
  }
#ifdef SIDETRACK_HAVE_MPI
  if (nranks > 1) {
    /* every rank learns whether any failed, so nobody waits forever */
    int bad = code || st != SIDETRACK_OK, anybad = 0;
    MPI_Allreduce(&bad, &anybad, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (anybad) {
      if (bad && !code) code = cli_fail(EXIT_FAIL, msg);
      if (!code) code = EXIT_FAIL; /* another rank failed and said so */
    } else {
      long counts[2] = {res.evaluations, res.failed_evaluations}, sums[2] = {0, 0};
      MPI_Reduce(counts, sums, 2, MPI_LONG, MPI_SUM, 0, MPI_COMM_WORLD);
      int n = (int)(res.nrecords * res.reclen);
      int *ns = rank == 0 ? calloc((size_t)nranks, sizeof *ns) : NULL;
      MPI_Gather(&n, 1, MPI_INT, ns, 1, MPI_INT, 0, MPI_COMM_WORLD);
      int *displ = NULL, total = 0;
      double *all = NULL;
      if (rank == 0) {
        displ = calloc((size_t)nranks, sizeof *displ);
        for (int r = 0; r < nranks; r++) displ[r] = total, total += ns[r];
        all = malloc(((size_t)total + 1) * sizeof *all);
      }
      MPI_Gatherv(res.records, n, MPI_DOUBLE, all, ns, displ, MPI_DOUBLE, 0, MPI_COMM_WORLD);
      if (rank == 0) {
        size_t reclen = res.reclen;
        st = sidetrack_pareto_from_records(pb, all, (size_t)total / reclen, reclen, &res);
        res.evaluations = sums[0];
        res.failed_evaluations = sums[1];
        /* merge the ranks' journals into rank 0's */
        sidetrack_journal j = NULL;
        const char *keys[64];
        size_t nd = sidetrack_problem_ndesign(pb);
        for (size_t i = 0; i < nd && i < 64; i++) keys[i] = sidetrack_problem_design(pb, i)->key;
        if (st == SIDETRACK_OK &&
            sidetrack_journal_open(&j, jpath, sidetrack_problem_digest(pb), nd, keys,
                                   sidetrack_problem_nconstraints(pb), 1, msg, sizeof msg) == SIDETRACK_OK) {
          for (int r = 1; r < nranks; r++) {
            char other[4200];
            long imported = 0;
            snprintf(other, sizeof other, "%s.rank%d", jpath, r);
            if (sidetrack_journal_import(j, other, &imported, msg, sizeof msg) != SIDETRACK_OK) {
              fprintf(stderr, "sidetrack: warning: %s\n", msg);
            } else {
              remove(other);
              snprintf(other, sizeof other, "%s.rank%d-wal", jpath, r);
              remove(other);
              snprintf(other, sizeof other, "%s.rank%d-shm", jpath, r);
              remove(other);
            }
          }
          sidetrack_journal_close(j);
        }
      }
      free(ns), free(displ), free(all);
    }
  }
#endif
  if (!code && rank == 0) {
    if (st != SIDETRACK_OK) {
      code = cli_fail(st == SIDETRACK_EINVAL || st == SIDETRACK_EIO ? EXIT_USAGE : EXIT_FAIL, msg);
    } else if ((json && sidetrack_write_pareto_json(json, pb, &po, &res, jpath, msg, sizeof msg)) ||
               (csv && sidetrack_write_pareto_csv(csv, pb, &res, msg, sizeof msg)) ||
               (plot && sidetrack_write_pareto_plot(plot, pb, &res, msg, sizeof msg))) {
      /* leave no partial set of outputs */
      if (json && strcmp(json, "-") != 0) remove(json);
      if (csv) remove(csv);
      code = cli_fail(EXIT_USAGE, msg);
    } else if (!json || strcmp(json, "-") != 0) {
      const sidetrack_objective *o1 = sidetrack_problem_objective(pb, 0),
                                *o2 = sidetrack_problem_objective(pb, 1);
      int i1 = sidetrack_problem_metric_index(pb, o1->metric),
          i2 = sidetrack_problem_metric_index(pb, o2->metric);
      printf("sidetrack pareto %s: %s %s vs %s %s, %d points (%s), %d rank(s)\n", problem,
             o1->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o1->metric,
             o2->sense == SIDETRACK_MAXIMIZE ? "max" : "min", o2->metric, po.points,
             method == SIDETRACK_PARETO_WEIGHTED ? "weighted" : "epsilon", nranks);
      printf("  %5s %22s %22s\n", "point", o1->metric, o2->metric);
      for (size_t i = 0; i < res.npoints; i++)
        printf("  %5zu %22.10g %22.10g%s\n", i, res.front[i].metrics[i1], res.front[i].metrics[i2],
               (long)i == res.knee ? "   <- knee" : "");
      printf(
          "  front of %zu points from %ld distinct feasible designs; %ld evaluations (%ld failed), "
          "%.2f s\n  journal %s\n",
          res.npoints, res.feasible_evaluations, res.evaluations, res.failed_evaluations, res.wall_s, jpath);
    }
  }
  sidetrack_pareto_result_free(&res);
  sidetrack_problem_destroy(pb);
#ifdef SIDETRACK_HAVE_MPI
  if (use_mpi) MPI_Finalize();
#endif
  return code;
}
