/*
 * bench_simulate -- times the full three-stage evaluation of a problem.
 *
 *   bench_simulate [PROBLEM] [REPEATS] [RTOL...]
 *        (default problems/paper.ini, 21, the problem's rtol and 1e-8)
 *
 * For each rtol, reports per stage the steps, right-hand-side evaluations
 * and wall time, and the overhead ratio  wall / (RHS evaluations x cost of
 * one bare RHS call), the bare cost timed in a loop on the stage's initial
 * state (a ratio of 1 would mean the integrator, dense output and observer
 * cost nothing); then the median time of one three-stage evaluation with the
 * stages one after the other (serial) and on three stage threads (parallel;
 * on fewer cores the stages share them), and checks that both give the same
 * metrics bit for bit. Last, the CPU time of each stage run alone (thread CPU
 * time, medians) and what the stage threads can give on idle cores: the
 * critical path max(s1, s2 + s3) on two threads, max(s1, s2, s3) on three.
 */
#define _POSIX_C_SOURCE 200809L
#include "solve/solve.h"
#include "sidetrack.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* CPU time of the whole process (all threads), s: on a loaded machine a
 * steadier measure of the work than wall time */
static double thread_cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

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
  sidetrack_params p = *sidetrack_problem_params(pb);
  double rtols[8];
  int nr = 0;
  for (int i = 3; i < argc && nr < 8; i++) rtols[nr++] = atof(argv[i]);
  if (nr == 0) {
    rtols[nr++] = p.rtol;
    if (p.rtol != 1e-8) rtols[nr++] = 1e-8;
  }
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result res, res2;
  double *wall = calloc((size_t)reps, sizeof *wall), *wpar = calloc((size_t)reps, sizeof *wpar);
  double *cpu = calloc((size_t)reps, sizeof *cpu);
  double *sw[3];
  for (int s = 0; s < 3; s++) sw[s] = calloc((size_t)reps, sizeof(double));
  for (int k = 0; k < nr; k++) {
    p.rtol = rtols[k];
    /* serial and parallel runs interleaved, so that a change of machine load hits both */
    for (int r = 0; r < reps; r++) {
      sidetrack_sim_set_stage_threads(sim, 1);
      double t0 = st_now(), c0 = cpu_now();
      if (sidetrack_sim_run(sim, &p, &res) != SIDETRACK_OK) {
        fprintf(stderr, "bench_simulate: %s\n", sidetrack_sim_errmsg(sim));
        return 1;
      }
      wall[r] = st_now() - t0;
      cpu[r] = cpu_now() - c0;
      for (int s = 0; s < 3; s++) sw[s][r] = res.stage[s].wall_s;
      sidetrack_sim_set_stage_threads(sim, 3);
      t0 = st_now();
      if (sidetrack_sim_run(sim, &p, &res2) != SIDETRACK_OK) {
        fprintf(stderr, "bench_simulate: %s\n", sidetrack_sim_errmsg(sim));
        return 1;
      }
      wpar[r] = st_now() - t0;
      if (memcmp(&res.metrics, &res2.metrics, sizeof res.metrics) != 0) {
        fprintf(stderr, "bench_simulate: serial and parallel metrics differ\n");
        return 1;
      }
    }
    qsort(wall, (size_t)reps, sizeof *wall, cmp);
    qsort(wpar, (size_t)reps, sizeof *wpar, cmp);
    qsort(cpu, (size_t)reps, sizeof *cpu, cmp);
    printf("problem %s, method %s, rtol %g, atol %g, %d runs\n", path, sidetrack_method_name(p.method),
           p.rtol, p.atol, reps);
    printf("%-6s %8s %10s %12s %14s %10s\n", "stage", "steps", "rhs_evals", "median_ms", "bare_rhs_ns",
           "overhead");
    for (int s = 0; s < 3; s++) {
      st_stage sm;
      char msg[256];
      st_stage_init(&sm, &p, s + 1, msg, sizeof msg);
      double y[ST_MAX_NEQ], yd[ST_MAX_NEQ];
      st_stage_initial_state(&sm, y);
      y[0] += 1e-4; /* off-centre, as during the run */
      long n = 1000000;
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
    printf("three-stage evaluation, serial:   median %.3f ms (min %.3f, max %.3f), CPU %.3f ms\n",
           wall[reps / 2] * 1e3, wall[0] * 1e3, wall[reps - 1] * 1e3, cpu[reps / 2] * 1e3);
    printf("three-stage evaluation, parallel: median %.3f ms (min %.3f, max %.3f); metrics identical\n",
           wpar[reps / 2] * 1e3, wpar[0] * 1e3, wpar[reps - 1] * 1e3);
    /* each stage alone, thread CPU time */
    double sc[3];
    for (int s = 0; s < 3; s++) {
      for (int r = 0; r < reps; r++) {
        double c0 = thread_cpu_now();
        if (sidetrack_sim_run_stage(sim, &p, s + 1, &res2) != SIDETRACK_OK) return 1;
        sw[s][r] = thread_cpu_now() - c0;
      }
      qsort(sw[s], (size_t)reps, sizeof(double), cmp);
      sc[s] = sw[s][reps / 2];
    }
    double two = sc[0] > sc[1] + sc[2] ? sc[0] : sc[1] + sc[2];
    double three = sc[0] > sc[1] ? (sc[0] > sc[2] ? sc[0] : sc[2]) : (sc[1] > sc[2] ? sc[1] : sc[2]);
    printf(
        "stage CPU ms %.3f %.3f %.3f (sum %.3f); on idle cores: 2 threads %.3f ms (%.2fx), 3 threads %.3f ms "
        "(%.2fx)\n\n",
        sc[0] * 1e3, sc[1] * 1e3, sc[2] * 1e3, (sc[0] + sc[1] + sc[2]) * 1e3, two * 1e3,
        (sc[0] + sc[1] + sc[2]) / two, three * 1e3, (sc[0] + sc[1] + sc[2]) / three);
  }
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return 0;
}
