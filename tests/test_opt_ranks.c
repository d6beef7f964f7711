/*
 * test_opt_ranks -- sidetrack_opt_set_ranks without MPI: R threads play R
 * ranks, each with its own optimiser on the same problem, joined by an
 * in-process allgather (a barrier and a shared buffer). The allgather
 * checks what MPI_Allgather would need -- every rank sends the same number
 * of bytes in the same call -- and gives up after 20 s instead of hanging,
 * so a rank left waiting (the lockstep hazard) is a test failure.
 *
 * Analytic model (test_uq.c's; c = damping.torsional, x = tool.L2):
 *   overcut_mm = 1000 x,  clearance_mm = 1000 x c / 100 - 200.
 *
 * Checked:
 * - lockstep (robust problem, 16 samples): on 2 and 3 ranks the best
 *   design, all metrics and constraints are bit-identical to the serial
 *   run, with the same evaluation count and status; the ranks together
 *   evaluate exactly the serial simulations (each row on one rank) and
 *   each rank only its share;
 * - a stop asked on ONE rank (sidetrack_opt_stop from its evaluator, as a
 *   signal would land on one process) stops every rank at the same design:
 *   all return stopped with the same evaluation count, nobody waits;
 * - max_time is decided by the agreed clock: every rank ends after the
 *   first design with MAXTIME_REACHED;
 * - dealt starts (deterministic problem, 5 starts): on 2 and 3 ranks the
 *   serial --jobs 1 result, best_id included, the evaluations summed;
 * - a rank whose journal cannot be opened fails every rank (EIO on the
 *   others) instead of leaving them in a gather;
 * - set_ranks refuses a rank outside 0..R-1 and R > 1 without a gather.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sidetrack.h"
#include "test_ranks.h"

#define TMPDIR_TAG "opt_ranks"
#include "test_tmpdir.h"

#define MAXR 4

/* ---- the analytic evaluator, counting, optionally stopping its optimiser */

typedef struct {
  _Atomic long calls;
  long stop_after; /* 0: never */
  sidetrack_opt opt;
} evalctx;

static sidetrack_status analytic(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                 char *reason, size_t n) {
  evalctx *c = ud;
  (void)reason, (void)n;
  long k = ++c->calls;
  if (c->stop_after && k == c->stop_after) sidetrack_opt_stop(c->opt);
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  m[sidetrack_metric_index("overcut_mm")] = 1000 * p->L2;
  m[sidetrack_metric_index("clearance_mm")] = 1000 * p->L2 * p->c_t / 100 - 200;
  return SIDETRACK_OK;
}

#define ROBUST_WITH(optimiser_extra)                           \
  "[design]\ntool.L2 = 200 mm, 500 mm, 450 mm\n"               \
  "[objective]\novercut_mm.p90 = minimize\n"                   \
  "[constraints]\nclearance_mm.min >= 10\n"                    \
  "[optimiser]\nalgorithm = cobyla\nmax_evaluations = 200\n"   \
  "xtol_rel = 1e-6\n" optimiser_extra                          \
  "[uncertain]\n"                                              \
  "damping.torsional = uniform(50 N*m*s/rad, 150 N*m*s/rad)\n" \
  "damping.lateral = uniform(1000 N*s/m, 9000 N*s/m)\n"        \
  "samples = 16\n"
#define ROBUST ROBUST_WITH("")

#define DETERMINISTIC                                       \
  "[design]\ntool.L2 = 200 mm, 500 mm, 450 mm\n"            \
  "[objective]\novercut_mm = minimize\n"                    \
  "[constraints]\nclearance_mm >= 10\n"                     \
  "[optimiser]\nalgorithm = cobyla\nmax_evaluations = 40\n" \
  "xtol_rel = 1e-6\n"

/* One rank's run, kept for comparison. */
typedef struct {
  sidetrack_problem pb;
  world *w;
  rank_ref ref;
  int nranks, starts;
  long stop_after; /* on rank 1 only */
  const char *journal;
  evalctx ec;
  sidetrack_status st;
  sidetrack_opt_result res;
  double best_x[8], best_m[64], best_c[8];
  long evaluations, best_id;
  int stopped, feasible;
  char status[32], err[256];
} rank_run;

static void *run_rank(void *arg) {
  rank_run *r = arg;
  sidetrack_opt opt = sidetrack_opt_create(r->pb);
  r->ec.opt = opt;
  r->ec.stop_after = r->ref.rank == 1 ? r->stop_after : 0;
  sidetrack_opt_set_evaluator(opt, analytic, &r->ec);
  sidetrack_opt_set_starts(opt, r->starts, 2);
  if (r->journal) {
    char path[600];
    snprintf(path, sizeof path, "%s/%s.rank%d", dir, r->journal, r->ref.rank);
    sidetrack_opt_set_journal(opt, path, 0);
  }
  if (r->nranks > 1) sidetrack_opt_set_ranks(opt, r->ref.rank, r->nranks, fake_allgather, &r->ref);
  r->st = sidetrack_opt_run(opt, &r->res);
  size_t nm = sidetrack_problem_metric_count(r->pb), nc = sidetrack_problem_nconstraints(r->pb);
  if (r->res.best_design) memcpy(r->best_x, r->res.best_design, r->res.ndesign * sizeof(double));
  if (r->res.best_metrics) memcpy(r->best_m, r->res.best_metrics, nm * sizeof(double));
  if (r->res.best_constraints) memcpy(r->best_c, r->res.best_constraints, nc * sizeof(double));
  r->evaluations = r->res.evaluations;
  r->best_id = r->res.best_id;
  r->stopped = r->res.stopped;
  r->feasible = r->res.feasible;
  snprintf(r->status, sizeof r->status, "%s", r->res.status ? r->res.status : "");
  snprintf(r->err, sizeof r->err, "%s", sidetrack_opt_errmsg(opt));
  sidetrack_opt_destroy(opt);
  return NULL;
}

