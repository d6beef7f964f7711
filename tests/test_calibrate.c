/*
 * test_calibrate -- calibrate.c on an analytic evaluator through the same
 * batch plumbing as the simulation: synthetic measurements made by the
 * model at known parameters are recovered (noise-free: to the solver's
 * resolution; noisy with given sigmas: the 95 % intervals cover the truth
 * at their nominal rate over repeated noise draws), a parameter that no
 * measured metric depends on is reported unidentifiable, two parameters
 * that enter only as a product are reported correlated, a parameter pushed
 * beyond its box ends at its bound, and bad data files are refused with
 * file, line and column.
 *
 * Model (c_t = damping.torsional, c_b = damping.lateral, W = operation.wob,
 * th = operation.speed; tau = bit.decay appears in no metric):
 *   overcut_mm   = 1 + 0.5 (W / 30 kN) exp(-c_t / 100)
 *   clearance_mm = 10 + th sqrt(c_b / 5000) + 0.1 th c_t / 100
 *   stick_slip   = 300 + (c_b / 100) (W / 30 kN)
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sidetrack.h"

#define TMPDIR_TAG "cal"
#include "test_tmpdir.h"

static double m_overcut(double W, double th, double ct, double cb) {
  (void)th, (void)cb;
  return 1 + 0.5 * (W / 30000) * exp(-ct / 100);
}
static double m_clearance(double W, double th, double ct, double cb) {
  (void)W;
  return 10 + th * sqrt(cb / 5000) + 0.1 * th * ct / 100;
}
static double m_stick(double W, double th, double ct, double cb) {
  (void)th, (void)ct;
  return 300 + (cb / 100) * (W / 30000);
}

static int product_mode; /* 1: overcut depends on c_t * c_b only */

static sidetrack_status analytic(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                 char *reason, size_t n) {
  (void)ud, (void)reason, (void)n;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  if (product_mode) {
    m[sidetrack_metric_index("overcut_mm")] = p->W0 / 30000 * p->c_t * p->c_b / 5e5;
    return SIDETRACK_OK;
  }
  m[sidetrack_metric_index("overcut_mm")] = m_overcut(p->W0, p->theta, p->c_t, p->c_b);
  m[sidetrack_metric_index("clearance_mm")] = m_clearance(p->W0, p->theta, p->c_t, p->c_b);
  m[sidetrack_metric_index("stick_slip")] = m_stick(p->W0, p->theta, p->c_t, p->c_b);
  return SIDETRACK_OK;
}

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

/* The five jobs: WOB [N], speed [rad/s]. */
static const double jobs_W[5] = {20000, 30000, 40000, 25000, 50000};
static const double jobs_th[5] = {2.0, 3.14, 4.0, 5.0, 2.5};
static const double truth_ct = 120, truth_cb = 4000;

/* The CSV of the five jobs at (ct, cb): noise of sd frac |value| per
 * measurement (rng NULL: none), sigma columns when with_sigma; job 2 gives
 * its WOB in kN (the key's unit syntax) and no clearance (empty cells). */
static void write_csv(const char *path, double ct, double cb, gsl_rng *rng, double frac, int with_sigma) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f, "# synthetic jobs\noperation.wob,operation.speed,overcut_mm,%sclearance_mm,%sstick_slip%s\n",
          with_sigma ? "overcut_mm.sigma," : "", with_sigma ? "clearance_mm.sigma," : "",
          with_sigma ? ",stick_slip.sigma" : "");
  for (int r = 0; r < 5; r++) {
    double v[3] = {m_overcut(jobs_W[r], jobs_th[r], ct, cb), m_clearance(jobs_W[r], jobs_th[r], ct, cb),
                   m_stick(jobs_W[r], jobs_th[r], ct, cb)};
    double sd[3];
    for (int k = 0; k < 3; k++) {
      sd[k] = frac * fabs(v[k]);
      if (rng) v[k] += gsl_ran_gaussian(rng, sd[k]);
    }
    char wob[64], clr[64], clrs[64];
    if (r == 1)
      snprintf(wob, sizeof wob, "30 kN");
    else
      snprintf(wob, sizeof wob, "%.17g", jobs_W[r]);
    if (r == 1) /* clearance not measured on this job */
      clr[0] = clrs[0] = '\0';
    else
      snprintf(clr, sizeof clr, "%.17g", v[1]), snprintf(clrs, sizeof clrs, "%.17g", sd[1]);
    if (with_sigma)
      fprintf(f, "%s, %.17g, %.17g,%.17g,%s,%s,%.17g,%.17g\n", wob, jobs_th[r], v[0], sd[0], clr, clrs, v[2],
              sd[2]);
    else
      fprintf(f, "%s, %.17g, %.17g,%s,%.17g\n", wob, jobs_th[r], v[0], clr, v[2]);
  }
  fclose(f);
}

