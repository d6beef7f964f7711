/*
 * test_uq -- uncertainty propagation (uq.c): statistics against hand-worked
 * values, inverse CDFs against closed forms, the sample sets' properties
 * (LHS: one point per stratum per dimension; Sobol': the uniform mean
 * converges like 1/n; determinism in the seed), common random numbers
 * across designs, statistics as problem metrics, and a robust optimisation
 * on an analytic evaluator whose robust optimum is known in closed form,
 * with its journal answering a second run.
 *
 * Analytic model (c = damping.torsional, x = tool.L2):
 *   overcut_mm   = 1000 x
 *   clearance_mm = 1000 x c / 100 - 200
 * Minimising the overcut subject to clearance_mm >= 10 gives x = 0.21 at
 * the nominal c = 100; subject to clearance_mm.min >= 10 over the samples
 * it gives x* = 0.21 * 100 / c_min, c_min the smallest sampled c.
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

#define TMPDIR_TAG "uq"
#include "test_tmpdir.h"

/* ---- statistics */

static void test_statistics(void **state) {
  (void)state;
  /* sorted: 1 1 2 3 4 5 6 9; sum 31; sum of squared deviations 52.875 */
  const double v[8] = {3, 1, 4, 1, 5, 9, 2, 6};
  double s;
  assert_int_equal(sidetrack_statistic(v, 8, "mean", &s), SIDETRACK_OK);
  assert_true(s == 3.875);
  assert_int_equal(sidetrack_statistic(v, 8, "std", &s), SIDETRACK_OK);
  assert_true(fabs(s - sqrt(52.875 / 7)) <= 1e-15 * s);
  assert_int_equal(sidetrack_statistic(v, 8, "min", &s), SIDETRACK_OK);
  assert_true(s == 1);
  assert_int_equal(sidetrack_statistic(v, 8, "max", &s), SIDETRACK_OK);
  assert_true(s == 9);
  /* type 7: h = 7 p; p50: h = 3.5 -> 3 + 0.5 (4 - 3); p90: h = 6.3 -> 6 +
   * 0.3 (9 - 6); p25: h = 1.75 -> 1 + 0.75 (2 - 1); p10: h = 0.7 -> 1 */
  assert_int_equal(sidetrack_statistic(v, 8, "p50", &s), SIDETRACK_OK);
  assert_true(s == 3.5);
  assert_int_equal(sidetrack_statistic(v, 8, "p90", &s), SIDETRACK_OK);
  assert_true(fabs(s - 6.9) <= 1e-14);
  assert_int_equal(sidetrack_statistic(v, 8, "p25", &s), SIDETRACK_OK);
  assert_true(s == 1.75);
  assert_int_equal(sidetrack_statistic(v, 8, "p10", &s), SIDETRACK_OK);
  assert_true(s == 1);
  assert_int_equal(sidetrack_statistic(v, 8, "p99", &s), SIDETRACK_OK);
  assert_true(fabs(s - (6 + 0.93 * 3)) <= 1e-14);
  /* one value: std 0, every percentile the value */
  const double one = 2.5;
  assert_int_equal(sidetrack_statistic(&one, 1, "std", &s), SIDETRACK_OK);
  assert_true(s == 0);
  assert_int_equal(sidetrack_statistic(&one, 1, "p05", &s), SIDETRACK_OK);
  assert_true(s == 2.5);
  /* unknown statistics */
  const char *bad[] = {"p0", "p100", "p5x", "median", "P50", "p", "p050", ""};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    assert_int_equal(sidetrack_statistic(v, 8, bad[i], &s), SIDETRACK_EKEY);
  assert_int_equal(sidetrack_statistic(v, 0, "mean", &s), SIDETRACK_EINVAL);
  /* metric names */
  int base = -1;
  char msg[256];
  assert_int_equal(sidetrack_metric_parse("clearance_mm.p05", &base, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(base, sidetrack_metric_index("clearance_mm"));
  assert_int_equal(sidetrack_metric_parse("clearance_mm.p100", &base, msg, sizeof msg), SIDETRACK_EKEY);
  assert_non_null(strstr(msg, "unknown statistic 'p100'"));
  assert_int_equal(sidetrack_metric_parse("clearence_mm.min", &base, msg, sizeof msg), SIDETRACK_EKEY);
  assert_non_null(strstr(msg, "unknown metric 'clearence_mm'"));
}

/* ---- inverse CDFs */

static void test_quantiles(void **state) {
  (void)state;
  sidetrack_uncertain_var u = {"damping.torsional", SIDETRACK_DIST_UNIFORM, 50, 200, 0, 0, 0, 0, 0};
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.25) - 87.5) <= 1e-13);
  u.dist = SIDETRACK_DIST_NORMAL, u.a = 100, u.b = 10;
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.5) - 100) <= 1e-12);
  /* z(0.975) = 1.959963984540054 */
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.975) - (100 + 19.59963984540054)) <= 1e-9);
  u.dist = SIDETRACK_DIST_LOGNORMAL, u.a = 100, u.b = 0.5;
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.5) - 100) <= 1e-12);
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.975) - 100 * exp(0.5 * 1.959963984540054)) <= 1e-8);
  /* triangular(0, 1, 4): F(mode) = 1/4; F(x) = x^2/4 below the mode */
  u.dist = SIDETRACK_DIST_TRIANGULAR, u.a = 0, u.b = 1, u.c = 4;
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.25) - 1) <= 1e-15);
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 0.0625) - 0.5) <= 1e-15);
  /* above: 1 - (4 - x)^2 / 12; x = 2 -> 2/3 */
  assert_true(fabs(sidetrack_uncertain_quantile(&u, 2.0 / 3.0) - 2) <= 1e-14);
  assert_true(isnan(sidetrack_uncertain_quantile(&u, 0)));
  assert_true(isnan(sidetrack_uncertain_quantile(&u, 1)));
}

