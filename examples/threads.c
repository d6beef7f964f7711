/*
 * threads.c -- one simulator per thread.
 *
 * Shows: the library's threading rule. A sidetrack_sim owns its SUNDIALS
 * context and integrator memories, so it must not be shared; give each
 * thread its own and the runs are independent (a problem's parameters are a
 * plain struct, copied freely). The program runs N designs on T threads,
 * then the same designs serially, and checks that the results are the same
 * to the last bit: a simulation's answer does not depend on the thread.
 *
 * Run:   ./example_threads problems/paper.ini 4 2
 *        (PROBLEM, designs, threads)
 */
#include <sidetrack.h>

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  sidetrack_params p; /* this design */
  double overcut, clearance;
  sidetrack_status st;
} job;

typedef struct {
  job *jobs;
  int njobs, nthreads, index; /* thread `index` does jobs index, index + nthreads, ... */
} share;

static void run(sidetrack_sim sim, job *jb) {
  sidetrack_result res;
  jb->st = sidetrack_sim_run(sim, &jb->p, &res);
  jb->overcut = jb->st == SIDETRACK_OK ? res.metrics.overcut * 1e3 : 0;
  jb->clearance = jb->st == SIDETRACK_OK ? res.metrics.clearance * 1e3 : 0;
}

static void *worker(void *arg) {
  share *sh = arg;
  sidetrack_sim sim = sidetrack_sim_create(); /* this thread's own */
  for (int i = sh->index; sim && i < sh->njobs; i += sh->nthreads) run(sim, &sh->jobs[i]);
  sidetrack_sim_destroy(sim);
  return NULL;
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  int n = argc > 2 ? atoi(argv[2]) : 4, nt = argc > 3 ? atoi(argv[3]) : 2;
  if (n < 1) n = 1;
  if (nt < 1) nt = 1;
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate_model(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  job *par = calloc((size_t)n, sizeof *par), *ser = calloc((size_t)n, sizeof *ser);
  pthread_t *tid = calloc((size_t)nt, sizeof *tid);
  share *sh = calloc((size_t)nt, sizeof *sh);
  if (!par || !ser || !tid || !sh) return 1;
  for (int i = 0; i < n; i++) { /* designs: tool.L2 from 250 to 400 mm */
    par[i].p = *sidetrack_problem_params(pb);
    sidetrack_params_set_si(&par[i].p, "tool.L2", 0.25 + 0.15 * i / (n > 1 ? n - 1 : 1));
    ser[i] = par[i];
  }
  for (int t = 0; t < nt; t++) {
    sh[t] = (share){par, n, nt, t};
    if (pthread_create(&tid[t], NULL, worker, &sh[t]) != 0) return 1;
  }
  for (int t = 0; t < nt; t++) pthread_join(tid[t], NULL);

  sidetrack_sim sim = sidetrack_sim_create(); /* the serial reference */
  for (int i = 0; sim && i < n; i++) run(sim, &ser[i]);
  sidetrack_sim_destroy(sim);

  int same = 1, failed = 0;
  printf("%8s %14s %14s\n", "L2 [mm]", "overcut_mm", "clearance_mm");
  for (int i = 0; i < n; i++) {
    failed += par[i].st != SIDETRACK_OK;
    same &= par[i].st == ser[i].st && memcmp(&par[i].overcut, &ser[i].overcut, sizeof(double)) == 0 &&
            memcmp(&par[i].clearance, &ser[i].clearance, sizeof(double)) == 0;
    printf("%8.1f %14.6f %14.4f\n", par[i].p.L2 * 1e3, par[i].overcut, par[i].clearance);
  }
  printf("%d designs on %d threads: %s the serial run\n", n, nt, same ? "identical to" : "DIFFERENT FROM");
  free(par), free(ser), free(tid), free(sh);
  sidetrack_problem_destroy(pb);
  return same && !failed ? 0 : 1;
}