/* Run on nranks thread-ranks (1: the serial run, no set_ranks). */
static void run_world(sidetrack_problem pb, int nranks, int starts, long stop_after, const char *journal,
                      rank_run *out, world *w) {
  memset(w, 0, sizeof *w);
  pthread_mutex_init(&w->mu, NULL);
  pthread_cond_init(&w->cv, NULL);
  w->nranks = nranks;
  pthread_t th[MAXR];
  for (int r = 0; r < nranks; r++) {
    memset(&out[r], 0, sizeof out[r]);
    out[r].pb = pb, out[r].w = w, out[r].nranks = nranks, out[r].starts = starts;
    out[r].stop_after = stop_after, out[r].journal = journal;
    out[r].ref.w = w, out[r].ref.rank = r;
    assert_int_equal(pthread_create(&th[r], NULL, run_rank, &out[r]), 0);
  }
  for (int r = 0; r < nranks; r++) pthread_join(th[r], NULL);
  free(w->buf);
  pthread_cond_destroy(&w->cv);
  pthread_mutex_destroy(&w->mu);
  assert_false(w->timeout);  /* no rank was left waiting */
  assert_false(w->mismatch); /* every gather was the same call on every rank */
}

static void assert_same_run(const rank_run *a, const rank_run *b, size_t nm, size_t nc) {
  assert_int_equal(a->st, b->st);
  assert_string_equal(a->status, b->status);
  assert_int_equal(a->evaluations, b->evaluations);
  assert_int_equal(a->feasible, b->feasible);
  assert_memory_equal(a->best_x, b->best_x, sizeof(double));
  assert_memory_equal(a->best_m, b->best_m, nm * sizeof(double));
  assert_memory_equal(a->best_c, b->best_c, nc * sizeof(double));
}

static void test_lockstep_equals_serial(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("robust", ROBUST, SIDETRACK_OK);
  size_t nm = sidetrack_problem_metric_count(pb), nc = sidetrack_problem_nconstraints(pb);
  world w;
  rank_run serial[1], ranks[MAXR];
  run_world(pb, 1, 1, 0, NULL, serial, &w);
  assert_int_equal(serial[0].st, SIDETRACK_OK);
  assert_true(serial[0].feasible && serial[0].evaluations > 5);
  long sims = serial[0].ec.calls;
  assert_int_equal(sims, 17 * serial[0].evaluations); /* nominal + 16 samples per design, no journal */
  for (int R = 2; R <= 3; R++) {
    run_world(pb, R, 1, 0, NULL, ranks, &w);
    long total = 0;
    for (int r = 0; r < R; r++) {
      assert_same_run(&serial[0], &ranks[r], nm, nc);
      assert_int_equal(ranks[r].best_id, serial[0].best_id);
      /* row i of each design on rank i % R: 17 rows -> ceil or floor of 17/R */
      long share = (17 / R + (r < 17 % R)) * serial[0].evaluations;
      assert_int_equal(ranks[r].ec.calls, share);
      total += ranks[r].ec.calls;
    }
    assert_int_equal(total, sims);
    /* one row gather per design plus one agreement per design, plus the
     * journal set-up agreement */
    assert_int_equal(w.calls, 2 * serial[0].evaluations + 1);
  }
  sidetrack_problem_destroy(pb);
}

static void test_lockstep_stop_on_one_rank(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("robust_stop", ROBUST, SIDETRACK_OK);
  world w;
  rank_run ranks[MAXR];
  /* rank 1 holds 8 of the 17 rows of a design: stop during the 4th design */
  run_world(pb, 2, 1, 3 * 8 + 2, NULL, ranks, &w);
  for (int r = 0; r < 2; r++) {
    assert_true(ranks[r].stopped);
    assert_string_equal(ranks[r].status, "INTERRUPTED");
    /* the design under way when the stop came is not counted: 3 finished */
    assert_int_equal(ranks[r].evaluations, 3);
  }
  sidetrack_problem_destroy(pb);
}

static void test_lockstep_max_time(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("robust_time", ROBUST_WITH("max_time = 1e-9 s\n"), SIDETRACK_OK);
  world w;
  rank_run ranks[MAXR];
  run_world(pb, 2, 1, 0, NULL, ranks, &w);
  for (int r = 0; r < 2; r++) {
    assert_int_equal(ranks[r].st, SIDETRACK_OK);
    assert_false(ranks[r].stopped);
    assert_string_equal(ranks[r].status, "MAXTIME_REACHED");
    assert_int_equal(ranks[r].evaluations, 1);
  }
  sidetrack_problem_destroy(pb);
}