/* ---- sample sets */

#define TWO_UNIFORMS                                           \
  "[uncertain]\n"                                              \
  "damping.torsional = uniform(50 N*m*s/rad, 150 N*m*s/rad)\n" \
  "damping.lateral = uniform(1000 N*s/m, 9000 N*s/m)\n"

static void test_lhs_strata(void **state) {
  (void)state;
  sidetrack_problem pb =
      tmp_problem("lhs", TWO_UNIFORMS "sampling = lhs\nsamples = 20\nseed = 7\n", SIDETRACK_OK);
  const sidetrack_uq_options *o = sidetrack_problem_uq_options(pb);
  assert_int_equal(o->sampling, SIDETRACK_SAMPLING_LHS);
  assert_int_equal(o->samples, 20);
  double s[40];
  char msg[256];
  assert_int_equal(sidetrack_uq_samples(pb, o, s, msg, sizeof msg), SIDETRACK_OK);
  const double lo[2] = {50, 1000}, w[2] = {100, 8000};
  for (int k = 0; k < 2; k++) {
    int seen[20] = {0};
    for (int i = 0; i < 20; i++) {
      double u = (s[2 * i + k] - lo[k]) / w[k];
      assert_true(u > 0 && u < 1);
      seen[(int)floor(u * 20)]++;
    }
    for (int j = 0; j < 20; j++) assert_int_equal(seen[j], 1); /* exactly one per stratum */
  }
  /* deterministic in the seed; another seed, another set */
  double s2[40];
  assert_int_equal(sidetrack_uq_samples(pb, o, s2, msg, sizeof msg), SIDETRACK_OK);
  assert_memory_equal(s, s2, sizeof s);
  sidetrack_uq_options o2 = *o;
  o2.seed = 8;
  assert_int_equal(sidetrack_uq_samples(pb, &o2, s2, msg, sizeof msg), SIDETRACK_OK);
  assert_true(memcmp(s, s2, sizeof s) != 0);
  sidetrack_problem_destroy(pb);
}

