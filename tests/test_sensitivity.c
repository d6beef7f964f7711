/*
 * test_sensitivity.c -- the estimators of sensitivity.c on functions with
 * known indices, the sweep grid, and the model: a key that provably does
 * not enter a metric gets exactly zero effect.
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

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static const sidetrack_sa_index *find(const sidetrack_sa_result *r, size_t m, size_t factor) {
  for (size_t i = 0; i < r->nfactors; i++)
    if (r->index[m * r->nfactors + i].factor == factor) return &r->index[m * r->nfactors + i];
  return NULL;
}

/* ------------------------------------------------------------- Ishigami */

/* Ishigami and Homma (1990), a = 7, b = 0.1, x uniform on [-pi, pi]^3:
 * V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = (1 + b pi^4/5)^2 / 2,
 * V2 = a^2/8, V3 = 0, V13 = b^2 pi^8 (1/18 - 1/50). */
static int ishigami(void *ud, const double *x, double *y) {
  (void)ud;
  y[0] = sin(x[0]) + 7.0 * sin(x[1]) * sin(x[1]) + 0.1 * pow(x[2], 4) * sin(x[0]);
  return 0;
}

static void ishigami_exact(double S1[3], double ST[3]) {
  double a = 7, b = 0.1, pi4 = pow(M_PI, 4), pi8 = pow(M_PI, 8);
  double V = a * a / 8 + b * pi4 / 5 + b * b * pi8 / 18 + 0.5;
  double V1 = 0.5 * pow(1 + b * pi4 / 5, 2), V2 = a * a / 8, V13 = b * b * pi8 * (1.0 / 18 - 1.0 / 50);
  S1[0] = V1 / V, S1[1] = V2 / V, S1[2] = 0;
  ST[0] = (V1 + V13) / V, ST[1] = V2 / V, ST[2] = V13 / V;
}

static void test_ishigami_exact_values(void **state) {
  (void)state;
  /* the four-digit values follow from the closed form */
  double S1[3], ST[3];
  ishigami_exact(S1, ST);
  assert_true(fabs(S1[0] - 0.3139) < 5e-5 && fabs(S1[1] - 0.4424) < 5e-5 && S1[2] == 0);
  assert_true(fabs(ST[0] - 0.5576) < 5e-5 && fabs(ST[1] - 0.4424) < 5e-5 && fabs(ST[2] - 0.2437) < 5e-5);
}

static void test_sobol_ishigami(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL;
  o.samples = 8192; /* 5 x 8192 = 40960 evaluations of a closed form */
  o.bootstrap = 200;
  double lo[3] = {-M_PI, -M_PI, -M_PI}, hi[3] = {M_PI, M_PI, M_PI};
  sidetrack_sa_result r;
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 3, lo, hi, 1, ishigami, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(r.evaluations, 8192 * 5);
  assert_int_equal(r.failed_evaluations, 0);
  double S1[3], ST[3];
  ishigami_exact(S1, ST);
  for (size_t i = 0; i < 3; i++) {
    const sidetrack_sa_index *e = find(&r, 0, i);
    assert_non_null(e);
    /* Tolerance: 3 bootstrap standard errors (conf is 1.96 of them). At
     * N = 8192 they are 0.010-0.012 (S1) and 0.0045-0.018 (ST); the
     * Sobol' points do better than the i.i.d. bootstrap assumes (measured
     * errors <= 6e-4). The errors must also be small (< 0.02): a broken
     * estimator with a huge interval would otherwise pass. */
    double se1 = e->S1_conf / 1.96, set = e->ST_conf / 1.96;
    assert_true(se1 > 0 && se1 < 0.02 && set > 0 && set < 0.02);
    assert_true(fabs(e->S1 - S1[i]) < 3 * se1);
    assert_true(fabs(e->ST - ST[i]) < 3 * set);
  }
  /* ranked by ST: x1 (0.558), x2 (0.442), x3 (0.244) */
  assert_int_equal(r.index[0].factor, 0);
  assert_int_equal(r.index[1].factor, 1);
  assert_int_equal(r.index[2].factor, 2);
  sidetrack_sa_result_free(&r);
}

/* ------------------------------------------------------- Sobol g-function */

/* g(x) = prod (|4 x_i - 2| + a_i) / (1 + a_i) on [0, 1]^k (Saltelli and
 * Sobol' 1995): V_i = 1 / (3 (1 + a_i)^2), V = prod (1 + V_i) - 1,
 * S1_i = V_i / V, ST_i = V_i prod_{j != i} (1 + V_j) / V. */
static const double g_a[6] = {0, 0.5, 3, 9, 99, 99};

static int gfun(void *ud, const double *x, double *y) {
  (void)ud;
  double p = 1;
  for (int i = 0; i < 6; i++) p *= (fabs(4 * x[i] - 2) + g_a[i]) / (1 + g_a[i]);
  y[0] = p;
  y[1] = 2 * p + 5; /* an affine image: the same indices */
  return 0;
}