static sidetrack_problem load(const char *name, const char *params, const char *csv) {
  char path[512], text[8192];
  snprintf(path, sizeof path, "%s/%s.ini", dir, name);
  snprintf(text, sizeof text, "[problem]\nbase = %s\n[calibrate]\ndata = %s\n[parameters]\n%s", paper, csv,
           params);
  write_file(path, text);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  sidetrack_status st = sidetrack_problem_load(pb, path);
  if (st == SIDETRACK_OK) st = sidetrack_problem_validate(pb);
  if (st != SIDETRACK_OK) fprintf(stderr, "%s\n", sidetrack_problem_errmsg(pb));
  assert_int_equal(st, SIDETRACK_OK);
  return pb;
}

#define TWO                                                          \
  "damping.torsional = 50 N*m*s/rad, 300 N*m*s/rad, 100 N*m*s/rad\n" \
  "damping.lateral = 1000 N*s/m, 9000 N*s/m, 5000 N*s/m\n"

static sidetrack_cal make(sidetrack_problem pb) {
  sidetrack_cal cal = NULL;
  char msg[1024] = "";
  sidetrack_status st = sidetrack_cal_create(&cal, pb, msg, sizeof msg);
  if (st != SIDETRACK_OK) fprintf(stderr, "%s\n", msg);
  assert_int_equal(st, SIDETRACK_OK);
  sidetrack_cal_set_evaluator(cal, analytic, NULL);
  sidetrack_cal_set_jobs(cal, 1);
  return cal;
}

static void test_noise_free(void **state) {
  (void)state;
  char csv[512];
  snprintf(csv, sizeof csv, "%s/clean.csv", dir);
  write_csv(csv, truth_ct, truth_cb, NULL, 0.01, 0);
  sidetrack_problem pb = load("clean", TWO, "clean.csv"); /* relative to the problem file */
  sidetrack_cal cal = make(pb);
  sidetrack_cal_result r;
  assert_int_equal(sidetrack_cal_run(cal, &r), SIDETRACK_OK);
  assert_true(r.converged);
  assert_int_equal(r.nparams, 2);
  assert_int_equal(r.nresiduals, 14); /* 5 x 3 measurements, one not measured */
  assert_int_equal(r.dof, 12);
  assert_false(r.sigmas_given);
  /* zero residual at the truth: Gauss-Newton converges quadratically
   * there, to roundoff (measured: 2e-14 relative) */
  fprintf(stderr, "# noise-free: c_t %.15g, c_b %.15g, chi2 %.3g, %ld evaluations\n", r.params[0].value,
          r.params[1].value, r.chi2, r.evaluations);
  assert_true(fabs(r.params[0].value - truth_ct) <= 1e-10 * truth_ct);
  assert_true(fabs(r.params[1].value - truth_cb) <= 1e-10 * truth_cb);
  assert_true(r.chi2 <= 1e-12);
  assert_true(r.identifiable);
  assert_string_equal(r.warnings, "");
  /* the residuals name the CSV line (the header is line 2) and metric */
  assert_int_equal(r.residuals[0].row, 3);
  assert_string_equal(r.residuals[0].metric, "overcut_mm");
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
}

static void test_noisy_coverage(void **state) {
  (void)state;
  char csv[512];
  snprintf(csv, sizeof csv, "%s/noisy.csv", dir);
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 2026);
  /* 1 % noise with the sigmas given: the covariance is (J^T J)^-1 */
  int cover[2] = {0, 0}, trials = 40;
  for (int t = 0; t < trials; t++) {
    write_csv(csv, truth_ct, truth_cb, rng, 0.01, 1);
    sidetrack_problem pb = load("noisy", TWO, "noisy.csv");
    sidetrack_cal cal = make(pb);
    sidetrack_cal_result r;
    assert_int_equal(sidetrack_cal_run(cal, &r), SIDETRACK_OK);
    assert_true(r.converged);
    assert_true(r.sigmas_given);
    cover[0] += r.params[0].ci95[0] <= truth_ct && truth_ct <= r.params[0].ci95[1];
    cover[1] += r.params[1].ci95[0] <= truth_cb && truth_cb <= r.params[1].ci95[1];
    /* within what the stated uncertainty allows: 4 standard errors */
    assert_true(fabs(r.params[0].value - truth_ct) <= 4 * r.params[0].std_error);
    assert_true(fabs(r.params[1].value - truth_cb) <= 4 * r.params[1].std_error);
    sidetrack_cal_destroy(cal);
    sidetrack_problem_destroy(pb);
  }
  gsl_rng_free(rng);
  fprintf(stderr, "# 95 %% intervals covered the truth %d and %d times of %d\n", cover[0], cover[1], trials);
  /* binomial(40, 0.95): P(fewer than 34) < 0.3 % */
  assert_true(cover[0] >= 34 && cover[1] >= 34);
}