static void test_sobol_mean(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("sobol", TWO_UNIFORMS, SIDETRACK_OK);
  sidetrack_uq_options o = *sidetrack_problem_uq_options(pb);
  assert_int_equal(o.sampling, SIDETRACK_SAMPLING_SOBOL);
  assert_int_equal(o.samples, 32); /* the default */
  char msg[256];
  /* the first 2^k Sobol' points (from the origin) hold one point in each
   * 1/2^k interval of every coordinate, and a shift mod 1 keeps one point
   * per interval of a shifted grid: the mean is within range/n. GSL's
   * sequence starts at its second point (the origin skipped), which swaps
   * one point: at most another range/n */
  for (long n = 16; n <= 1024; n *= 4) {
    o.samples = n;
    double *s = malloc((size_t)n * 2 * sizeof *s);
    assert_non_null(s);
    assert_int_equal(sidetrack_uq_samples(pb, &o, s, msg, sizeof msg), SIDETRACK_OK);
    double m0 = 0, m1 = 0;
    for (long i = 0; i < n; i++) m0 += s[2 * i], m1 += s[2 * i + 1];
    m0 /= (double)n, m1 /= (double)n;
    assert_true(fabs(m0 - 100) <= 2 * 100.0 / (double)n);
    assert_true(fabs(m1 - 5000) <= 2 * 8000.0 / (double)n);
    free(s);
  }
  /* twice the samples keep the first n (verify's twice-samples relies on
   * it): the same shift, the same sequence */
  {
    double a[32], b[64];
    o.samples = 16;
    assert_int_equal(sidetrack_uq_samples(pb, &o, a, msg, sizeof msg), SIDETRACK_OK);
    o.samples = 32;
    assert_int_equal(sidetrack_uq_samples(pb, &o, b, msg, sizeof msg), SIDETRACK_OK);
    assert_memory_equal(a, b, sizeof a);
  }
  /* random sampling: the mean within 4 standard errors */
  o.sampling = SIDETRACK_SAMPLING_RANDOM;
  o.samples = 4096;
  double *s = malloc(4096 * 2 * sizeof *s);
  assert_non_null(s);
  assert_int_equal(sidetrack_uq_samples(pb, &o, s, msg, sizeof msg), SIDETRACK_OK);
  double m0 = 0;
  for (int i = 0; i < 4096; i++) m0 += s[2 * i];
  m0 /= 4096;
  assert_true(fabs(m0 - 100) <= 4 * 100 / sqrt(12.0 * 4096));
  free(s);
  sidetrack_problem_destroy(pb);
}

/* ---- the analytic model through the uq handle and the optimiser */

typedef struct {
  _Atomic long calls;
} counter;

static sidetrack_status analytic(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                 char *reason, size_t n) {
  counter *c = ud;
  (void)reason, (void)n;
  c->calls++;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  m[sidetrack_metric_index("overcut_mm")] = 1000 * p->L2;
  m[sidetrack_metric_index("clearance_mm")] = 1000 * p->L2 * p->c_t / 100 - 200;
  m[sidetrack_metric_index("stick_slip")] = p->c_b; /* records the lateral damping */
  return SIDETRACK_OK;
}

#define ROBUST                                               \
  "[design]\ntool.L2 = 200 mm, 500 mm, 450 mm\n"             \
  "[objective]\novercut_mm.p90 = minimize\n"                 \
  "[constraints]\nclearance_mm.min >= 10\n"                  \
  "[optimiser]\nalgorithm = cobyla\nmax_evaluations = 200\n" \
  "xtol_rel = 1e-6\n" TWO_UNIFORMS "samples = 16\n"

