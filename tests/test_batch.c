/*
 * test_batch -- the batch evaluator (sidetrack_batch_*): rows set the right
 * keys, results do not depend on threads, failures are captured per row,
 * the journal answers a second run and a resumed run, ranks deal rows
 * i % nranks, stop leaves rows SKIPPED, and one row through the real
 * simulation equals sidetrack_sim_run of the same parameters bit for bit.
 *
 * Statistics mode (sidetrack_batch_create_uncertain): a row's values are
 * the nominal base metrics and statistics over the problem's samples,
 * checked against the closed form below evaluated on the sample set, with
 * failed samples and a failed nominal model naming themselves, threads and
 * ranks giving the serial rows, and the journal shared with a uq handle.
 *
 * Closed form (analytic evaluator): with u = tool.L2 and w = operation.wob,
 *   overcut_mm   = 1000 u^2 + w / 1000
 *   clearance_mm = u - w
 * and a scripted failure where u > 0.45.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sidetrack.h"

static char dir[256];

typedef struct {
  _Atomic long calls;
} analytic;

static sidetrack_status closed_form(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                    char *reason, size_t n) {
  analytic *a = ud;
  a->calls++;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  if (p->L2 > 0.45) {
    snprintf(reason, n, "scripted failure at L2 = %g", p->L2);
    return SIDETRACK_ESOLVER;
  }
  m[sidetrack_metric_index("overcut_mm")] = 1000 * p->L2 * p->L2 + p->W0 / 1000;
  m[sidetrack_metric_index("clearance_mm")] = p->L2 - p->W0;
  return SIDETRACK_OK;
}

static sidetrack_problem paper(void) {
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate_model(pb), SIDETRACK_OK);
  return pb;
}

static const char *keys[2] = {"tool.L2", "operation.wob"};
#define NROWS 12
static double designs[NROWS * 2];

static void fill_designs(void) {
  for (int i = 0; i < NROWS; i++) {
    designs[2 * i] = 0.25 + 0.02 * i; /* L2 0.25 .. 0.47: the last rows fail */
    designs[2 * i + 1] = 10000.0 + 1000.0 * i;
  }
}

static void check_rows(const double *m, const sidetrack_eval_status *st, sidetrack_batch b) {
  size_t nm = sidetrack_metric_count();
  int io = sidetrack_metric_index("overcut_mm"), ic = sidetrack_metric_index("clearance_mm");
  for (int i = 0; i < NROWS; i++) {
    double u = designs[2 * i], w = designs[2 * i + 1];
    if (u > 0.45) {
      assert_int_equal(st[i], SIDETRACK_EVAL_FAILED);
      assert_non_null(strstr(sidetrack_batch_reason(b, (size_t)i), "scripted failure"));
      assert_true(isnan(m[(size_t)i * nm + (size_t)io]));
    } else {
      assert_int_equal(st[i], SIDETRACK_EVAL_OK);
      assert_string_equal(sidetrack_batch_reason(b, (size_t)i), "");
      /* the same expression, so exactly equal: the row set exactly its keys */
      assert_true(m[(size_t)i * nm + (size_t)io] == 1000 * u * u + w / 1000);
      assert_true(m[(size_t)i * nm + (size_t)ic] == u - w);
    }
  }
}

static void test_rows_threads_failures(void **state) {
  (void)state;
  fill_designs();
  sidetrack_problem pb = paper();
  size_t nm = sidetrack_metric_count();
  double m1[NROWS * 32], m2[NROWS * 32];
  sidetrack_eval_status s1[NROWS], s2[NROWS];
  for (int jobs = 1; jobs <= 3; jobs += 2) {
    analytic a = {0};
    sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
    assert_non_null(b);
    assert_int_equal(sidetrack_batch_set_jobs(b, jobs), SIDETRACK_OK);
    sidetrack_batch_set_evaluator(b, closed_form, &a);
    sidetrack_batch_result r;
    assert_int_equal(sidetrack_batch_run(b, NROWS, designs, jobs == 1 ? m1 : m2, jobs == 1 ? s1 : s2, &r),
                     SIDETRACK_OK);
    assert_int_equal(r.evaluations, NROWS);
    long nfail = 0;
    for (int i = 0; i < NROWS; i++) nfail += designs[2 * i] > 0.45;
    assert_true(nfail >= 1);
    assert_int_equal(r.failed_evaluations, nfail);
    assert_int_equal(r.cached_evaluations, 0);
    assert_int_equal(a.calls, NROWS);
    check_rows(jobs == 1 ? m1 : m2, jobs == 1 ? s1 : s2, b);
    sidetrack_batch_destroy(b);
  }
  assert_memory_equal(s1, s2, sizeof s1);
  for (size_t i = 0; i < NROWS * nm; i++) assert_true(isnan(m1[i]) ? isnan(m2[i]) : m1[i] == m2[i]);
  sidetrack_problem_destroy(pb);
}