static void test_sobol_gfunction(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL;
  o.samples = 4096;
  o.bootstrap = 200;
  double lo[6] = {0, 0, 0, 0, 0, 0}, hi[6] = {1, 1, 1, 1, 1, 1};
  sidetrack_sa_result r;
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 6, lo, hi, 2, gfun, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  double Vi[6], V = 1;
  for (int i = 0; i < 6; i++) Vi[i] = 1.0 / (3 * (1 + g_a[i]) * (1 + g_a[i])), V *= 1 + Vi[i];
  V -= 1;
  for (size_t i = 0; i < 6; i++) {
    double s1 = Vi[i] / V, st = Vi[i] / V;
    for (size_t j = 0; j < 6; j++)
      if (j != i) st *= 1 + Vi[j];
    const sidetrack_sa_index *e = find(&r, 0, i), *e2 = find(&r, 1, i);
    /* 3 bootstrap standard errors, as for Ishigami; at N = 4096 they are
     * 0.0002-0.018 (measured errors <= 0.006, for S_T of x1) */
    double se1 = e->S1_conf / 1.96, set = e->ST_conf / 1.96;
    assert_true(se1 < 0.02 && set < 0.02);
    assert_true(fabs(e->S1 - s1) < 3 * se1 + 1e-4);
    assert_true(fabs(e->ST - st) < 3 * set + 1e-4);
    /* centring makes the indices invariant under y -> 2 y + 5 to rounding */
    assert_true(fabs(e2->S1 - e->S1) < 1e-9 && fabs(e2->ST - e->ST) < 1e-9);
  }
  /* the order of importance follows a_i: factor 0 first, the a = 99 ones last */
  assert_int_equal(r.index[0].factor, 0);
  assert_int_equal(r.index[1].factor, 1);
  assert_int_equal(r.index[2].factor, 2);
  sidetrack_sa_result_free(&r);
}

/* ------------------------------------------------------------- Morris */

static const double lin_c[4] = {3.0, -2.0, 0.5, 0.0};

static int linear(void *ud, const double *x, double *y) {
  (void)ud;
  y[0] = 1.0 + lin_c[0] * x[0] + lin_c[1] * x[1] + lin_c[2] * x[2] + lin_c[3] * x[3];
  return 0;
}