static void test_common_random_numbers(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("crn", ROBUST, SIDETRACK_OK);
  /* the problem's metric list: the base metrics, then the statistics */
  size_t nb = sidetrack_metric_count();
  assert_int_equal(sidetrack_problem_metric_count(pb), nb + 2);
  assert_string_equal(sidetrack_problem_metric_name(pb, nb), "overcut_mm.p90");
  assert_string_equal(sidetrack_problem_metric_name(pb, nb + 1), "clearance_mm.min");
  assert_int_equal(sidetrack_problem_metric_index(pb, "clearance_mm.min"), (int)nb + 1);
  sidetrack_uq uq = sidetrack_uq_create(pb);
  assert_non_null(uq);
  counter c = {0};
  sidetrack_uq_set_evaluator(uq, analytic, &c);
  sidetrack_uq_set_jobs(uq, 3);
  const double x1 = 0.3, x2 = 0.4;
  sidetrack_uq_result r;
  assert_int_equal(sidetrack_uq_run(uq, &x1, &r), SIDETRACK_OK);
  assert_int_equal(r.nsamples, 16);
  assert_int_equal(r.evaluations, 17); /* nominal + samples */
  double *m1 = malloc(16 * nb * sizeof *m1), *s1 = malloc(32 * sizeof *s1);
  assert_non_null(m1);
  assert_non_null(s1);
  memcpy(m1, r.metrics, 16 * nb * sizeof *m1);
  memcpy(s1, r.samples, 32 * sizeof *s1);
  assert_int_equal(sidetrack_uq_run(uq, &x2, &r), SIDETRACK_OK);
  assert_memory_equal(s1, r.samples, 32 * sizeof *s1);
  int ic = sidetrack_metric_index("clearance_mm"), is = sidetrack_metric_index("stick_slip");
  for (size_t i = 0; i < 16; i++) {
    /* every sample of both designs saw the same (c_t, c_b): the lateral
     * damping recorded, and clearance(x2)/clearance(x1) follow from c_t */
    double ct = s1[2 * i], cb = s1[2 * i + 1];
    assert_true(m1[i * nb + (size_t)is] == cb && r.metrics[i * nb + (size_t)is] == cb);
    assert_true(fabs(m1[i * nb + (size_t)ic] - (1000 * x1 * ct / 100 - 200)) <= 1e-12);
    assert_true(fabs(r.metrics[i * nb + (size_t)ic] - (1000 * x2 * ct / 100 - 200)) <= 1e-12);
  }
  /* the problem metrics: nominal base metrics, then the statistics */
  double pm[64];
  char reason[256];
  assert_int_equal(sidetrack_uq_problem_metrics(uq, &r, pm, reason, sizeof reason), SIDETRACK_OK);
  assert_true(fabs(pm[ic] - (1000 * x2 - 200)) <= 1e-12); /* nominal c_t = 100 */
  double cmin = INFINITY;
  for (size_t i = 0; i < 16; i++) cmin = fmin(cmin, s1[2 * i]);
  assert_true(fabs(pm[nb + 1] - (1000 * x2 * cmin / 100 - 200)) <= 1e-12);
  assert_true(fabs(pm[nb] - 400) <= 1e-12); /* the overcut does not depend on c */
  free(m1), free(s1);
  sidetrack_uq_destroy(uq);
  sidetrack_problem_destroy(pb);
}