static void test_bad_keys(void **state) {
  (void)state;
  sidetrack_problem pb = paper();
  const char *unknown[1] = {"tool.nonsense"}, *choice[1] = {"simulation.method"},
             *twice[2] = {"tool.L2", "tool.L2"};
  assert_null(sidetrack_batch_create(pb, 1, unknown));
  assert_null(sidetrack_batch_create(pb, 1, choice));
  assert_null(sidetrack_batch_create(pb, 2, twice));
  assert_null(sidetrack_batch_create(NULL, 0, NULL));
  sidetrack_batch_destroy(NULL);
  sidetrack_problem_destroy(pb);
}

/* rows in a journal file (read-only; the batch that wrote it closed) */
static long journal_rows(const char *path) {
  sidetrack_journal j = NULL;
  char msg[512];
  assert_int_equal(sidetrack_journal_open_read(&j, path, msg, sizeof msg), SIDETRACK_OK);
  long n = sidetrack_journal_count(j);
  sidetrack_journal_close(j);
  return n;
}

static void test_journal_cache_and_resume(void **state) {
  (void)state;
  fill_designs();
  sidetrack_problem pb = paper();
  char path[512];
  snprintf(path, sizeof path, "%s/batch.journal.sqlite", dir);
  double m[NROWS * 32];
  sidetrack_eval_status st[NROWS];
  sidetrack_batch_result r;
  analytic a = {0};
  /* first run: the first 7 rows only, as if interrupted */
  sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  sidetrack_batch_set_jobs(b, 2);
  assert_int_equal(sidetrack_batch_set_journal(b, path, 0), SIDETRACK_OK);
  assert_int_equal(sidetrack_batch_run(b, 7, designs, m, st, &r), SIDETRACK_OK);
  assert_int_equal(a.calls, 7);
  /* the same handle: a second run over all rows simulates only the 5 new */
  assert_int_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  assert_int_equal(a.calls, 12);
  assert_int_equal(r.cached_evaluations, 7);
  check_rows(m, st, b);
  sidetrack_batch_destroy(b);
  assert_int_equal(journal_rows(path), NROWS); /* the cached rows are not journaled again */
  /* a new handle without resume refuses the non-empty journal */
  b = sidetrack_batch_create(pb, 2, keys);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  sidetrack_batch_set_journal(b, path, 0);
  assert_int_not_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  sidetrack_batch_destroy(b);
  /* with resume: everything from the journal, failures and reasons included */
  b = sidetrack_batch_create(pb, 2, keys);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  sidetrack_batch_set_journal(b, path, 1);
  assert_int_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  assert_int_equal(a.calls, 12);
  assert_int_equal(r.cached_evaluations, NROWS);
  check_rows(m, st, b);
  sidetrack_batch_destroy(b);
  assert_int_equal(journal_rows(path), NROWS);
  /* another set of keys is another digest: refused */
  const char *other[2] = {"tool.L3", "operation.wob"};
  b = sidetrack_batch_create(pb, 2, other);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  sidetrack_batch_set_journal(b, path, 1);
  assert_int_not_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  assert_true(strlen(sidetrack_batch_errmsg(b)) > 0);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

static void test_ranks(void **state) {
  (void)state;
  fill_designs();
  sidetrack_problem pb = paper();
  double m[NROWS * 32];
  sidetrack_eval_status st[NROWS];
  sidetrack_batch_result r;
  analytic a = {0};
  sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  assert_int_not_equal(sidetrack_batch_set_ranks(b, 3, 3, NULL, NULL), SIDETRACK_OK);
  assert_int_equal(sidetrack_batch_set_ranks(b, 1, 3, NULL, NULL), SIDETRACK_OK);
  assert_int_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  assert_int_equal(r.evaluations, NROWS / 3);
  for (int i = 0; i < NROWS; i++) assert_int_equal(st[i] == SIDETRACK_EVAL_SKIPPED, i % 3 != 1);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

/* A fake transport: three "ranks" run one after the other in this process;
 * the gather of the last one sees every block (earlier ranks' blocks are
 * recorded when they gather). Rank r's result must equal the serial batch. */
typedef struct {
  char *blocks[3];
  size_t bytes;
  int rank;
} fake_mpi;

static int fake_gather(void *ud, const void *send, size_t bytes, void *recv) {
  fake_mpi *f = ud;
  f->bytes = bytes;
  memset(recv, 0, 3 * bytes); /* ranks that have not run yet: empty blocks */
  free(f->blocks[f->rank]);
  f->blocks[f->rank] = malloc(bytes);
  memcpy(f->blocks[f->rank], send, bytes);
  for (int r = 0; r < 3; r++)
    if (f->blocks[r]) memcpy((char *)recv + (size_t)r * bytes, f->blocks[r], bytes);
  return 0;
}

static void test_gather(void **state) {
  (void)state;
  fill_designs();
  sidetrack_problem pb = paper();
  double m[NROWS * 32];
  sidetrack_eval_status st[NROWS];
  sidetrack_batch_result r;
  analytic a = {0};
  fake_mpi f = {{NULL, NULL, NULL}, 0, 0};
  for (f.rank = 0; f.rank < 3; f.rank++) {
    sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
    sidetrack_batch_set_evaluator(b, closed_form, &a);
    assert_int_equal(sidetrack_batch_set_ranks(b, f.rank, 3, fake_gather, &f), SIDETRACK_OK);
    assert_int_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
    if (f.rank == 2) { /* the last rank sees all three blocks */
      check_rows(m, st, b);
      assert_int_equal(r.evaluations, NROWS);
    }
    sidetrack_batch_destroy(b);
  }
  assert_int_equal(a.calls, NROWS); /* each row simulated by exactly one rank */
  for (int k = 0; k < 3; k++) free(f.blocks[k]);
  sidetrack_problem_destroy(pb);
}

/* stop from inside the progress callback: no row starts after it */
static void stop_at_three(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                          int feas) {
  (void)ev, (void)limit, (void)best, (void)feas;
  if (done == 3) sidetrack_batch_stop(*(sidetrack_batch *)ud);
}

static void test_stop(void **state) {
  (void)state;
  fill_designs();
  sidetrack_problem pb = paper();
  double m[NROWS * 32];
  sidetrack_eval_status st[NROWS];
  sidetrack_batch_result r;
  analytic a = {0};
  sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
  sidetrack_batch_set_evaluator(b, closed_form, &a);
  sidetrack_batch_set_jobs(b, 1);
  sidetrack_batch_set_progress(b, stop_at_three, &b);
  assert_int_equal(sidetrack_batch_run(b, NROWS, designs, m, st, &r), SIDETRACK_OK);
  assert_true(r.stopped);
  assert_int_equal(r.evaluations, 3);
  for (int i = 0; i < NROWS; i++) assert_int_equal(st[i] == SIDETRACK_EVAL_SKIPPED, i >= 3);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

/* The default evaluator is the full simulation: a row equals
 * sidetrack_sim_run with the same keys set (short run to keep it fast). */
static void test_simulation_row(void **state) {
  (void)state;
  sidetrack_problem pb = paper();
  assert_int_equal(sidetrack_problem_set(pb, "simulation.duration=0.02"), SIDETRACK_OK);
  double d[2] = {0.3, 20000.0};
  double m[32], ref[32];
  sidetrack_eval_status st;
  sidetrack_batch_result r;
  sidetrack_batch b = sidetrack_batch_create(pb, 2, keys);
  assert_int_equal(sidetrack_batch_run(b, 1, d, m, &st, &r), SIDETRACK_OK);
  assert_int_equal(st, SIDETRACK_EVAL_OK);
  sidetrack_params p = *sidetrack_problem_params(pb);
  p.L2 = d[0];
  p.W0 = d[1];
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result res;
  assert_int_equal(sidetrack_sim_run(sim, &p, &res), SIDETRACK_OK);
  sidetrack_metrics_vector(&res, ref);
  for (size_t k = 0; k < sidetrack_metric_count(); k++) assert_true(m[k] == ref[k]);
  /* an impossible row (L2 < 0) fails with the validator's reason, not a crash */
  d[0] = -1;
  assert_int_equal(sidetrack_batch_run(b, 1, d, m, &st, &r), SIDETRACK_OK);
  assert_int_equal(st, SIDETRACK_EVAL_FAILED);
  assert_non_null(strstr(sidetrack_batch_reason(b, 0), "tool.L2"));
  sidetrack_sim_destroy(sim);
  sidetrack_batch_destroy(b);
  sidetrack_problem_destroy(pb);
}

/* ---- statistics mode */

/* c = damping.torsional, b = damping.lateral (uncertain), u = tool.L2:
 *   overcut_mm = 1000 u, clearance_mm = 1000 u c / 100 - 200, stick_slip = b;
 * fails when u > 0.45 (every row of the design, nominal included) or when
 * u c > 56 (at u = 0.4 the samples with c > 140 only). */
static sidetrack_status uncertain_form(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                       char *reason, size_t n) {
  analytic *a = ud;
  a->calls++;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  if (p->L2 > 0.45 || p->L2 * p->c_t > 56) {
    snprintf(reason, n, "scripted failure at L2 = %g, c = %g", p->L2, p->c_t);
    return SIDETRACK_ESOLVER;
  }
  m[sidetrack_metric_index("overcut_mm")] = 1000 * p->L2;
  m[sidetrack_metric_index("clearance_mm")] = 1000 * p->L2 * p->c_t / 100 - 200;
  m[sidetrack_metric_index("stick_slip")] = p->c_b;
  return SIDETRACK_OK;
}

static sidetrack_problem robust_problem(void) {
  char path[300];
  snprintf(path, sizeof path, "%s/robust.ini", dir);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f,
          "[problem]\nbase = %s/problems/paper.ini\n"
          "[design]\ntool.L2 = 200 mm, 500 mm\n"
          "[objective]\novercut_mm.p90 = minimize\n"
          "[constraints]\nclearance_mm.min >= 10\n"
          "[uncertain]\ndamping.torsional = uniform(50 N*m*s/rad, 150 N*m*s/rad)\n"
          "damping.lateral = uniform(1000 N*s/m, 9000 N*s/m)\nsamples = 16\n",
          getcwd((char[4096]){0}, 4096));
  fclose(f);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, path), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  return pb;
}

static void test_uncertain_rows(void **state) {
  (void)state;
  sidetrack_problem pb = robust_problem();
  size_t nb = sidetrack_metric_count();
  char msg[300];
  /* the metric list: base, the file's statistics, then the added ones */
  assert_int_equal(sidetrack_problem_add_metric(pb, "clearance_mm.mean"), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(pb));
  assert_int_equal(sidetrack_problem_add_metric(pb, "stick_slip.max"), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(pb));
  assert_int_equal(sidetrack_problem_add_metric(pb, "overcut_mm.p90"), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(pb));
  assert_int_equal(sidetrack_problem_add_metric(pb, "clearance_mm.p100"), SIDETRACK_EKEY);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(pb));
  assert_int_equal(sidetrack_problem_metric_count(pb), nb + 4);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK); /* keeps the added ones */
  assert_int_equal(sidetrack_problem_metric_count(pb), nb + 4);
  assert_string_equal(sidetrack_problem_metric_name(pb, nb), "overcut_mm.p90");
  assert_string_equal(sidetrack_problem_metric_name(pb, nb + 2), "clearance_mm.mean");
  assert_string_equal(sidetrack_problem_metric_name(pb, nb + 3), "stick_slip.max");
  sidetrack_problem plain = paper();
  assert_int_equal(sidetrack_problem_add_metric(plain, "clearance_mm.mean"), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(plain));
  assert_null(sidetrack_batch_create_uncertain(plain, 1, keys));
  sidetrack_problem_destroy(plain);
  const char *ukey[1] = {"damping.torsional"};
  assert_null(sidetrack_batch_create_uncertain(pb, 1, ukey)); /* a row key that is uncertain */

  double s[32];
  assert_int_equal(sidetrack_uq_samples(pb, sidetrack_problem_uq_options(pb), s, msg, sizeof msg),
                   SIDETRACK_OK);
  double cmin = INFINITY, csum = 0, bmax = -INFINITY;
  size_t over140 = 0, first140 = 0;
  for (size_t i = 0; i < 16; i++) {
    cmin = fmin(cmin, s[2 * i]), csum += s[2 * i], bmax = fmax(bmax, s[2 * i + 1]);
    if (s[2 * i] > 140 && over140++ == 0) first140 = i + 1;
  }
  assert_true(over140 > 0); /* the u = 0.4 row has a failing sample */

  const double x[3] = {0.3, 0.4, 0.46};
  double m[3 * 64], ref[3 * 64];
  sidetrack_eval_status st[3], rst[3];
  sidetrack_batch_result r;
  analytic a = {0};
  char jpath[300];
  snprintf(jpath, sizeof jpath, "%s/robust.sqlite", dir);
  sidetrack_batch b = sidetrack_batch_create_uncertain(pb, 1, keys); /* keys[0] = tool.L2 */
  assert_non_null(b);
  assert_int_equal(sidetrack_batch_metric_count(b), nb + 4);
  sidetrack_batch_set_evaluator(b, uncertain_form, &a);
  sidetrack_batch_set_jobs(b, 3);
  sidetrack_batch_set_journal(b, jpath, 0);
  assert_int_equal(sidetrack_batch_run(b, 3, x, m, st, &r), SIDETRACK_OK);
  assert_int_equal(r.evaluations, 3 * 17); /* simulations: nominal + 16 samples per row */
  assert_int_equal(a.calls, 3 * 17);
  /* row 0: closed forms on the sample set (same expressions: exact) */
  assert_int_equal(st[0], SIDETRACK_EVAL_OK);
  int io = sidetrack_metric_index("overcut_mm"), ic = sidetrack_metric_index("clearance_mm");
  assert_true(m[io] == 1000 * 0.3);
  assert_true(m[ic] == 1000 * 0.3 * 100.0 / 100 - 200); /* nominal c = 100 */
  assert_true(m[nb] == 1000 * 0.3);                     /* p90 of a constant */
  assert_true(m[nb + 1] == 1000 * 0.3 * cmin / 100 - 200);
  assert_true(fabs(m[nb + 2] - (1000 * 0.3 * (csum / 16) / 100 - 200)) <= 1e-12);
  assert_true(m[nb + 3] == bmax);
  /* row 1: its first sample with c > 140 fails it, and says which */
  assert_int_equal(st[1], SIDETRACK_EVAL_FAILED);
  char want[64];
  snprintf(want, sizeof want, "sample %zu of 16 failed: scripted failure", first140);
  assert_non_null(strstr(sidetrack_batch_reason(b, 1), want));
  size_t nm = nb + 4;
  assert_true(isnan(m[nm + nb]));
  /* row 2: the nominal model fails first */
  assert_int_equal(st[2], SIDETRACK_EVAL_FAILED);
  assert_non_null(strstr(sidetrack_batch_reason(b, 2), "nominal model: scripted failure"));
  memcpy(ref, m, 3 * nm * sizeof *m);
  memcpy(rst, st, sizeof st);
  sidetrack_batch_destroy(b);

  /* a uq handle at u = 0.3 (keys: the design key, then the uncertain ones)
   * is answered entirely from that journal, with the same statistics */
  sidetrack_uq uq = sidetrack_uq_create(pb);
  sidetrack_uq_set_evaluator(uq, uncertain_form, &a);
  sidetrack_uq_set_journal(uq, jpath, 1);
  sidetrack_uq_result ur;
  assert_int_equal(sidetrack_uq_run(uq, &x[0], &ur), SIDETRACK_OK);
  assert_int_equal(ur.cached_evaluations, 17);
  double um[64];
  assert_int_equal(sidetrack_uq_problem_metrics(uq, &ur, um, msg, sizeof msg), SIDETRACK_OK);
  for (size_t k = 0; k < nm; k++) assert_true(um[k] == ref[k]);
  sidetrack_uq_destroy(uq);

  /* three ranks with a gather: every inner row simulated once, the serial rows */
  fake_mpi f = {{NULL, NULL, NULL}, 0, 0};
  a.calls = 0;
  for (f.rank = 0; f.rank < 3; f.rank++) {
    b = sidetrack_batch_create_uncertain(pb, 1, keys);
    sidetrack_batch_set_evaluator(b, uncertain_form, &a);
    sidetrack_batch_set_ranks(b, f.rank, 3, fake_gather, &f);
    assert_int_equal(sidetrack_batch_run(b, 3, x, m, st, &r), SIDETRACK_OK);
    if (f.rank == 2) {
      assert_memory_equal(st, rst, sizeof st);
      for (size_t k = 0; k < 3 * nm; k++) assert_true(m[k] == ref[k] || (isnan(m[k]) && isnan(ref[k])));
      assert_non_null(strstr(sidetrack_batch_reason(b, 1), want));
    }
    sidetrack_batch_destroy(b);
  }
  assert_int_equal(a.calls, 3 * 17);
  for (int k = 0; k < 3; k++) free(f.blocks[k]);
  sidetrack_problem_destroy(pb);
}

static int setup(void **state) {
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/sidetrack-test-batch-XXXXXX");
  return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  return system(cmd) == 0 ? 0 : -1;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_rows_threads_failures),
      cmocka_unit_test(test_bad_keys),
      cmocka_unit_test(test_journal_cache_and_resume),
      cmocka_unit_test(test_ranks),
      cmocka_unit_test(test_gather),
      cmocka_unit_test(test_stop),
      cmocka_unit_test(test_simulation_row),
      cmocka_unit_test(test_uncertain_rows),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
