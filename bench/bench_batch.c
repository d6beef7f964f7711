/*
 * bench_batch -- a sweep-sized batch of evaluations through the library: a
 * 16 x 16 grid of operation.wob (15..60 kN) x operation.speed (1.5..8 rad/s)
 * around a problem's design, on a thread budget like the CLI's --jobs.
 *
 *   bench_batch [PROBLEM] [JOBS] [N]     (problems/paper.ini, 2, 16)
 *
 * JOBS threads in all: min(JOBS, N*N) workers, each with its own simulator
 * running the three stages on JOBS / workers threads. Prints the wall time,
 * evaluations per second and a digest of every metric of every point (a
 * sum of the bit patterns), which must not depend on JOBS.
 */
#define _POSIX_C_SOURCE 200809L
#include "base/base.h"
#include "sidetrack.h"

#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  const sidetrack_params *base;
  int n, next, failed, stage_threads;
  pthread_mutex_t lock;
  sidetrack_metrics *out;
} batch;

static void *worker(void *arg) {
  batch *b = arg;
  sidetrack_sim sim = sidetrack_sim_create();
  if (!sim) return NULL;
#ifndef BENCH_NO_STAGE_THREADS /* for timing a library without stage threads */
  sidetrack_sim_set_stage_threads(sim, b->stage_threads);
#endif
  for (;;) {
    pthread_mutex_lock(&b->lock);
    int k = b->next < b->n * b->n ? b->next++ : -1;
    pthread_mutex_unlock(&b->lock);
    if (k < 0) break;
    sidetrack_params p = *b->base;
    int i = k / b->n, j = k % b->n;
    p.W0 = 15e3 + (60e3 - 15e3) * i / (b->n - 1);
    p.theta = 1.5 + (8.0 - 1.5) * j / (b->n - 1);
    sidetrack_result r;
    if (sidetrack_sim_run(sim, &p, &r) != SIDETRACK_OK) {
      pthread_mutex_lock(&b->lock);
      b->failed++;
      pthread_mutex_unlock(&b->lock);
      memset(&b->out[k], 0, sizeof b->out[k]);
    } else {
      b->out[k] = r.metrics;
    }
  }
  sidetrack_sim_destroy(sim);
  return NULL;
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  int jobs = argc > 2 ? atoi(argv[2]) : 2;
  int n = argc > 3 ? atoi(argv[3]) : 16;
  if (jobs < 1 || jobs > 64 || n < 2 || n > 100) {
    fprintf(stderr, "usage: bench_batch [PROBLEM] [JOBS 1..64] [N 2..100]\n");
    return 2;
  }
  sidetrack_problem pb = sidetrack_problem_create();
  if (sidetrack_problem_load(pb, path) != SIDETRACK_OK || sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    fprintf(stderr, "bench_batch: %s\n", sidetrack_problem_errmsg(pb));
    return 2;
  }
  batch b;
  memset(&b, 0, sizeof b);
  b.base = sidetrack_problem_params(pb);
  b.n = n;
  b.out = calloc((size_t)n * (size_t)n, sizeof *b.out);
  pthread_mutex_init(&b.lock, NULL);
  int workers = jobs < n * n ? jobs : n * n;
  b.stage_threads = jobs / workers;
  double t0 = st_now();
  pthread_t th[64];
  int started = 0;
  for (int t = 1; t < workers; t++)
    if (pthread_create(&th[started], NULL, worker, &b) == 0) started++;
  worker(&b);
  for (int t = 0; t < started; t++) pthread_join(th[t], NULL);
  double wall = st_now() - t0;
  uint64_t digest = 0;
  for (int k = 0; k < n * n; k++) {
    const double *v = &b.out[k].overcut;
    for (size_t i = 0; i < sizeof b.out[k] / sizeof(double); i++) {
      uint64_t u;
      memcpy(&u, &v[i], sizeof u);
      digest = digest * 1099511628211ull + u;
    }
  }
  printf(
      "%dx%d batch (%s), --jobs %d: %d workers x %d stage threads, %.2f s, %.1f evaluations/s, %d failed, "
      "digest %016llx\n",
      n, n, path, jobs, workers, b.stage_threads, wall, n * n / wall, b.failed, (unsigned long long)digest);
  free(b.out);
  pthread_mutex_destroy(&b.lock);
  sidetrack_problem_destroy(pb);
  return b.failed ? 1 : 0;
}