static void test_robust_optimum(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("robust", ROBUST, SIDETRACK_OK);
  double s[32];
  char msg[256];
  assert_int_equal(sidetrack_uq_samples(pb, sidetrack_problem_uq_options(pb), s, msg, sizeof msg),
                   SIDETRACK_OK);
  double cmin = INFINITY;
  for (int i = 0; i < 16; i++) cmin = fmin(cmin, s[2 * i]);
  double xstar = 0.21 * 100 / cmin;
  assert_true(xstar > 0.2 && xstar < 0.5);
  char journal[512];
  snprintf(journal, sizeof journal, "%s/robust.sqlite", dir);
  counter c = {0};
  for (int pass = 0; pass < 2; pass++) {
    sidetrack_opt opt = sidetrack_opt_create(pb);
    assert_non_null(opt);
    sidetrack_opt_set_evaluator(opt, analytic, &c);
    sidetrack_opt_set_journal(opt, journal, pass == 1);
    sidetrack_opt_set_starts(opt, 1, 2);
    long before = c.calls;
    sidetrack_opt_result res;
    assert_int_equal(sidetrack_opt_run(opt, &res), SIDETRACK_OK);
    assert_true(res.feasible);
    /* COBYLA stops within its xtol (1e-6 of the 0.3 m range) of the
     * active constraint's root, approached from the feasible side or by
     * at most the same distance from the other */
    assert_true(fabs(res.best_design[0] - xstar) <= 1e-5);
    size_t nb = sidetrack_metric_count();
    assert_true(fabs(res.best_metrics[nb + 1] - 10) <= 1e-5 * cmin * 10);
    if (pass == 1) {
      /* the second run retraces the first from the sample journal */
      assert_int_equal(c.calls, before);
      assert_int_equal(res.cached_evaluations, res.evaluations);
    }
    sidetrack_opt_destroy(opt);
  }
  /* the nominal problem's optimum sits at 0.21, the robust one higher */
  assert_true(xstar > 0.21 * 1.3);
  sidetrack_problem_destroy(pb);
}

/* A front of statistics: overcut_mm.p90 (min) against clearance_mm.min
 * (max) over tool.L2; both are monotone in L2 (overcut 1000 L2, clearance
 * 10 L2 c_min - 200), so every design is on the front and each front
 * point's statistics follow from L2 and the sample set in closed form. */
static void test_robust_pareto(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("rpareto",
                                     "[design]\ntool.L2 = 200 mm, 500 mm, 450 mm\n"
                                     "[objective]\novercut_mm.p90 = minimize\nclearance_mm.min = maximize\n"
                                     "[optimiser]\nmax_evaluations = 30\n" TWO_UNIFORMS "samples = 8\n",
                                     SIDETRACK_OK);
  double s[16];
  char msg[512];
  assert_int_equal(sidetrack_uq_samples(pb, sidetrack_problem_uq_options(pb), s, msg, sizeof msg),
                   SIDETRACK_OK);
  double cmin = INFINITY;
  for (int i = 0; i < 8; i++) cmin = fmin(cmin, s[2 * i]);
  char journal[512];
  snprintf(journal, sizeof journal, "%s/rpareto.sqlite", dir);
  sidetrack_pareto_options po = {SIDETRACK_PARETO_EPSILON, 4, 2, 0, 1, NULL, NULL, 0.0};
  sidetrack_pareto_result res;
  memset(&res, 0, sizeof res);
  counter c = {0};
  assert_int_equal(sidetrack_pareto_run(pb, &po, journal, 0, analytic, &c, &res, msg, sizeof msg),
                   SIDETRACK_OK);
  assert_true(res.npoints >= 2);
  size_t nb = sidetrack_metric_count();
  assert_int_equal(sidetrack_problem_metric_count(pb), nb + 2);
  for (size_t i = 0; i < res.npoints; i++) {
    double x = res.front[i].design[0], *m = res.front[i].metrics;
    assert_true(fabs(m[nb] - 1000 * x) <= 1e-9);                  /* overcut_mm.p90 */
    assert_true(fabs(m[nb + 1] - (10 * x * cmin - 200)) <= 1e-9); /* clearance_mm.min */
  }
  /* the anchors reach both ends of the range */
  assert_true(fabs(res.front[0].design[0] - 0.2) <= 1e-3);
  assert_true(fabs(res.front[res.npoints - 1].design[0] - 0.5) <= 1e-3);
  sidetrack_pareto_result_free(&res);
  sidetrack_problem_destroy(pb);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_statistics),
      cmocka_unit_test(test_quantiles),
      cmocka_unit_test(test_lhs_strata),
      cmocka_unit_test(test_sobol_mean),
      cmocka_unit_test(test_common_random_numbers),
      cmocka_unit_test(test_robust_optimum),
      cmocka_unit_test(test_robust_pareto),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