static void test_dealt_starts(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("dealt", DETERMINISTIC, SIDETRACK_OK);
  size_t nm = sidetrack_problem_metric_count(pb), nc = sidetrack_problem_nconstraints(pb);
  world w;
  rank_run serial[1], ranks[MAXR];
  /* the serial reference on one thread: ids in start order */
  memset(&w, 0, sizeof w);
  run_world(pb, 1, 5, 0, NULL, serial, &w);
  assert_int_equal(serial[0].st, SIDETRACK_OK);
  assert_true(serial[0].feasible);
  for (int R = 2; R <= 3; R++) {
    run_world(pb, R, 5, 0, NULL, ranks, &w);
    long total = 0;
    for (int r = 0; r < R; r++) {
      assert_same_run(&serial[0], &ranks[r], nm, nc);
      total += ranks[r].ec.calls;
    }
    /* each start ran on one rank only: the simulations add up */
    assert_int_equal(total, serial[0].ec.calls);
    assert_int_equal(w.calls, 2); /* the set-up agreement and the result */
  }
  sidetrack_problem_destroy(pb);
}

/* The serial best_id is that of a --jobs 1 run (set_starts threads = 2
 * above would number by completion): check it on one thread. */
static void test_dealt_best_id(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("dealt_id", DETERMINISTIC, SIDETRACK_OK);
  sidetrack_opt opt = sidetrack_opt_create(pb);
  evalctx ec = {0, 0, opt};
  sidetrack_opt_set_evaluator(opt, analytic, &ec);
  sidetrack_opt_set_starts(opt, 5, 1);
  sidetrack_opt_result res;
  assert_int_equal(sidetrack_opt_run(opt, &res), SIDETRACK_OK);
  long id = res.best_id;
  sidetrack_opt_destroy(opt);
  world w;
  rank_run ranks[MAXR];
  run_world(pb, 2, 5, 0, NULL, ranks, &w);
  assert_int_equal(ranks[0].best_id, id);
  assert_int_equal(ranks[1].best_id, id);
  sidetrack_problem_destroy(pb);
}

static void test_journal_fails_on_one_rank(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("jfail", ROBUST, SIDETRACK_OK);
  /* rank 1's journal is a directory: it cannot be opened */
  char path[600];
  snprintf(path, sizeof path, "%s/j.sqlite.rank1", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  world w;
  rank_run ranks[MAXR];
  run_world(pb, 2, 1, 0, "j.sqlite", ranks, &w);
  assert_int_not_equal(ranks[1].st, SIDETRACK_OK);
  assert_int_equal(ranks[0].st, SIDETRACK_EIO);
  assert_non_null(strstr(ranks[0].err, "another rank could not open its journal"));
  assert_int_equal(ranks[0].ec.calls + ranks[1].ec.calls, 0);
  /* the same for dealt starts */
  sidetrack_problem pd = tmp_problem("jfail_d", DETERMINISTIC, SIDETRACK_OK);
  snprintf(path, sizeof path, "%s/k.sqlite.rank1", dir);
  assert_int_equal(mkdir(path, 0700), 0);
  run_world(pd, 2, 2, 0, "k.sqlite", ranks, &w);
  assert_int_not_equal(ranks[1].st, SIDETRACK_OK);
  assert_int_equal(ranks[0].st, SIDETRACK_EIO);
  sidetrack_problem_destroy(pd);
  sidetrack_problem_destroy(pb);
}

static void test_set_ranks_checks(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("checks", DETERMINISTIC, SIDETRACK_OK);
  sidetrack_opt opt = sidetrack_opt_create(pb);
  rank_ref rr = {NULL, 0};
  assert_int_equal(sidetrack_opt_set_ranks(opt, 2, 2, fake_allgather, &rr), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_opt_set_ranks(opt, -1, 2, fake_allgather, &rr), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_opt_set_ranks(opt, 0, 0, fake_allgather, &rr), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_opt_set_ranks(opt, 0, 2, NULL, NULL), SIDETRACK_EINVAL);
  assert_non_null(strstr(sidetrack_opt_errmsg(opt), "gather"));
  assert_int_equal(sidetrack_opt_set_ranks(opt, 0, 1, NULL, NULL), SIDETRACK_OK);
  assert_int_equal(sidetrack_opt_set_ranks(NULL, 0, 1, NULL, NULL), SIDETRACK_EINVAL);
  sidetrack_opt_destroy(opt);
  sidetrack_problem_destroy(pb);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lockstep_equals_serial), cmocka_unit_test(test_lockstep_stop_on_one_rank),
      cmocka_unit_test(test_lockstep_max_time),      cmocka_unit_test(test_dealt_starts),
      cmocka_unit_test(test_dealt_best_id),          cmocka_unit_test(test_journal_fails_on_one_rank),
      cmocka_unit_test(test_set_ranks_checks),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
