/*
 * bench_simulate -- times the full three-stage evaluation of a problem.
 *
 *   bench_simulate [PROBLEM] [REPEATS]     (default problems/paper.ini, 21)
 *
 * Reports, per stage, steps, right-hand-side evaluations and wall time, and
 * the overhead ratio  wall / (RHS evaluations x cost of one bare RHS call),
 * the bare cost timed in a loop on the stage's initial state. A ratio of 1
 * would mean the integrator, dense output and observer cost nothing.
 */
#define _POSIX_C_SOURCE 200809L
#include "integrate.h"
#include "sidetrack.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  int reps = argc > 2 ? atoi(argv[2]) : 21;
  if (reps < 1) reps = 1;
  sidetrack_problem pb = sidetrack_problem_create();
  if (sidetrack_problem_load(pb, path) != SIDETRACK_OK || sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    fprintf(stderr, "bench_simulate: %s\n", sidetrack_problem_errmsg(pb));
    return 2;
  }
  const sidetrack_params *p = sidetrack_problem_params(pb);
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result res;
  double *wall = calloc((size_t)reps, sizeof *wall);
  double *sw[3];
  for (int s = 0; s < 3; s++) sw[s] = calloc((size_t)reps, sizeof(double));
  for (int r = 0; r < reps; r++) {
    double t0 = st_now();
    if (sidetrack_sim_run(sim, p, &res) != SIDETRACK_OK) {
      fprintf(stderr, "bench_simulate: %s\n", sidetrack_sim_errmsg(sim));
      return 1;
    }
    wall[r] = st_now() - t0;
    for (int s = 0; s < 3; s++) sw[s][r] = res.stage[s].wall_s;
  }
  qsort(wall, (size_t)reps, sizeof *wall, cmp);
  printf("problem %s, method %s, rtol %g, atol %g, %d runs\n", path,
         p->method == SIDETRACK_CVODE ? "cvode" : "erk", p->rtol, p->atol, reps);
  printf("%-6s %8s %10s %12s %14s %10s\n", "stage", "steps", "rhs_evals", "median_ms", "bare_rhs_ns",
         "overhead");
  for (int s = 0; s < 3; s++) {
    st_stage sm;
    char msg[256];
    st_stage_init(&sm, p, s + 1, msg, sizeof msg);
    double y[ST_MAX_NEQ], yd[ST_MAX_NEQ];
    st_stage_initial_state(&sm, y);
    y[0] += 1e-4; /* off-centre, as during the run */
    long n = 2000000;
    double t0 = st_now(), acc = 0;
    for (long i = 0; i < n; i++) {
      st_stage_rhs(&sm, 1e-3 * (double)(i & 7), y, yd);
      acc += yd[sm.neq - 1];
    }
    double bare = (st_now() - t0) / (double)n;
    qsort(sw[s], (size_t)reps, sizeof(double), cmp);
    double med = sw[s][reps / 2];
    printf("%-6d %8ld %10ld %12.3f %14.1f %10.2f%s\n", s + 1, res.stage[s].steps, res.stage[s].rhs_evals,
           med * 1e3, bare * 1e9, med / ((double)res.stage[s].rhs_evals * bare), acc == 12345.0 ? "!" : "");
  }
  printf("three-stage evaluation: median %.3f ms, min %.3f ms, max %.3f ms\n", wall[reps / 2] * 1e3,
         wall[0] * 1e3, wall[reps - 1] * 1e3);
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return 0;
}