static void test_unidentifiable(void **state) {
  (void)state;
  char csv[512];
  snprintf(csv, sizeof csv, "%s/unid.csv", dir);
  write_csv(csv, truth_ct, truth_cb, NULL, 0.01, 0);
  sidetrack_problem pb = load("unid", TWO "bit.decay = 0.5 s/rad, 2 s/rad\n", "unid.csv");
  sidetrack_cal cal = make(pb);
  sidetrack_cal_result r;
  assert_int_equal(sidetrack_cal_run(cal, &r), SIDETRACK_OK);
  assert_int_equal(r.nparams, 3);
  assert_false(r.identifiable);
  assert_false(r.params[2].identifiable);
  assert_true(isinf(r.params[2].std_error));
  assert_non_null(strstr(r.warnings, "bit.decay: no measured metric depends on it"));
  assert_true(r.params[0].identifiable && r.params[1].identifiable);
  assert_true(fabs(r.params[0].value - truth_ct) <= 1e-6 * truth_ct);
  assert_true(fabs(r.params[2].value - 1.0) <= 1e-12); /* never moved from its start (the model value) */
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
  /* a product only: c_t c_b fixed, each alone not */
  product_mode = 1;
  snprintf(csv, sizeof csv, "%s/prod.csv", dir);
  write_file(csv, "operation.wob,overcut_mm\n20000,1.1\n30000,1.62\n40000,2.21\n");
  pb = load("prod", TWO, "prod.csv");
  cal = make(pb);
  assert_int_equal(sidetrack_cal_run(cal, &r), SIDETRACK_OK);
  product_mode = 0;
  assert_false(r.identifiable);
  fprintf(stderr, "# product: %s", r.warnings);
  assert_true(strstr(r.warnings, "correlation") || strstr(r.warnings, "combination") ||
              strstr(r.warnings, "J^T J"));
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
}

static void test_at_bound(void **state) {
  (void)state;
  char csv[512];
  snprintf(csv, sizeof csv, "%s/bound.csv", dir);
  write_csv(csv, 400, truth_cb, NULL, 0.01, 0); /* c_t = 400 is beyond the box's 300 */
  sidetrack_problem pb = load("bound", TWO, "bound.csv");
  sidetrack_cal cal = make(pb);
  sidetrack_cal_result r;
  assert_int_equal(sidetrack_cal_run(cal, &r), SIDETRACK_OK);
  assert_true(r.params[0].at_bound);
  assert_true(fabs(r.params[0].value - 300) <= 0.3);
  assert_non_null(strstr(r.warnings, "damping.torsional: at its upper bound"));
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
}

/* bad data: file, line and column named */
static void bad(const char *csv_text, const char *expect) {
  char csv[512];
  snprintf(csv, sizeof csv, "%s/bad.csv", dir);
  write_file(csv, csv_text);
  sidetrack_problem pb = load("bad", TWO, "bad.csv");
  sidetrack_cal cal = NULL;
  char msg[1024] = "";
  assert_int_not_equal(sidetrack_cal_create(&cal, pb, msg, sizeof msg), SIDETRACK_OK);
  assert_null(cal);
  if (!strstr(msg, expect)) fprintf(stderr, "got: %s\nwanted: %s\n", msg, expect);
  assert_non_null(strstr(msg, expect));
  assert_non_null(strstr(msg, "bad.csv"));
  sidetrack_problem_destroy(pb);
}

static void test_bad_data(void **state) {
  (void)state;
  bad("operation.wob,overcut_mm\n", "bad.csv: no data rows");
  bad("operation.wob,overcut_mn\n1,2\n", "bad.csv:1: overcut_mn: unknown column");
  bad("operation.wobb,overcut_mm\n1,2\n", "bad.csv:1: operation.wobb: unknown column");
  bad("operation.wob,overcut_mm\n1,2\n3\n", "bad.csv:3: 1 cells, the header has 2");
  bad("operation.wob,overcut_mm\n1,2\n3,abc\n", "bad.csv:3: overcut_mm:");
  bad("operation.wob,overcut_mm\n30 kg,2\n", "bad.csv:2: operation.wob:");
  bad("operation.wob,overcut_mm,overcut_mm.sigma\n1,2,-1\n",
      "bad.csv:2: overcut_mm.sigma: sigma -1 is not > 0");
  bad("operation.wob,clearance_mm.sigma,overcut_mm\n1,2,3\n", "bad.csv:1: clearance_mm.sigma: no column");
  bad("damping.torsional,overcut_mm\n1,2\n", "bad.csv:1: damping.torsional: is a [parameters] key");
  bad("operation.wob,operation.speed\n1,2\n", "bad.csv:1: no measured metric column");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_noise_free),     cmocka_unit_test(test_noisy_coverage),
      cmocka_unit_test(test_unidentifiable), cmocka_unit_test(test_at_bound),
      cmocka_unit_test(test_bad_data),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