static void test_morris_linear(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  double lo[4] = {0, 0, 0, 0}, hi[4] = {1, 1, 1, 1};
  sidetrack_sa_result r;
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 4, lo, hi, 1, linear, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(r.evaluations, 10 * 5); /* R (k + 1) */
  for (size_t i = 0; i < 4; i++) {
    const sidetrack_sa_index *e = find(&r, 0, i);
    /* every elementary effect of a linear function is its coefficient
     * (per unit range): mu = c, mu* = |c|, sigma = 0 and a zero-width
     * interval, to rounding of the differences (1e-12) */
    assert_int_equal(e->effects, 10);
    assert_true(fabs(e->mu - lin_c[i]) < 1e-12);
    assert_true(fabs(e->mu_star - fabs(lin_c[i])) < 1e-12);
    assert_true(e->sigma < 1e-12 && e->mu_star_conf < 1e-12);
  }
  assert_true(find(&r, 0, 3)->mu_star == 0.0); /* exactly zero: x4 does not enter */
  /* ranked by mu*: 3, 2, 0.5, 0 */
  assert_int_equal(r.index[0].factor, 0);
  assert_int_equal(r.index[1].factor, 1);
  assert_int_equal(r.index[2].factor, 2);
  assert_int_equal(r.index[3].factor, 3);
  sidetrack_sa_result_free(&r);
  /* on a range [lo, hi] the effect per range is c (hi - lo) */
  double lo2[4] = {-1, 10, 0, 0}, hi2[4] = {3, 12, 0.5, 1};
  assert_int_equal(sidetrack_sa_run(&o, 4, lo2, hi2, 1, linear, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  for (size_t i = 0; i < 4; i++)
    assert_true(fabs(find(&r, 0, i)->mu_star - fabs(lin_c[i]) * (hi2[i] - lo2[i])) < 1e-11);
  sidetrack_sa_result_free(&r);
}

/* Ishigami under Morris: x3 enters only through x1 (no effect alone but an
 * interaction), so it has sigma > 0; x2 enters alone and non-linearly. */
static void test_morris_trajectories(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  double lo[3] = {-M_PI, -M_PI, -M_PI}, hi[3] = {M_PI, M_PI, M_PI};
  size_t n = 0;
  double *x = NULL;
  char msg[256];
  assert_int_equal(sidetrack_sa_sample(&o, 3, lo, hi, &n, &x, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(n, 40);
  /* each trajectory: k + 1 points on the 4-level grid, consecutive points
   * differ in exactly one factor by Delta = 2/3 of the range, every factor
   * once */
  for (size_t t = 0; t < 10; t++) {
    int moved[3] = {0, 0, 0};
    for (size_t s = 0; s < 4; s++)
      for (size_t i = 0; i < 3; i++) {
        double u = (x[(t * 4 + s) * 3 + i] + M_PI) / (2 * M_PI) * 3;
        assert_true(fabs(u - round(u)) < 1e-12);
      }
    for (size_t s = 1; s < 4; s++) {
      int nd = 0;
      for (size_t i = 0; i < 3; i++) {
        double d = x[(t * 4 + s) * 3 + i] - x[(t * 4 + s - 1) * 3 + i];
        if (d != 0) {
          nd++, moved[i]++;
          assert_true(fabs(fabs(d) - 2.0 / 3.0 * 2 * M_PI) < 1e-12);
        }
      }
      assert_int_equal(nd, 1);
    }
    assert_true(moved[0] == 1 && moved[1] == 1 && moved[2] == 1);
  }
  /* Campolongo selection: the chosen set spreads more than the first R
   * candidates would (the same seed with candidates = R takes exactly them) */
  sidetrack_sa_options o2 = o;
  o2.candidates = o.trajectories;
  size_t n2 = 0;
  double *x2 = NULL;
  assert_int_equal(sidetrack_sa_sample(&o2, 3, lo, hi, &n2, &x2, msg, sizeof msg), SIDETRACK_OK);
  double spread[2] = {0, 0};
  const double *xs[2] = {x, x2};
  for (int w = 0; w < 2; w++)
    for (size_t m = 0; m < 10; m++)
      for (size_t l = 0; l < m; l++) {
        double d = 0;
        for (size_t i = 0; i < 4; i++)
          for (size_t j = 0; j < 4; j++) {
            double s = 0;
            for (size_t q = 0; q < 3; q++) {
              double e = xs[w][(m * 4 + i) * 3 + q] - xs[w][(l * 4 + j) * 3 + q];
              s += e * e;
            }
            d += sqrt(s);
          }
        spread[w] += d * d;
      }
  assert_true(spread[0] > spread[1]);
  free(x), free(x2);

  sidetrack_sa_result r;
  o.trajectories = 50;
  assert_int_equal(sidetrack_sa_run(&o, 3, lo, hi, 1, ishigami, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  const sidetrack_sa_index *e3 = find(&r, 0, 2);
  assert_true(e3->sigma > 0 && e3->mu_star > 0);
  assert_true(e3->mu_star_conf > 0 && e3->mu_star_conf < e3->mu_star);
  sidetrack_sa_result_free(&r);
}

/* A failed point drops its effects (Morris) or its base point (Sobol). */
static int fail_some(void *ud, const double *x, double *y) {
  int *calls = ud;
  (*calls)++;
  y[0] = x[0] + 2 * x[1];
  return *calls % 7 == 0 ? -1 : 0;
}

static void test_failures(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  double lo[2] = {0, 0}, hi[2] = {1, 1};
  sidetrack_sa_result r;
  char msg[256];
  int calls = 0;
  assert_int_equal(sidetrack_sa_run(&o, 2, lo, hi, 1, fail_some, &calls, &r, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(r.failed_evaluations, 30 / 7);
  long used = find(&r, 0, 0)->effects + find(&r, 0, 1)->effects;
  assert_true(used < 20 && used >= 20 - 2 * 4);
  assert_true(fabs(find(&r, 0, 1)->mu_star - 2) < 1e-12); /* what is left is still exact */
  sidetrack_sa_result_free(&r);
  o.method = SIDETRACK_SOBOL;
  o.samples = 64;
  calls = 0;
  assert_int_equal(sidetrack_sa_run(&o, 2, lo, hi, 1, fail_some, &calls, &r, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(r.failed_evaluations, 256 / 7);
  assert_true(r.used < 64 && r.used > 64 - 256 / 7 - 1);
  sidetrack_sa_result_free(&r);
}

static void test_options(void **state) {
  (void)state;
  sidetrack_sa_options o;
  char msg[256];
  sidetrack_sa_options_preset(&o, "default");
  assert_int_equal(sidetrack_sa_options_validate(&o, 3, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(sidetrack_sa_options_validate(&o, 0, msg, sizeof msg), SIDETRACK_EINVAL);
  o.levels = 5;
  assert_int_equal(sidetrack_sa_options_validate(&o, 3, msg, sizeof msg), SIDETRACK_EINVAL);
  sidetrack_sa_options_preset(&o, "default");
  o.trajectories = 1;
  assert_int_equal(sidetrack_sa_options_validate(&o, 3, msg, sizeof msg), SIDETRACK_EINVAL);
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL;
  assert_int_equal(sidetrack_sa_options_validate(&o, 21, msg, sizeof msg), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_sa_options_validate(&o, 20, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(sidetrack_sa_options_preset(&o, "nope"), SIDETRACK_EINVAL);
}

/* ----------------------------------------------------------------- sweep */

static void test_sweep_grid(void **state) {
  (void)state;
  sidetrack_sweep_axis ax[2];
  char msg[256];
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wob", "15 kN:60 kN:4", ':', &ax[0], msg, sizeof msg),
                   SIDETRACK_OK);
  assert_int_equal(
      sidetrack_sweep_axis_parse("operation.speed", "1, 8, 3, log", ',', &ax[1], msg, sizeof msg),
      SIDETRACK_OK);
  assert_true(ax[0].lower == 15000 && ax[0].upper == 60000 && ax[0].n == 4 && !ax[0].log);
  assert_true(ax[1].log && ax[1].n == 3);
  /* ends exact, log midpoint the geometric mean */
  assert_true(sidetrack_sweep_axis_value(&ax[0], 0) == 15000 &&
              sidetrack_sweep_axis_value(&ax[0], 3) == 60000);
  assert_true(sidetrack_sweep_axis_value(&ax[0], 1) == 30000);
  assert_true(fabs(sidetrack_sweep_axis_value(&ax[1], 1) - sqrt(8.0)) < 1e-15);
  size_t n = 0;
  double *x = NULL;
  assert_int_equal(sidetrack_sweep_grid(2, ax, &n, &x, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(n, 12);
  /* row-major: the last axis fastest */
  for (size_t p = 0; p < n; p++) {
    assert_true(x[p * 2] == sidetrack_sweep_axis_value(&ax[0], (int)(p / 3)));
    assert_true(x[p * 2 + 1] == sidetrack_sweep_axis_value(&ax[1], (int)(p % 3)));
  }
  free(x);
  /* bad axes */
  sidetrack_sweep_axis b;
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wob", "15 kN:60 kN:1", ':', &b, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "at least 2"));
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wob", "60 kN:15 kN:3", ':', &b, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wob", "0:15 kN:3:log", ':', &b, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wobb", "1:2:3", ':', &b, msg, sizeof msg),
                   SIDETRACK_EKEY);
  assert_int_equal(sidetrack_sweep_axis_parse("simulation.method", "1:2:3", ':', &b, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_sweep_axis_parse("operation.wob", "1:2:3.5", ':', &b, msg, sizeof msg),
                   SIDETRACK_ESYNTAX);
  sidetrack_sweep_axis twice[2] = {ax[0], ax[0]};
  assert_int_equal(sidetrack_sweep_grid(2, twice, &n, &x, msg, sizeof msg), SIDETRACK_EINVAL);
}

/* [sweep] through the problem reader: axes in file order, units, log,
 * the metrics list, and a base file's list replaced by a file's section. */
static void test_problem_sweep(void **state) {
  (void)state;
  char dir[] = "/tmp/test_sweep_XXXXXX", path[256], path2[256];
  assert_non_null(mkdtemp(dir));
  snprintf(path, sizeof path, "%s/a.ini", dir);
  snprintf(path2, sizeof path2, "%s/b.ini", dir);
  char cwd[1024];
  assert_non_null(getcwd(cwd, sizeof cwd));
  FILE *f = fopen(path, "w");
  fprintf(f,
          "[problem]\nbase = %s/problems/paper.ini\n[sweep]\noperation.wob = 15 kN, 60 kN, 16\n"
          "operation.speed = 1.5 rad/s, 8 rad/s, 5, log\nmetrics = overcut_mm, stick_slip\n",
          cwd);
  fclose(f);
  f = fopen(path2, "w");
  fprintf(f, "[problem]\nbase = a.ini\n[sweep]\ntool.L2 = 250 mm, 450 mm, 3\n");
  fclose(f);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, path), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_nsweep(pb), 2);
  const sidetrack_sweep_axis *a = sidetrack_problem_sweep(pb, 0), *b = sidetrack_problem_sweep(pb, 1);
  assert_string_equal(a->key, "operation.wob");
  assert_true(a->lower == 15000 && a->upper == 60000 && a->n == 16 && !a->log && a->line == 4);
  assert_true(b->lower == 1.5 && b->upper == 8 && b->n == 5 && b->log && b->line == 5);
  assert_string_equal(sidetrack_problem_sweep_metrics(pb), "overcut_mm, stick_slip");
  assert_null(sidetrack_problem_sweep(pb, 2));
  assert_int_equal(sidetrack_problem_load(pb, path2), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_nsweep(pb), 1);
  assert_string_equal(sidetrack_problem_sweep(pb, 0)->key, "tool.L2");
  assert_string_equal(sidetrack_problem_sweep_metrics(pb), "");
  sidetrack_problem_destroy(pb);
  remove(path), remove(path2), rmdir(dir);
}

/* ----------------------------------------------------------------- model */

/* The window mill diameter enters only Eq. 59 and the window length
 * (docs/model.md 7), never the dynamics: its effect on the peak bit torque is exactly 0.
 * The spacings L2, L3 enter the dynamics but not the milling time (window
 * length / ROP, Eq. 57): exactly 0 there too. Short stages keep it fast. */
static void model_zero_effects(sidetrack_sa_method method) {
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_set(pb, "simulation.duration=0.02"), SIDETRACK_OK);
  const char *keys[4] = {"tool.window_mill_diameter", "tool.L2", "tool.L3", "operation.wob"};
  double lo[4] = {0.175, 0.25, 0.25, 15e3}, hi[4] = {0.195, 0.45, 0.45, 60e3};
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = method;
  o.trajectories = 3;
  o.samples = 4;
  o.bootstrap = 50;
  size_t n = 0;
  double *x = NULL;
  char msg[512];
  assert_int_equal(sidetrack_sa_sample(&o, 4, lo, hi, &n, &x, msg, sizeof msg), SIDETRACK_OK);
  size_t nm = sidetrack_problem_metric_count(pb);
  double *y = malloc(n * nm * sizeof *y);
  sidetrack_eval_status *st = malloc(n * sizeof *st);
  int *ok = malloc(n * sizeof *ok);
  sidetrack_batch b = sidetrack_batch_create(pb, 4, keys);
  assert_non_null(b);
  sidetrack_batch_set_jobs(b, 2);
  sidetrack_batch_result br;
  assert_int_equal(sidetrack_batch_run(b, n, x, y, st, &br), SIDETRACK_OK);
  for (size_t i = 0; i < n; i++) ok[i] = st[i] == SIDETRACK_EVAL_OK;
  assert_int_equal(br.failed_evaluations, 0);
  sidetrack_sa_result r;
  assert_int_equal(sidetrack_sa_analyse(&o, 4, n, x, nm, y, ok, &r, msg, sizeof msg), SIDETRACK_OK);
  int torque = sidetrack_problem_metric_index(pb, "peak_bit_torque_Nm");
  int mtime = sidetrack_problem_metric_index(pb, "milling_time_h");
  int overcut = sidetrack_problem_metric_index(pb, "overcut_mm");
  assert_true(torque >= 0 && mtime >= 0 && overcut >= 0);
  const sidetrack_sa_index *d_t = find(&r, (size_t)torque, 0);
  const sidetrack_sa_index *l2_m = find(&r, (size_t)mtime, 1), *l3_m = find(&r, (size_t)mtime, 2);
  const sidetrack_sa_index *w_m = find(&r, (size_t)mtime, 3), *l2_o = find(&r, (size_t)overcut, 1);
  if (method == SIDETRACK_MORRIS) {
    assert_true(d_t->mu_star == 0.0 && d_t->sigma == 0.0);
    assert_true(l2_m->mu_star == 0.0 && l3_m->mu_star == 0.0);
    assert_true(w_m->mu_star > 0 && l2_o->mu_star > 0); /* and the keys that do enter, do */
  } else {
    assert_true(d_t->S1 == 0.0 && d_t->ST == 0.0);
    assert_true(l2_m->S1 == 0.0 && l2_m->ST == 0.0 && l3_m->S1 == 0.0 && l3_m->ST == 0.0);
    assert_true(w_m->ST > 0 && l2_o->ST > 0);
  }
  sidetrack_sa_result_free(&r);
  sidetrack_batch_destroy(b);
  free(x), free(y), free(st), free(ok);
  sidetrack_problem_destroy(pb);
}

/* ----------------------------------------------- [uncertain] factors */

/* sidetrack_uncertain_factor: t in [0, 1] -> a value; the bounds exactly
 * for uniform and triangular, the 0.1 % and 99.9 % quantiles for normal
 * and lognormal (z(0.999) = 3.090232306167813). */
static void test_uncertain_factor_scale(void **state) {
  (void)state;
  const double z = 3.090232306167813;
  sidetrack_uncertain_var u = {"damping.torsional", SIDETRACK_DIST_UNIFORM, 50, 200, 0, 0, 0, 0, 0};
  assert_true(sidetrack_uncertain_factor(&u, 0) == 50 && sidetrack_uncertain_factor(&u, 1) == 200);
  assert_true(fabs(sidetrack_uncertain_factor(&u, 0.25) - 87.5) <= 1e-13);
  assert_true(isnan(sidetrack_uncertain_factor(&u, -0.01)) && isnan(sidetrack_uncertain_factor(&u, 1.01)));
  u.dist = SIDETRACK_DIST_NORMAL, u.a = 100, u.b = 10;
  assert_true(fabs(sidetrack_uncertain_factor(&u, 0) - (100 - 10 * z)) <= 1e-9);
  assert_true(fabs(sidetrack_uncertain_factor(&u, 1) - (100 + 10 * z)) <= 1e-9);
  assert_true(fabs(sidetrack_uncertain_factor(&u, 0.5) - 100) <= 1e-12);
  u.dist = SIDETRACK_DIST_LOGNORMAL, u.a = 100, u.b = 0.5;
  assert_true(fabs(sidetrack_uncertain_factor(&u, 0.5) - 100) <= 1e-12);
  assert_true(fabs(sidetrack_uncertain_factor(&u, 1) - 100 * exp(0.5 * z)) <= 1e-7);
  /* triangular(0, 1, 4): ends, and F(mode) = 1/4 */
  u.dist = SIDETRACK_DIST_TRIANGULAR, u.a = 0, u.b = 1, u.c = 4;
  assert_true(sidetrack_uncertain_factor(&u, 0) == 0 && sidetrack_uncertain_factor(&u, 1) == 4);
  assert_true(fabs(sidetrack_uncertain_factor(&u, 0.25) - 1) <= 1e-15);
}

/* Sampled uniformly in t, the factors carry their distributions' variance:
 * y = X1 + X2, X1 normal(0, 1) cut at +-z (variance 1 - 2 z phi(z)/0.998 =
 * 0.979152), X2 uniform(0, 1) (variance 1/12) -- S1 = ST = V_i / (V1 + V2):
 * 0.92158 and 0.07842. Treating t itself as the factor would give 0.5 each. */
static int normal_plus_uniform(void *ud, const double *t, double *y) {
  const sidetrack_uncertain_var *u = ud;
  y[0] = sidetrack_uncertain_factor(&u[0], t[0]) + sidetrack_uncertain_factor(&u[1], t[1]);
  return 0;
}

static void test_sobol_on_distributions(void **state) {
  (void)state;
  const double z = 3.090232306167813, phi = exp(-z * z / 2) / sqrt(2 * M_PI);
  double v1 = 1 - 2 * z * phi / 0.998, v2 = 1.0 / 12, S[2] = {v1 / (v1 + v2), v2 / (v1 + v2)};
  sidetrack_uncertain_var u[2] = {{"damping.torsional", SIDETRACK_DIST_NORMAL, 0, 1, 0, 0, 0, 0, 0},
                                  {"damping.lateral", SIDETRACK_DIST_UNIFORM, 0, 1, 0, 0, 0, 0, 0}};
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL;
  o.samples = 8192;
  o.bootstrap = 200;
  double lo[2] = {0, 0}, hi[2] = {1, 1};
  sidetrack_sa_result r;
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 2, lo, hi, 1, normal_plus_uniform, u, &r, msg, sizeof msg),
                   SIDETRACK_OK);
  for (size_t i = 0; i < 2; i++) {
    const sidetrack_sa_index *e = find(&r, 0, i);
    /* 3 bootstrap standard errors, as for Ishigami (at N = 8192 they are
     * 0.011-0.015, measured errors <= 0.003); t as the factor would be off
     * by 0.42 */
    double se1 = e->S1_conf / 1.96, set = e->ST_conf / 1.96;
    assert_true(se1 < 0.03 && set < 0.03);
    assert_true(fabs(e->S1 - S[i]) < 3 * se1);
    assert_true(fabs(e->ST - S[i]) < 3 * set);
  }
  sidetrack_sa_result_free(&r);
}

/* A factor that enters a billion times more weakly than the other: its S1
 * is 1.9e-12 +- 1.7e-10 (the estimator's noise scales with the factor's
 * weight), ST 1e-18: resolved as negligible, not "wide" as the bare rule
 * |index| < half-width would say (more samples would not make it matter);
 * the strong factor's indices are 1 and not wide either. */
static int weak_second(void *ud, const double *x, double *y) {
  (void)ud;
  y[0] = x[0] + 1e-9 * x[1];
  return 0;
}

static void test_sobol_negligible_not_wide(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL;
  o.samples = 256;
  o.bootstrap = 200;
  double lo[2] = {0, 0}, hi[2] = {1, 1};
  sidetrack_sa_result r;
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 2, lo, hi, 1, weak_second, NULL, &r, msg, sizeof msg), SIDETRACK_OK);
  const sidetrack_sa_index *a = find(&r, 0, 0), *b = find(&r, 0, 1);
  assert_true(fabs(a->S1 - 1) < 0.05 && !a->wide);
  assert_true(fabs(b->S1) < 1e-8 && b->S1_conf < 1e-8 && fabs(b->ST) < 1e-8);
  assert_false(b->wide);
  sidetrack_sa_result_free(&r);
}

static void test_model_zero_morris(void **state) {
  (void)state;
  model_zero_effects(SIDETRACK_MORRIS);
}

static void test_model_zero_sobol(void **state) {
  (void)state;
  model_zero_effects(SIDETRACK_SOBOL);
}

/* ---------------------------------------------------------------- handle */

/* Closed form on the handle's rows: with u = tool.L2, w = operation.wob
 * and c = damping.torsional, overcut_mm = 1000 u + w / 1000 and
 * clearance_mm = c. Linear: every Morris elementary effect of a factor is
 * its slope times its range (span of the distribution for an uncertain
 * one), so mu = mu* = that and sigma = 0. */
static _Atomic long sa_calls;

static sidetrack_status sa_form(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                char *reason, size_t n) {
  (void)ud, (void)reason, (void)n;
  sa_calls++;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  m[sidetrack_metric_index("overcut_mm")] = 1000 * p->L2 + p->W0 / 1000;
  m[sidetrack_metric_index("clearance_mm")] = p->c_t;
  return SIDETRACK_OK;
}

static sidetrack_problem sa_problem(const char *name, int uncertain) {
  char dir[] = "/tmp/test_sa_handle_XXXXXX", path[256], cwd[1024];
  assert_non_null(mkdtemp(dir));
  assert_non_null(getcwd(cwd, sizeof cwd));
  snprintf(path, sizeof path, "%s/%s.ini", dir, name);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f,
          "[problem]\nbase = %s/problems/paper.ini\n[design]\ntool.L2 = 250 mm, 450 mm\n"
          "operation.wob = 10 kN, 50 kN\n[objective]\novercut_mm = minimize\n%s",
          cwd,
          uncertain ? "[uncertain]\ndamping.torsional = uniform(50 N*m*s/rad, 150 N*m*s/rad)\nsamples = 3\n"
                    : "");
  fclose(f);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, path), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  remove(path), rmdir(dir);
  return pb;
}

static sidetrack_sensitivity sa_handle(sidetrack_problem pb) {
  sidetrack_sensitivity s = sidetrack_sensitivity_create(pb);
  assert_non_null(s);
  assert_int_equal(sidetrack_sensitivity_set_evaluator(s, sa_form, NULL), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_set_jobs(s, 2), SIDETRACK_OK);
  return s;
}

static void test_handle_morris_linear(void **state) {
  (void)state;
  assert_null(sidetrack_sensitivity_create(NULL));
  sidetrack_sensitivity_destroy(NULL);
  sidetrack_problem pb = sa_problem("lin", 1);
  sidetrack_sensitivity s = sa_handle(pb);
  assert_int_equal(sidetrack_sensitivity_set_factors(s, SIDETRACK_FACTORS_ALL), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_nfactors(s), 3);
  const char *const *f = sidetrack_sensitivity_factors(s);
  assert_string_equal(f[0], "tool.L2"); /* design first, then uncertain */
  assert_string_equal(f[1], "operation.wob");
  assert_string_equal(f[2], "damping.torsional");
  assert_int_equal(sidetrack_sensitivity_nominal(s), 1);
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.trajectories = 4, o.bootstrap = 20;
  assert_int_equal(sidetrack_sensitivity_set_options(s, &o), SIDETRACK_OK);
  size_t io = (size_t)sidetrack_metric_index("overcut_mm"),
         ic = (size_t)sidetrack_metric_index("clearance_mm");
  const size_t sel[2] = {io, ic};
  assert_int_equal(sidetrack_sensitivity_set_metrics(s, 2, sel), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_prepare(s), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_npoints(s), 4 * (3 + 1));
  sa_calls = 0;
  sidetrack_batch_result br;
  assert_int_equal(sidetrack_sensitivity_run(s, &br), SIDETRACK_OK);
  assert_int_equal(br.evaluations, 16); /* uncertain factors: one simulation a point */
  assert_int_equal(sa_calls, 16);
  const size_t *mi = NULL;
  const sidetrack_sa_result *r = sidetrack_sensitivity_result(s, &mi);
  assert_non_null(r);
  assert_int_equal(r->nmetrics, 2);
  assert_true(mi[0] == io && mi[1] == ic);
  assert_int_equal(r->evaluations, 16);
  assert_int_equal(r->used, 4);
  /* slope x range: overcut 1000 x 0.2 m and 40 kN / 1000; clearance 100 */
  const double want[2][3] = {{200, 40, 0}, {0, 0, 100}};
  for (size_t m = 0; m < 2; m++)
    for (size_t i = 0; i < 3; i++) {
      const sidetrack_sa_index *e = find(r, m, i);
      assert_non_null(e);
      if (fabs(e->mu_star - want[m][i]) > 1e-9 * (1 + want[m][i]) ||
          fabs(e->mu - want[m][i]) > 1e-9 * (1 + want[m][i]))
        fail_msg("metric %zu factor %zu: mu %g mu* %g, want %g", m, i, e->mu, e->mu_star, want[m][i]);
      assert_true(fabs(e->sigma) < 1e-6 * (1 + want[m][i]));
    }
  /* with uncertain factors the outputs are base metrics only */
  const size_t stat[1] = {sidetrack_metric_count()};
  assert_int_equal(sidetrack_sensitivity_set_metrics(s, 1, stat), SIDETRACK_EINVAL);
  sidetrack_sensitivity_destroy(s);
  sidetrack_problem_destroy(pb);
}

/* The handle's indices equal the building blocks' (sidetrack_sa_run) on the
 * same closed form and options: the same sample, the same analysis. */
static int sa_form_direct(void *ud, const double *x, double *y) {
  (void)ud;
  y[0] = 1000 * x[0] + x[1] / 1000;
  return 0;
}

static void test_handle_equals_sa_run(void **state) {
  (void)state;
  sidetrack_problem pb = sa_problem("sobol", 0);
  sidetrack_sensitivity s = sa_handle(pb);
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL, o.samples = 16, o.bootstrap = 30;
  assert_int_equal(sidetrack_sensitivity_set_options(s, &o), SIDETRACK_OK); /* factors: design */
  size_t io = (size_t)sidetrack_metric_index("overcut_mm");
  assert_int_equal(sidetrack_sensitivity_set_metrics(s, 1, &io), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_run(s, NULL), SIDETRACK_OK);
  const sidetrack_sa_result *r = sidetrack_sensitivity_result(s, NULL);
  assert_non_null(r);
  sidetrack_sa_result ref;
  double lo[2] = {0.25, 10000}, hi[2] = {0.45, 50000};
  char msg[256];
  assert_int_equal(sidetrack_sa_run(&o, 2, lo, hi, 1, sa_form_direct, NULL, &ref, msg, sizeof msg),
                   SIDETRACK_OK);
  assert_int_equal(r->nfactors, 2);
  assert_int_equal(r->evaluations, 16 * (2 + 2));
  for (size_t i = 0; i < 2; i++) {
    assert_int_equal(r->index[i].factor, ref.index[i].factor);
    assert_true(fabs(r->index[i].S1 - ref.index[i].S1) < 1e-12 &&
                fabs(r->index[i].ST - ref.index[i].ST) < 1e-12);
  }
  sidetrack_sa_result_free(&ref);
  /* a problem without [uncertain]: those factors are refused */
  assert_int_equal(sidetrack_sensitivity_set_factors(s, SIDETRACK_FACTORS_UNCERTAIN), SIDETRACK_EINVAL);
  assert_string_equal(sidetrack_sensitivity_errmsg(s), "the problem has no [uncertain] parameters");
  assert_null(sidetrack_sensitivity_result(s, NULL));
  sidetrack_sensitivity_destroy(s);
  sidetrack_problem_destroy(pb);
}

/* [design] factors with a statistic among the outputs: each point is a
 * design on the samples (1 + 3 simulations); the statistic is analysed. */
static void test_handle_uncertain_batch(void **state) {
  (void)state;
  sidetrack_problem pb = sa_problem("robust", 1);
  char msg[256];
  assert_int_equal(sidetrack_problem_add_metric(pb, "overcut_mm.max"), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_problem_errmsg(pb));
  sidetrack_sensitivity s = sa_handle(pb);
  assert_int_equal(sidetrack_sensitivity_nominal(s), 0);
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.trajectories = 2, o.bootstrap = 20;
  assert_int_equal(sidetrack_sensitivity_set_options(s, &o), SIDETRACK_OK);
  size_t is = (size_t)sidetrack_problem_metric_index(pb, "overcut_mm.max");
  assert_int_equal(sidetrack_sensitivity_set_metrics(s, 1, &is), SIDETRACK_OK);
  sa_calls = 0;
  sidetrack_batch_result br;
  assert_int_equal(sidetrack_sensitivity_run(s, &br), SIDETRACK_OK);
  assert_int_equal(sa_calls, 2 * 3 * (1 + 3));
  const sidetrack_sa_result *r = sidetrack_sensitivity_result(s, NULL);
  assert_int_equal(r->evaluations, 2 * 3 * (1 + 3)); /* simulations, not points */
  /* overcut does not depend on c: its max over the samples is the nominal */
  assert_true(fabs(find(r, 0, 0)->mu_star - 200) < 1e-9 && fabs(find(r, 0, 1)->mu_star - 40) < 1e-9);
  const sidetrack_eval_status *st = sidetrack_sensitivity_status(s);
  for (size_t p = 0; p < sidetrack_sensitivity_npoints(s); p++) assert_int_equal(st[p], SIDETRACK_EVAL_OK);
  /* with a journal, a second run of the same handle is answered by it */
  char jdir[] = "/tmp/test_sa_journal_XXXXXX", jpath[300];
  assert_non_null(mkdtemp(jdir));
  snprintf(jpath, sizeof jpath, "%s/sa.sqlite", jdir);
  assert_int_equal(sidetrack_sensitivity_set_journal(s, jpath, 0), SIDETRACK_OK);
  assert_int_equal(sidetrack_sensitivity_run(s, &br), SIDETRACK_OK);
  assert_int_equal(br.cached_evaluations, 0);
  sa_calls = 0;
  assert_int_equal(sidetrack_sensitivity_run(s, &br), SIDETRACK_OK);
  assert_int_equal(sa_calls, 0);
  assert_int_equal(br.cached_evaluations, br.evaluations);
  assert_true(fabs(find(sidetrack_sensitivity_result(s, NULL), 0, 0)->mu_star - 200) < 1e-9);
  sidetrack_sensitivity_destroy(s);
  char side[320];
  snprintf(side, sizeof side, "%s-wal", jpath), remove(side);
  snprintf(side, sizeof side, "%s-shm", jpath), remove(side);
  remove(jpath), rmdir(jdir);
  sidetrack_problem_destroy(pb);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ishigami_exact_values),
      cmocka_unit_test(test_sobol_ishigami),
      cmocka_unit_test(test_sobol_gfunction),
      cmocka_unit_test(test_morris_linear),
      cmocka_unit_test(test_morris_trajectories),
      cmocka_unit_test(test_failures),
      cmocka_unit_test(test_options),
      cmocka_unit_test(test_sweep_grid),
      cmocka_unit_test(test_uncertain_factor_scale),
      cmocka_unit_test(test_sobol_on_distributions),
      cmocka_unit_test(test_sobol_negligible_not_wide),
      cmocka_unit_test(test_problem_sweep),
      cmocka_unit_test(test_model_zero_morris),
      cmocka_unit_test(test_model_zero_sobol),
      cmocka_unit_test(test_handle_morris_linear),
      cmocka_unit_test(test_handle_equals_sa_run),
      cmocka_unit_test(test_handle_uncertain_batch),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
