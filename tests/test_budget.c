/*
 * test_budget -- the wall-clock budget (simulation.max_wall_time) and the
 * interrupt (sidetrack_interrupt, which the CLI's SIGINT handler calls)
 * stop every thread of an evaluation: the deadline belongs to
 * the evaluation and is handed to each stage's integrator, whichever
 * thread runs the stage.
 *
 * Each case runs the paper design over simulation.duration = 100 s (about
 * 20 s of integration per stage on an idle core, a minute serially) and
 * must end within BOUND_S of the budget or of the interrupt:
 *   - the budget 0.05 s with the stages serial (1 thread) and at once (3);
 *   - sidetrack_interrupt() from another thread 0.1 s in, serial and 3;
 *   - a batch of two rows on two threads (batch threads x stage threads),
 *     under the budget, and of four rows interrupted.
 * BOUND_S = 0.5 s is ten times the budget. What is left after the deadline
 * is at most 64 steps per stage (0.1 ms; the clock is read every 64th
 * step) plus thread start and join. Measured on the project's 2-core VM
 * at load average 9 (20 runs each), the time past the budget or the
 * interrupt: budget serial mean 0.006 s, max 0.018 s; budget on 3 stage
 * threads mean 0.007, max 0.016; two batch rows on 2 threads mean 0.021,
 * max 0.053; interrupt serial max 0.043, on 3 threads max 0.061 (these
 * include waking the interrupting thread). When the deadline was
 * thread-local and set only in the caller, the two helper
 * threads ignored it (a 0.05 s budget ended after 8.2 s).
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "sidetrack.h"

#define BUDGET_S 0.05
#define BOUND_S 0.5

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static sidetrack_params long_run(double max_wall_time) {
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.duration = 100;
  p.max_wall_time = max_wall_time;
  return p;
}

/* run the long design on `threads` stage threads; the elapsed time */
static double timed_run(int threads, double max_wall_time, sidetrack_status want, const char *words) {
  sidetrack_sim sim = sidetrack_sim_create();
  assert_non_null(sim);
  assert_int_equal(sidetrack_sim_set_stage_threads(sim, threads), SIDETRACK_OK);
  sidetrack_params p = long_run(max_wall_time);
  sidetrack_result res;
  double t0 = now();
  sidetrack_status st = sidetrack_sim_run(sim, &p, &res);
  double dt = now() - t0;
  if (st != want || !strstr(sidetrack_sim_errmsg(sim), words))
    fail_msg("threads %d: status %d (%s), want %d and '%s'", threads, (int)st, sidetrack_sim_errmsg(sim),
             (int)want, words);
  print_message("threads %d: stopped after %.3f s: %s\n", threads, dt, sidetrack_sim_errmsg(sim));
  sidetrack_sim_destroy(sim);
  return dt;
}

static void budget_on(int threads) {
  double dt = timed_run(threads, BUDGET_S, SIDETRACK_ESTEPS, "simulation.max_wall_time = 0.05 s exhausted");
  print_message("budget, threads %d: overshoot %.3f s\n", threads, dt - BUDGET_S);
  if (!(dt >= BUDGET_S && dt < BUDGET_S + BOUND_S))
    fail_msg("threads %d: a %g s budget ended the run after %.3f s (bound %g s)", threads, BUDGET_S, dt,
             BUDGET_S + BOUND_S);
}

static void budget_serial(void **state) {
  (void)state;
  budget_on(1);
}

static void budget_stage_threads(void **state) {
  (void)state;
  budget_on(3);
}

static void *interrupt_later(void *arg) {
  double delay = *(const double *)arg;
  struct timespec ts = {0, (long)(delay * 1e9)};
  nanosleep(&ts, NULL);
  sidetrack_interrupt();
  return NULL;
}

static void interrupt_on(int threads) {
  double delay = 0.1;
  pthread_t th;
  sidetrack_interrupt_clear();
  assert_int_equal(pthread_create(&th, NULL, interrupt_later, &delay), 0);
  /* no budget: only the interrupt can stop it */
  double dt = timed_run(threads, 0, SIDETRACK_EINTERRUPTED, "interrupted at t = ");
  pthread_join(th, NULL);
  sidetrack_interrupt_clear();
  print_message("interrupt, threads %d: overshoot %.3f s\n", threads, dt - delay);
  if (!(dt >= delay && dt < delay + BOUND_S))
    fail_msg("threads %d: an interrupt %g s in ended the run after %.3f s (bound %g s)", threads, delay, dt,
             delay + BOUND_S);
}

static void interrupt_serial(void **state) {
  (void)state;
  interrupt_on(1);
}

static void interrupt_stage_threads(void **state) {
  (void)state;
  interrupt_on(3);
}

static sidetrack_problem long_problem(const char *max_wall_time) {
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_set(pb, "simulation.duration=100"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_set(pb, max_wall_time), SIDETRACK_OK);
  return pb;
}

/* two rows at once on a batch's threads, each with its stage threads */
static void budget_batch_threads(void **state) {
  (void)state;
  sidetrack_problem pb = long_problem("simulation.max_wall_time=0.05");
  const char *keys[] = {"tool.L2"};
  sidetrack_batch b = sidetrack_batch_create(pb, 1, keys);
  assert_non_null(b);
  assert_int_equal(sidetrack_batch_set_jobs(b, 2), SIDETRACK_OK);
  double x[2] = {0.32, 0.33}, m[2 * 32];
  assert_true(sidetrack_batch_metric_count(b) <= 32);
  sidetrack_eval_status es[2];
  sidetrack_batch_result r;
  double t0 = now();
  assert_int_equal(sidetrack_batch_run(b, 2, x, m, es, &r), SIDETRACK_OK);
  double dt = now() - t0;
  assert_int_equal(r.failed_evaluations, 2);
  for (size_t i = 0; i < 2; i++)
    if (!strstr(sidetrack_batch_reason(b, i), "simulation.max_wall_time = 0.05 s exhausted"))
      fail_msg("row %zu: %s", i, sidetrack_batch_reason(b, i));
  print_message("budget, batch of 2 on 2 threads: overshoot %.3f s\n", dt - BUDGET_S);
  if (!(dt < BUDGET_S + BOUND_S))
    fail_msg("two rows of a %g s budget on two threads took %.3f s (bound %g s)", BUDGET_S, dt,
             BUDGET_S + BOUND_S);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

/* four rows on two batch threads, interrupted 0.1 s in: the rows under
 * way stop within a step, the others are not started (SKIPPED) */
static void interrupt_batch_threads(void **state) {
  (void)state;
  sidetrack_problem pb = long_problem("simulation.max_wall_time=0");
  const char *keys[] = {"tool.L2"};
  sidetrack_batch b = sidetrack_batch_create(pb, 1, keys);
  assert_non_null(b);
  assert_int_equal(sidetrack_batch_set_jobs(b, 2), SIDETRACK_OK);
  double x[4] = {0.32, 0.33, 0.34, 0.35}, m[4 * 32], delay = 0.1;
  assert_true(sidetrack_batch_metric_count(b) <= 32);
  sidetrack_eval_status es[4];
  sidetrack_batch_result r;
  pthread_t th;
  sidetrack_interrupt_clear();
  assert_int_equal(pthread_create(&th, NULL, interrupt_later, &delay), 0);
  double t0 = now();
  assert_int_equal(sidetrack_batch_run(b, 4, x, m, es, &r), SIDETRACK_OK);
  double dt = now() - t0;
  pthread_join(th, NULL);
  sidetrack_interrupt_clear();
  assert_true(r.stopped);
  assert_int_equal(r.evaluations, 0); /* an interrupted row is not a result */
  for (size_t i = 0; i < 4; i++) assert_int_equal(es[i], SIDETRACK_EVAL_SKIPPED);
  print_message("interrupt, batch of 4 on 2 threads: overshoot %.3f s\n", dt - delay);
  if (!(dt >= delay && dt < delay + BOUND_S))
    fail_msg("an interrupt %g s into a batch on two threads ended it after %.3f s (bound %g s)", delay, dt,
             delay + BOUND_S);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(budget_serial),        cmocka_unit_test(budget_stage_threads),
      cmocka_unit_test(interrupt_serial),     cmocka_unit_test(interrupt_stage_threads),
      cmocka_unit_test(budget_batch_threads), cmocka_unit_test(interrupt_batch_threads),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
