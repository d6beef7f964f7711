/*
 * test_study_values -- every number a study reports, against an independent
 * computation of the same quantity from its definition: the
 * sample set recomputed from its seed and rule, each statistic from the
 * per-sample values, each interval from its quantile and standard error,
 * the covariance from the Jacobian. Exact (bit for bit or to a few ulps)
 * where the definition is exact; the calibration's estimates to the
 * solver's resolution. The existing tests check that the estimators
 * converge to known indices and that intervals cover at their rate; these
 * check the arithmetic of each line, so a wrong denominator, quantile,
 * scaling, index or an unshuffled permutation fails here.
 *
 *   Morris: the trajectories (candidates from MT19937(seed), greedy
 *     spread selection), mu, mu*, sigma (n - 1), effects, used, and the
 *     bootstrap half-width z_{(1+c)/2} sd(boot) replayed from the seed.
 *   Sobol': the A, B, AB_i points (GSL Sobol' sequence, point 0 skipped),
 *     S1, ST (Saltelli 2010, Jansen), their bootstrap half-widths.
 *   uq sampling: LHS (shuffled strata per key), Sobol' (Cranley-Patterson
 *     shift), random, through the inverse CDFs.
 *   uq statistics: mean, std, min, max, pNN (type 7) over the successful
 *     samples; the JSON's mean_conf95 = mean -+ t(0.975, n-1) s/sqrt(n);
 *     failed_samples with the nominal model failing while the samples
 *     succeed, and samples failing while the nominal succeeds.
 *   calibration: a model linear in the parameters, so the least-squares
 *     solution, chi2, covariance s^2 (A^T A)^-1 (s^2 = chi2/dof without
 *     sigmas, 1 with them), std_error, ci95 (Student t), correlation,
 *     residuals (sigma = each metric's RMS without sigmas) and the
 *     condition number (1 + |r|)/(1 - |r|) of the column-scaled 2 x 2
 *     normal matrix are closed forms.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_qrng.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sidetrack.h"

#define TMPDIR_TAG "values"
#include "test_tmpdir.h"

/* |a - b| <= tol (|b| + floor): tol relative, floor the scale of a zero */
#define NEAR(a, b, tol, floor)                                                           \
  do {                                                                                   \
    double a_ = (a), b_ = (b);                                                           \
    if (!(fabs(a_ - b_) <= (tol) * (fabs(b_) + (floor))))                                \
      fail_msg("%s = %.17g, want %.17g (%s; diff %.3g)", #a, a_, b_, #b, fabs(a_ - b_)); \
  } while (0)

static double mean_of(const double *v, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; i++) s += v[i];
  return s / (double)n;
}

static double sd_of(const double *v, size_t n) {
  double m = mean_of(v, n), s = 0;
  for (size_t i = 0; i < n; i++) s += (v[i] - m) * (v[i] - m);
  return sqrt(s / (double)(n - 1));
}

static const sidetrack_sa_index *find(const sidetrack_sa_result *r, size_t m, size_t factor) {
  for (size_t i = 0; i < r->nfactors; i++)
    if (r->index[m * r->nfactors + i].factor == factor) return &r->index[m * r->nfactors + i];
  fail_msg("factor %zu of metric %zu not in the result", factor, m);
  return NULL;
}

/* ================================================================ Morris */

#define MK 3
#define MNM 2

static void morris_f(const double *x, double *y) {
  y[0] = x[0] * x[0] + 2 * x[0] * x[1] + 3 * x[2];
  y[1] = exp(x[1] / 4) - x[2] * x[0];
}

/* The trajectories by the rule of sensitivity.c's header, from the seed:
 * M candidates (per factor a base level in 0..P/2-1 and a direction, then
 * a shuffled order), greedy elimination of the least spread, levels/(P-1). */
static double *morris_reference_sample(const sidetrack_sa_options *o, size_t k, size_t *R_out) {
  size_t M =
      (size_t)(o->candidates > 0 ? o->candidates : (10 * o->trajectories < 50 ? 50 : 10 * o->trajectories));
  size_t R = (size_t)o->trajectories, np = k + 1;
  unsigned long half = (unsigned long)o->levels / 2;
  double *cand = malloc(M * np * k * sizeof *cand), *x = malloc(R * np * k * sizeof *x);
  assert_non_null(cand);
  assert_non_null(x);
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, o->seed);
  for (size_t m = 0; m < M; m++) {
    double *t = cand + m * np * k, sgn[16];
    size_t order[16];
    for (size_t i = 0; i < k; i++) {
      double base = (double)gsl_rng_uniform_int(rng, half);
      sgn[i] = gsl_rng_uniform_int(rng, 2) == 1 ? -1.0 : 1.0;
      t[i] = sgn[i] < 0 ? base + (double)half : base;
      order[i] = i;
    }
    gsl_ran_shuffle(rng, order, k, sizeof *order);
    for (size_t s = 1; s < np; s++) {
      for (size_t i = 0; i < k; i++) t[s * k + i] = t[(s - 1) * k + i];
      t[s * k + order[s - 1]] += sgn[order[s - 1]] * (double)half;
    }
  }
  gsl_rng_free(rng);
  /* D^2 of a pair: (sum over point pairs of Euclidean distances)^2 */
  double *d2 = calloc(M * M, sizeof *d2);
  assert_non_null(d2);
  for (size_t a = 0; a < M; a++)
    for (size_t b = 0; b < M; b++) {
      if (a == b) continue;
      double d = 0;
      for (size_t i = 0; i < np; i++)
        for (size_t j = 0; j < np; j++) {
          double s = 0;
          for (size_t q = 0; q < k; q++) {
            double e = cand[a * np * k + i * k + q] - cand[b * np * k + j * k + q];
            s += e * e;
          }
          d += sqrt(s);
        }
      d2[a * M + b] = d * d;
    }
  char *in = malloc(M);
  assert_non_null(in);
  memset(in, 1, M);
  for (size_t left = M; left > R; left--) {
    /* drop the one whose sum of D^2 to the others still in is smallest */
    size_t worst = M;
    double wsum = 0;
    for (size_t a = 0; a < M; a++) {
      if (!in[a]) continue;
      double s = 0;
      for (size_t b = 0; b < M; b++)
        if (in[b]) s += d2[a * M + b];
      if (worst == M || s < wsum) worst = a, wsum = s;
    }
    in[worst] = 0;
  }
  size_t r = 0;
  for (size_t a = 0; a < M; a++)
    if (in[a]) {
      for (size_t q = 0; q < np * k; q++) x[r * np * k + q] = cand[a * np * k + q] / (double)(o->levels - 1);
      r++;
    }
  assert_int_equal(r, R);
  free(cand), free(d2), free(in);
  *R_out = R;
  return x;
}

static void test_morris_values(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.trajectories = 8, o.levels = 6, o.candidates = 30, o.bootstrap = 300, o.confidence = 0.9, o.seed = 11;
  const double lo[MK] = {-1, 0.5, 2}, hi[MK] = {3, 2.5, 10};
  size_t n;
  double *x;
  char msg[256];
  assert_int_equal(sidetrack_sa_sample(&o, MK, lo, hi, &n, &x, msg, sizeof msg), SIDETRACK_OK);
  size_t R, np = MK + 1;
  double *u = morris_reference_sample(&o, MK, &R);
  assert_int_equal(n, R * np);
  /* the sample: the reference trajectories mapped onto the bounds */
  for (size_t p = 0; p < n; p++)
    for (size_t i = 0; i < MK; i++) {
      double v = u[p * MK + i], want = v <= 0 ? lo[i] : v >= 1 ? hi[i] : lo[i] + v * (hi[i] - lo[i]);
      if (x[p * MK + i] != want)
        fail_msg("point %zu factor %zu: %.17g, want %.17g", p, i, x[p * MK + i], want);
    }
  /* every step moves one factor by Delta = P / (2 (P - 1)) of its range */
  double delta = 6.0 / (2.0 * 5.0);
  for (size_t r = 0; r < R; r++) {
    int moved[MK] = {0};
    for (size_t s = 1; s < np; s++) {
      int nm = 0;
      for (size_t i = 0; i < MK; i++) {
        double d = x[(r * np + s) * MK + i] - x[(r * np + s - 1) * MK + i];
        if (d == 0) continue;
        nm++, moved[i]++;
        NEAR(fabs(d), delta * (hi[i] - lo[i]), 1e-12, 0);
      }
      assert_int_equal(nm, 1);
    }
    for (size_t i = 0; i < MK; i++) assert_int_equal(moved[i], 1);
  }
  /* outputs; point 5 (trajectory 1, its second point) fails */
  double *y = malloc(n * MNM * sizeof *y);
  int *ok = malloc(n * sizeof *ok);
  assert_non_null(y);
  assert_non_null(ok);
  for (size_t p = 0; p < n; p++) morris_f(x + p * MK, y + p * MNM), ok[p] = p != 5;
  sidetrack_sa_result res;
  assert_int_equal(sidetrack_sa_analyse(&o, MK, n, x, MNM, y, ok, &res, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(res.evaluations, (long)n);
  assert_int_equal(res.failed_evaluations, 1);
  assert_int_equal(res.used, (long)R - 1);
  /* the elementary effects from their definition, in trajectory order */
  double ee[MNM][MK][64];
  size_t cnt[MNM][MK] = {{0}};
  for (size_t m = 0; m < MNM; m++)
    for (size_t r = 0; r < R; r++)
      for (size_t s = 1; s < np; s++) {
        size_t a = r * np + s - 1, b = a + 1, i = MK;
        for (size_t q = 0; q < MK; q++)
          if (x[b * MK + q] != x[a * MK + q]) i = q;
        if (!ok[a] || !ok[b]) continue;
        double dx = (x[b * MK + i] - x[a * MK + i]) / (hi[i] - lo[i]); /* +-Delta */
        ee[m][i][cnt[m][i]++] = (y[b * MNM + m] - y[a * MNM + m]) / dx;
      }
  /* the bootstrap replayed: one MT19937(seed), metric by metric, factor by
   * factor, B resamples of the effects' |EE| with replacement */
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, o.seed);
  double z = gsl_cdf_ugaussian_Pinv(0.5 + 0.5 * o.confidence), boot[300];
  for (size_t m = 0; m < MNM; m++)
    for (size_t i = 0; i < MK; i++) {
      const sidetrack_sa_index *e = find(&res, m, i);
      size_t c = cnt[m][i];
      assert_int_equal(e->effects, (long)c);
      double mu = mean_of(ee[m][i], c), abs_[64];
      for (size_t j = 0; j < c; j++) abs_[j] = fabs(ee[m][i][j]);
      double scale = mean_of(abs_, c); /* of a zero from rounding */
      NEAR(e->mu, mu, 1e-12, scale);
      NEAR(e->mu_star, mean_of(abs_, c), 1e-12, 1e-12);
      NEAR(e->sigma, sd_of(ee[m][i], c), 1e-12, scale);
      for (int b = 0; b < o.bootstrap; b++) {
        double s = 0;
        for (size_t j = 0; j < c; j++) s += abs_[gsl_rng_uniform_int(rng, c)];
        boot[b] = s / (double)c;
      }
      NEAR(e->mu_star_conf, z * sd_of(boot, (size_t)o.bootstrap), 1e-12, scale);
      assert_int_equal(e->wide, e->mu_star_conf > fabs(e->mu_star));
      assert_true(isnan(e->S1) && isnan(e->ST));
    }
  gsl_rng_free(rng);
  /* each metric's factors ranked by mu* (descending) */
  for (size_t m = 0; m < MNM; m++)
    for (size_t i = 1; i < MK; i++)
      assert_true(res.index[m * MK + i - 1].mu_star >= res.index[m * MK + i].mu_star);
  sidetrack_sa_result_free(&res);
  free(x), free(u), free(y), free(ok);
}

/* ================================================================ Sobol' */

#define SK 3
#define SNM 2

static void sobol_f(const double *x, double *y) {
  y[0] = x[0] + 2 * x[1] * x[1] + x[0] * x[2];
  y[1] = sin(x[1]) + 0.5 * x[2];
}

static void sobol_ref(size_t N, size_t m, size_t i, const double *y, const size_t *idx, size_t n, double *S1,
                      double *ST) {
  double mean = 0, var = 0, v1 = 0, vt = 0;
  for (size_t t = 0; t < n; t++) mean += y[idx[t] * SNM + m] + y[(N + idx[t]) * SNM + m];
  mean /= (double)(2 * n);
  for (size_t t = 0; t < n; t++) {
    double a = y[idx[t] * SNM + m] - mean, b = y[(N + idx[t]) * SNM + m] - mean,
           ab = y[((2 + i) * N + idx[t]) * SNM + m] - mean;
    var += a * a + b * b; /* V over f_A and f_B together */
    v1 += b * (ab - a);
    vt += (a - ab) * (a - ab);
  }
  var /= (double)(2 * n);
  *S1 = v1 / (double)n / var;
  *ST = vt / (2.0 * (double)n) / var;
}

static void test_sobol_values(void **state) {
  (void)state;
  sidetrack_sa_options o;
  sidetrack_sa_options_preset(&o, "default");
  o.method = SIDETRACK_SOBOL, o.samples = 64, o.bootstrap = 200, o.confidence = 0.8, o.seed = 5;
  const double lo[SK] = {0, -1, 1}, hi[SK] = {1, 2, 4};
  size_t n, N = 64;
  double *x;
  char msg[256];
  assert_int_equal(sidetrack_sa_sample(&o, SK, lo, hi, &n, &x, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(n, N * (SK + 2));
  /* A = first k coordinates, B = last k of points 1..N of the 2k-dim
   * sequence; AB_i = A with column i from B */
  gsl_qrng *q = gsl_qrng_alloc(gsl_qrng_sobol, 2 * SK);
  double pt[2 * SK];
  gsl_qrng_get(q, pt);
  for (size_t j = 0; j < N; j++) {
    gsl_qrng_get(q, pt);
    for (size_t blk = 0; blk < SK + 2; blk++)
      for (size_t i = 0; i < SK; i++) {
        double v = blk == 0 ? pt[i] : blk == 1 ? pt[SK + i] : (i == blk - 2 ? pt[SK + i] : pt[i]);
        double want = v <= 0 ? lo[i] : v >= 1 ? hi[i] : lo[i] + v * (hi[i] - lo[i]);
        if (x[(blk * N + j) * SK + i] != want)
          fail_msg("block %zu point %zu factor %zu: %.17g, want %.17g", blk, j, i, x[(blk * N + j) * SK + i],
                   want);
      }
  }
  gsl_qrng_free(q);
  double *y = malloc(n * SNM * sizeof *y);
  int *ok = malloc(n * sizeof *ok);
  assert_non_null(y);
  assert_non_null(ok);
  /* base point 3 loses its AB_1 evaluation, base point 10 its B */
  for (size_t p = 0; p < n; p++) sobol_f(x + p * SK, y + p * SNM), ok[p] = p != 3 * N + 3 && p != N + 10;
  sidetrack_sa_result res;
  assert_int_equal(sidetrack_sa_analyse(&o, SK, n, x, SNM, y, ok, &res, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(res.failed_evaluations, 2);
  size_t idx[64], nu = 0, ridx[64];
  for (size_t j = 0; j < N; j++)
    if (j != 3 && j != 10) idx[nu++] = j;
  assert_int_equal(res.used, (long)nu);
  gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, o.seed);
  double z = gsl_cdf_ugaussian_Pinv(0.5 + 0.5 * o.confidence), b1[200], bt[200];
  for (size_t m = 0; m < SNM; m++)
    for (size_t i = 0; i < SK; i++) {
      const sidetrack_sa_index *e = find(&res, m, i);
      assert_int_equal(e->effects, (long)nu);
      double S1, ST;
      sobol_ref(N, m, i, y, idx, nu, &S1, &ST);
      NEAR(e->S1, S1, 1e-12, 1e-12);
      NEAR(e->ST, ST, 1e-12, 1e-12);
      for (int b = 0; b < o.bootstrap; b++) {
        for (size_t t = 0; t < nu; t++) ridx[t] = idx[gsl_rng_uniform_int(rng, nu)];
        sobol_ref(N, m, i, y, ridx, nu, &b1[b], &bt[b]);
      }
      NEAR(e->S1_conf, z * sd_of(b1, (size_t)o.bootstrap), 1e-10, 1e-12);
      NEAR(e->ST_conf, z * sd_of(bt, (size_t)o.bootstrap), 1e-10, 1e-12);
      assert_true(isnan(e->mu) && isnan(e->mu_star) && isnan(e->sigma));
    }
  gsl_rng_free(rng);
  for (size_t m = 0; m < SNM; m++)
    for (size_t i = 1; i < SK; i++) assert_true(res.index[m * SK + i - 1].ST >= res.index[m * SK + i].ST);
  /* the second metric does not depend on x0: S1 = ST = 0 exactly */
  assert_true(find(&res, 1, 0)->S1 == 0 && find(&res, 1, 0)->ST == 0);
  sidetrack_sa_result_free(&res);
  free(x), free(y), free(ok);
}

/* ========================================================== uq sampling */

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

/* c_t uniform(50, 150), c_b normal(5000, 800) truncated to [0, 10000] (a
 * damping cannot be negative), tau triangular(0.5, 1, 3) */
#define THREE_KEYS                                                          \
  "[uncertain]\n"                                                           \
  "damping.torsional = uniform(50 N*m*s/rad, 150 N*m*s/rad)\n"              \
  "damping.lateral = normal(5000 N*s/m, 800 N*s/m, 0 N*s/m, 10000 N*s/m)\n" \
  "bit.decay = triangular(0.5 s/rad, 1 s/rad, 3 s/rad)\n"

static double open_unit(double u) {
  const double eps = 0x1.0p-53;
  return u < eps ? eps : u > 1 - eps ? 1 - eps : u;
}

static double inv_cdf(size_t k, double q) {
  if (k == 0) return 50 + q * 100;
  if (k == 1) { /* the truncated normal: the quantile of the mass between 0 and 10000 */
    double flo = gsl_cdf_ugaussian_P((0 - 5000) / 800.0), fhi = gsl_cdf_ugaussian_P((10000 - 5000) / 800.0);
    return 5000 + 800 * gsl_cdf_ugaussian_Pinv(flo + q * (fhi - flo));
  }
  double a = 0.5, m = 1, c = 3; /* the triangular CDF inverted */
  return q < (m - a) / (c - a) ? a + sqrt(q * (c - a) * (m - a)) : c - sqrt((1 - q) * (c - a) * (c - m));
}

static void reference_draw(sidetrack_sampling how, size_t n, unsigned long seed, double *out) {
  const size_t nu = 3;
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, seed);
  if (how == SIDETRACK_SAMPLING_SOBOL) {
    double shift[3], p[3];
    for (size_t k = 0; k < nu; k++) shift[k] = gsl_rng_uniform(r);
    gsl_qrng *q = gsl_qrng_alloc(gsl_qrng_sobol, (unsigned)nu);
    for (size_t i = 0; i < n; i++) {
      gsl_qrng_get(q, p);
      for (size_t k = 0; k < nu; k++) out[i * nu + k] = open_unit(fmod(p[k] + shift[k], 1.0));
    }
    gsl_qrng_free(q);
  } else if (how == SIDETRACK_SAMPLING_LHS) {
    size_t *perm = malloc(n * sizeof *perm);
    assert_non_null(perm);
    for (size_t k = 0; k < nu; k++) { /* key by key: shuffle the strata, then a point in each */
      for (size_t i = 0; i < n; i++) perm[i] = i;
      gsl_ran_shuffle(r, perm, n, sizeof *perm);
      for (size_t i = 0; i < n; i++)
        out[i * nu + k] = open_unit(((double)perm[i] + gsl_rng_uniform_pos(r)) / (double)n);
    }
    free(perm);
  } else {
    for (size_t i = 0; i < n * nu; i++) out[i] = gsl_rng_uniform_pos(r);
  }
  gsl_rng_free(r);
  for (size_t i = 0; i < n; i++)
    for (size_t k = 0; k < nu; k++) out[i * nu + k] = inv_cdf(k, out[i * nu + k]);
}

static void test_uq_sample_sets(void **state) {
  (void)state;
  sidetrack_problem pb = tmp_problem("sets", THREE_KEYS, SIDETRACK_OK);
  const sidetrack_sampling how[3] = {SIDETRACK_SAMPLING_SOBOL, SIDETRACK_SAMPLING_LHS,
                                     SIDETRACK_SAMPLING_RANDOM};
  char msg[256];
  for (int h = 0; h < 3; h++)
    for (unsigned long seed = 1; seed <= 3; seed += 2) {
      sidetrack_uq_options o = *sidetrack_problem_uq_options(pb);
      o.sampling = how[h], o.samples = 37, o.seed = seed;
      double got[37 * 3], want[37 * 3];
      assert_int_equal(sidetrack_uq_samples(pb, &o, got, msg, sizeof msg), SIDETRACK_OK);
      reference_draw(how[h], 37, seed, want);
      for (size_t i = 0; i < 37 * 3; i++)
        if (!(fabs(got[i] - want[i]) <= 1e-13 * fabs(want[i])))
          fail_msg("sampling %d seed %lu: sample %zu key %zu = %.17g, want %.17g", h, seed, i / 3, i % 3,
                   got[i], want[i]);
    }
  /* an LHS's strata are permuted independently per key: the keys' stratum
   * orders differ (ordered strata would pair stratum j with stratum j) */
  sidetrack_uq_options o = *sidetrack_problem_uq_options(pb);
  o.sampling = SIDETRACK_SAMPLING_LHS, o.samples = 40, o.seed = 9;
  double s[40 * 3];
  assert_int_equal(sidetrack_uq_samples(pb, &o, s, msg, sizeof msg), SIDETRACK_OK);
  int same = 0, increasing = 1;
  for (size_t i = 0; i < 40; i++) {
    int j0 = (int)floor((s[3 * i] - 50) / 100 * 40),
        j2 = (int)floor(gsl_cdf_ugaussian_P((s[3 * i + 1] - 5000) / 800) * 40);
    same += j0 == j2;
    if (i > 0 && !(s[3 * i] > s[3 * (i - 1)])) increasing = 0;
  }
  assert_true(same < 10);
  assert_false(increasing);
  sidetrack_problem_destroy(pb);
}

/* ======================================================= uq statistics */

typedef struct {
  int fail_nominal;  /* the nominal model (c_t exactly 100) fails */
  double fail_above; /* samples with c_t above this fail */
} uq_script;

static sidetrack_status uq_model(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                 char *reason, size_t n) {
  const uq_script *sc = ud;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  if ((sc->fail_nominal && p->c_t == 100) || p->c_t > sc->fail_above) {
    snprintf(reason, n, "scripted failure at c_t = %g", p->c_t);
    return SIDETRACK_ESOLVER;
  }
  m[sidetrack_metric_index("overcut_mm")] = p->c_t / 10 + p->c_b / 1000;
  m[sidetrack_metric_index("clearance_mm")] = p->c_t * p->c_b / 1e4 - 20 * p->tau;
  m[sidetrack_metric_index("stick_slip")] = p->tau;
  return SIDETRACK_OK;
}

static double type7(const double *v, size_t n, double pct) {
  double *s = malloc(n * sizeof *s);
  assert_non_null(s);
  memcpy(s, v, n * sizeof *s);
  for (size_t i = 1; i < n; i++) /* insertion sort: independent of qsort */
    for (size_t j = i; j > 0 && s[j - 1] > s[j]; j--) {
      double t = s[j];
      s[j] = s[j - 1], s[j - 1] = t;
    }
  double h = (double)(n - 1) * pct / 100;
  size_t lo = (size_t)floor(h);
  double out = lo + 1 < n ? s[lo] + (h - (double)lo) * (s[lo + 1] - s[lo]) : s[n - 1];
  free(s);
  return out;
}

/* sidetrack_statistic on short vectors, the extremes at every position and
 * the values in every order: min and max look at each value, the
 * percentiles and std do not depend on the order */
static void test_statistic_every_position(void **state) {
  (void)state;
  static const char *const stats[] = {"mean", "std", "min", "max", "p05", "p10",
                                      "p25",  "p50", "p90", "p95", "p99"};
  double v[7], got;
  for (size_t n = 1; n <= 7; n++)
    for (size_t j = 0; j < n; j++) {
      for (size_t i = 0; i < n; i++) v[i] = 0.25 * (double)((i * 5 + j * 3) % 7);
      v[j] = -100;
      if (n > 1) v[(j + 1) % n] = 100;
      double mn = v[0], mx = v[0];
      for (size_t i = 1; i < n; i++) mn = fmin(mn, v[i]), mx = fmax(mx, v[i]);
      assert_true(mn == -100 && (n == 1 || mx == 100));
      for (size_t k = 0; k < sizeof stats / sizeof stats[0]; k++) {
        assert_int_equal(sidetrack_statistic(v, n, stats[k], &got), SIDETRACK_OK);
        double want = k == 0   ? mean_of(v, n)
                      : k == 1 ? (n > 1 ? sd_of(v, n) : 0.0)
                      : k == 2 ? mn
                      : k == 3 ? mx
                               : type7(v, n, atof(stats[k] + 1));
        NEAR(got, want, 1e-13, 1e-13);
      }
    }
}

static double json_num(json_t *o, const char *path1, const char *path2, const char *path3) {
  json_t *v = json_object_get(o, path1);
  if (v && path2) v = json_object_get(v, path2);
  if (v && path3) v = json_object_get(v, path3);
  if (!v) fail_msg("no %s.%s.%s in the JSON", path1, path2 ? path2 : "", path3 ? path3 : "");
  return json_is_null(v) ? NAN : json_number_value(v);
}

/* run uq at the model design with the script; check every statistic */
static void uq_case(const char *name, uq_script sc, size_t want_failed, int want_nominal_ok) {
  sidetrack_problem pb =
      tmp_problem(name, THREE_KEYS "samples = 24\nsampling = lhs\nseed = 4\n", SIDETRACK_OK);
  sidetrack_uq uq = sidetrack_uq_create(pb);
  assert_non_null(uq);
  assert_int_equal(sidetrack_uq_set_evaluator(uq, uq_model, &sc), SIDETRACK_OK);
  sidetrack_uq_set_jobs(uq, 2);
  sidetrack_uq_result r;
  assert_int_equal(sidetrack_uq_run(uq, NULL, &r), SIDETRACK_OK);
  size_t n = 24, nm = sidetrack_metric_count();
  assert_int_equal(r.nsamples, n);
  assert_int_equal(r.evaluations, (long)n + 1);
  assert_int_equal(r.nominal_ok, want_nominal_ok);
  assert_int_equal(r.failed_samples, (long)want_failed);                                 /* samples only */
  assert_int_equal(r.failed_evaluations, (long)want_failed + (want_nominal_ok ? 0 : 1)); /* every row */
  size_t nf = 0;
  for (size_t i = 0; i < n; i++) nf += r.samples[3 * i] > sc.fail_above;
  assert_int_equal(nf, want_failed);
  /* the problem metrics fail, naming the nominal model or the sample */
  double pm[256];
  char reason[512];
  if (!want_nominal_ok || want_failed) {
    assert_int_equal(sidetrack_uq_problem_metrics(uq, &r, pm, reason, sizeof reason), SIDETRACK_ESOLVER);
    assert_non_null(strstr(reason, want_nominal_ok ? "sample " : "nominal model: scripted failure"));
  }
  char path[600];
  snprintf(path, sizeof path, "%s/%s.json", dir, name);
  char msg[512];
  assert_int_equal(sidetrack_write_uq_json(path, pb, uq, &r, msg, sizeof msg), SIDETRACK_OK);
  json_error_t je;
  json_t *doc = json_load_file(path, 0, &je);
  assert_non_null(doc);
  assert_int_equal(json_integer_value(json_object_get(doc, "failed_samples")), (json_int_t)want_failed);
  assert_int_equal(json_integer_value(json_object_get(doc, "evaluations")), (json_int_t)n + 1);
  assert_int_equal(json_is_null(json_object_get(doc, "nominal")), !want_nominal_ok);
  if (want_nominal_ok) /* the nominal model: c_t = 100, c_b = 5000 */
    NEAR(json_num(doc, "nominal", "overcut_mm", NULL), 100.0 / 10 + 5.0, 1e-14, 0);
  const char *metrics[3] = {"overcut_mm", "clearance_mm", "stick_slip"};
  static const char *const pcts[5] = {"p05", "p10", "p50", "p90", "p95"};
  for (int k = 0; k < 3; k++) {
    size_t mi = (size_t)sidetrack_metric_index(metrics[k]);
    double v[24];
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
      if (r.samples[3 * i] > sc.fail_above) {
        assert_int_equal(r.status[i], SIDETRACK_EVAL_FAILED);
        continue;
      }
      assert_int_equal(r.status[i], SIDETRACK_EVAL_OK);
      double ct = r.samples[3 * i], cb = r.samples[3 * i + 1], tau = r.samples[3 * i + 2];
      v[m] = k == 0 ? ct / 10 + cb / 1000 : k == 1 ? ct * cb / 1e4 - 20 * tau : tau;
      NEAR(r.metrics[i * nm + mi], v[m], 1e-14, 1e-14);
      m++;
    }
    double mean = mean_of(v, m), sd = sd_of(v, m), mn = v[0], mx = v[0], got;
    for (size_t i = 1; i < m; i++) mn = fmin(mn, v[i]), mx = fmax(mx, v[i]);
    assert_int_equal(sidetrack_uq_stat(&r, mi, "mean", &got), SIDETRACK_OK);
    NEAR(got, mean, 1e-13, 0);
    assert_int_equal(sidetrack_uq_stat(&r, mi, "std", &got), SIDETRACK_OK);
    NEAR(got, sd, 1e-12, 0);
    assert_int_equal(sidetrack_uq_stat(&r, mi, "min", &got), SIDETRACK_OK);
    assert_true(got == mn);
    assert_int_equal(sidetrack_uq_stat(&r, mi, "max", &got), SIDETRACK_OK);
    assert_true(got == mx);
    NEAR(json_num(doc, "statistics", metrics[k], "mean"), mean, 1e-13, 0);
    NEAR(json_num(doc, "statistics", metrics[k], "std"), sd, 1e-12, 0);
    assert_true(json_num(doc, "statistics", metrics[k], "min") == mn);
    assert_true(json_num(doc, "statistics", metrics[k], "max") == mx);
    for (int p = 0; p < 5; p++) {
      double want = type7(v, m, atof(pcts[p] + 1));
      assert_int_equal(sidetrack_uq_stat(&r, mi, pcts[p], &got), SIDETRACK_OK);
      NEAR(got, want, 1e-13, 1e-13);
      NEAR(json_num(doc, "statistics", metrics[k], pcts[p]), want, 1e-13, 1e-13);
    }
    /* mean_conf95 = mean -+ t(0.975, m - 1) s / sqrt(m), m the successful samples */
    double half = gsl_cdf_tdist_Pinv(0.975, (double)(m - 1)) * sd / sqrt((double)m);
    json_t *ci =
        json_object_get(json_object_get(json_object_get(doc, "statistics"), metrics[k]), "mean_conf95");
    assert_true(json_is_array(ci) && json_array_size(ci) == 2);
    NEAR(json_number_value(json_array_get(ci, 0)), mean - half, 1e-12, half);
    NEAR(json_number_value(json_array_get(ci, 1)), mean + half, 1e-12, half);
  }
  /* the points: every sample, failed ones with null metrics and the reason */
  json_t *pts = json_object_get(doc, "points");
  assert_int_equal(json_array_size(pts), n);
  for (size_t i = 0; i < n; i++) {
    json_t *pt = json_array_get(pts, i);
    int failed = r.samples[3 * i] > sc.fail_above;
    assert_string_equal(json_string_value(json_object_get(pt, "status")), failed ? "failed" : "ok");
    assert_int_equal(json_is_null(json_object_get(pt, "metrics")), failed);
    assert_true(json_number_value(json_object_get(json_object_get(pt, "parameters"), "damping.lateral")) ==
                r.samples[3 * i + 1]);
    if (failed) assert_non_null(strstr(json_string_value(json_object_get(pt, "reason")), "scripted failure"));
  }
  json_decref(doc);
  sidetrack_uq_destroy(uq);
  sidetrack_problem_destroy(pb);
}

static void test_uq_nominal_fails(void **state) {
  (void)state;
  /* the nominal model fails, every sample succeeds: 0 failed samples */
  uq_case("nominal_fails", (uq_script){1, INFINITY}, 0, 0);
}

static void test_uq_samples_fail(void **state) {
  (void)state;
  /* samples with c_t > 120 fail (LHS over (50, 150): 7 of 24 strata above 120 or so) */
  sidetrack_problem pb =
      tmp_problem("count", THREE_KEYS "samples = 24\nsampling = lhs\nseed = 4\n", SIDETRACK_OK);
  double s[72];
  char msg[256];
  assert_int_equal(sidetrack_uq_samples(pb, sidetrack_problem_uq_options(pb), s, msg, sizeof msg),
                   SIDETRACK_OK);
  size_t nf = 0;
  for (size_t i = 0; i < 24; i++) nf += s[3 * i] > 120;
  assert_true(nf >= 4 && nf <= 10);
  sidetrack_problem_destroy(pb);
  uq_case("samples_fail", (uq_script){0, 120}, nf, 1);
  uq_case("all_ok", (uq_script){0, INFINITY}, 0, 1);
}

/* ========================================================= calibration */

/* Linear in (c_t, c_b) at each job's (W, th):
 *   overcut_mm   = 1 + 0.01 c_t (W / 30 kN) + 1e-4 c_b
 *   clearance_mm = 5 + 2e-3 c_b th / 3 - 0.01 c_t
 *   stick_slip   = 300 + 0.05 c_t + 1e-3 c_b (W / 30 kN) */
static void lin_model(double W, double th, double ct, double cb, double out[3]) {
  out[0] = 1 + 0.01 * ct * (W / 30000) + 1e-4 * cb;
  out[1] = 5 + 2e-3 * cb * th / 3 - 0.01 * ct;
  out[2] = 300 + 0.05 * ct + 1e-3 * cb * (W / 30000);
}

static void lin_grad(double W, double th, int metric, double g[2]) {
  if (metric == 0) g[0] = 0.01 * W / 30000, g[1] = 1e-4;
  if (metric == 1) g[0] = -0.01, g[1] = 2e-3 * th / 3;
  if (metric == 2) g[0] = 0.05, g[1] = 1e-3 * W / 30000;
}

static sidetrack_status cal_model(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                  char *reason, size_t n) {
  (void)ud, (void)reason, (void)n;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  double v[3];
  lin_model(p->W0, p->theta, p->c_t, p->c_b, v);
  m[sidetrack_metric_index("overcut_mm")] = v[0];
  m[sidetrack_metric_index("clearance_mm")] = v[1];
  m[sidetrack_metric_index("stick_slip")] = v[2];
  return SIDETRACK_OK;
}

#define NJOBS 6
static const double cjW[NJOBS] = {20000, 30000, 40000, 25000, 50000, 35000};
static const double cjth[NJOBS] = {2.0, 3.14, 4.0, 5.0, 2.5, 3.5};
/* fixed "noise" so that chi2 > 0; job 3 has no clearance measured */
static double noise(int r, int k) { return ((r * 3 + k) % 5 - 2) * (k == 2 ? 0.4 : 0.02); }
static const double sig[3] = {0.03, 0.05, 0.5};

static void cal_case(int with_sigma) {
  const double ct0 = 140, cb0 = 4200;
  char csv[600], text[8192];
  snprintf(csv, sizeof csv, "%s/lin%d.csv", dir, with_sigma);
  FILE *f = fopen(csv, "w");
  assert_non_null(f);
  fprintf(f, "operation.wob,operation.speed,overcut_mm,clearance_mm,stick_slip%s\n",
          with_sigma ? ",overcut_mm.sigma,clearance_mm.sigma,stick_slip.sigma" : "");
  /* the measurements, in the order calibrate.c lists them (row by row, metric columns in order) */
  double meas[NJOBS * 3], sg[NJOBS * 3], a[NJOBS * 3][2], off[NJOBS * 3];
  int mrow[NJOBS * 3], mmet[NJOBS * 3];
  size_t nmeas = 0;
  for (int r = 0; r < NJOBS; r++) {
    double v[3];
    lin_model(cjW[r], cjth[r], ct0, cb0, v);
    char cells[3][64];
    for (int k = 0; k < 3; k++) {
      if (r == 3 && k == 1) {
        cells[k][0] = '\0';
        continue;
      }
      double mv = v[k] + noise(r, k);
      snprintf(cells[k], sizeof cells[k], "%.17g", mv);
      meas[nmeas] = mv, mrow[nmeas] = r, mmet[nmeas] = k;
      double zero[3], g[2];
      lin_model(cjW[r], cjth[r], 0, 0, zero);
      lin_grad(cjW[r], cjth[r], k, g);
      off[nmeas] = zero[k], a[nmeas][0] = g[0], a[nmeas][1] = g[1];
      sg[nmeas] = sig[k] * (1 + 0.1 * r);
      nmeas++;
    }
    fprintf(f, "%.17g,%.17g,%s,%s,%s", cjW[r], cjth[r], cells[0], cells[1], cells[2]);
    if (with_sigma)
      fprintf(f, ",%.17g,%s,%.17g", sig[0] * (1 + 0.1 * r), r == 3 ? "" : "0.05", sig[2] * (1 + 0.1 * r));
    fprintf(f, "\n");
  }
  fclose(f);
  /* clearance sigma is given as 0.05 whatever the row */
  for (size_t i = 0; i < nmeas; i++) {
    if (with_sigma && mmet[i] == 1) sg[i] = 0.05;
    if (!with_sigma) { /* each metric's RMS of its measured values */
      double ss = 0;
      size_t c = 0;
      for (size_t j = 0; j < nmeas; j++)
        if (mmet[j] == mmet[i]) ss += meas[j] * meas[j], c++;
      sg[i] = sqrt(ss / (double)c);
    }
  }
  snprintf(text, sizeof text,
           "[problem]\nbase = %s\n[calibrate]\ndata = %s\n[parameters]\n"
           "damping.torsional = 50 N*m*s/rad, 300 N*m*s/rad, 100 N*m*s/rad\n"
           "damping.lateral = 1000 N*s/m, 9000 N*s/m, 5000 N*s/m\n",
           paper, csv);
  char ini[600];
  snprintf(ini, sizeof ini, "%s/lin%d.ini", dir, with_sigma);
  write_file(ini, text);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, ini), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  sidetrack_cal cal = NULL;
  char msg[1024];
  assert_int_equal(sidetrack_cal_create(&cal, pb, msg, sizeof msg), SIDETRACK_OK);
  sidetrack_cal_set_evaluator(cal, cal_model, NULL);
  sidetrack_cal_set_jobs(cal, 1);
  sidetrack_cal_result res;
  assert_int_equal(sidetrack_cal_run(cal, &res), SIDETRACK_OK);
  assert_true(res.converged);
  assert_int_equal(res.sigmas_given, with_sigma);
  assert_int_equal(res.nresiduals, nmeas);
  assert_int_equal(res.nparams, 2);
  /* the weighted linear least squares in closed form: A = J / sigma,
   * b = (measured - offset) / sigma, theta = (A^T A)^-1 A^T b */
  double N00 = 0, N01 = 0, N11 = 0, g0 = 0, g1 = 0;
  for (size_t i = 0; i < nmeas; i++) {
    double a0 = a[i][0] / sg[i], a1 = a[i][1] / sg[i], b = (meas[i] - off[i]) / sg[i];
    N00 += a0 * a0, N01 += a0 * a1, N11 += a1 * a1, g0 += a0 * b, g1 += a1 * b;
  }
  double det = N00 * N11 - N01 * N01, I00 = N11 / det, I01 = -N01 / det, I11 = N00 / det;
  double th0 = I00 * g0 + I01 * g1, th1 = I01 * g0 + I11 * g1;
  NEAR(res.params[0].value, th0, 1e-7, 0);
  NEAR(res.params[1].value, th1, 1e-7, 0);
  double chi2 = 0;
  for (size_t i = 0; i < nmeas; i++) {
    double pred = off[i] + a[i][0] * th0 + a[i][1] * th1, rn = (pred - meas[i]) / sg[i];
    chi2 += rn * rn;
    const sidetrack_cal_residual *rr = &res.residuals[i];
    assert_int_equal(rr->row, mrow[i] + 2); /* CSV lines: header on line 1 */
    static const char *const names[3] = {"overcut_mm", "clearance_mm", "stick_slip"};
    assert_string_equal(rr->metric, names[mmet[i]]);
    assert_true(rr->measured == meas[i]);
    NEAR(rr->sigma, sg[i], 1e-14, 0);
    NEAR(rr->predicted, pred, 1e-8, 0);
    NEAR(rr->normalised, rn, 1e-5, 1e-3);
  }
  long dof = (long)nmeas - 2;
  NEAR(res.chi2, chi2, 1e-6, 0);
  assert_int_equal(res.dof, dof);
  NEAR(res.reduced_chi2, chi2 / (double)dof, 1e-6, 0);
  /* covariance s^2 (A^T A)^-1; s^2 = chi2/dof without sigmas */
  double s2 = with_sigma ? 1.0 : chi2 / (double)dof, tq = gsl_cdf_tdist_Pinv(0.975, (double)dof);
  double se[2] = {sqrt(s2 * I00), sqrt(s2 * I11)};
  for (int k = 0; k < 2; k++) {
    const sidetrack_cal_param *p = &res.params[k];
    assert_true(p->identifiable);
    assert_false(p->at_bound);
    NEAR(p->std_error, se[k], 1e-5, 0);
    NEAR(p->ci95[1] - p->ci95[0], 2 * tq * se[k], 1e-5, 0); /* the half-width, not only coverage */
    NEAR(0.5 * (p->ci95[0] + p->ci95[1]), p->value, 1e-12, 0);
  }
  double rho = I01 / sqrt(I00 * I11);
  NEAR(res.correlation[1], rho, 1e-5, 1e-6);
  NEAR(res.correlation[2], rho, 1e-5, 1e-6);
  NEAR(res.correlation[0], 1, 1e-12, 0);
  NEAR(res.correlation[3], 1, 1e-12, 0);
  /* condition number of the column-scaled A^T A: eigenvalues 1 -+ |r| */
  double rr = N01 / sqrt(N00 * N11);
  NEAR(res.condition_number, (1 + fabs(rr)) / (1 - fabs(rr)), 1e-5, 0);
  /* the JSON says the same */
  char path[600];
  snprintf(path, sizeof path, "%s/cal%d.json", dir, with_sigma);
  assert_int_equal(sidetrack_write_cal_json(path, pb, &res, msg, sizeof msg), SIDETRACK_OK);
  json_error_t je;
  json_t *doc = json_load_file(path, 0, &je);
  assert_non_null(doc);
  json_t *p0 = json_array_get(json_object_get(doc, "parameters"), 0);
  assert_true(json_number_value(json_object_get(p0, "std_error")) == res.params[0].std_error);
  assert_true(json_number_value(json_array_get(json_object_get(p0, "ci95"), 1)) == res.params[0].ci95[1]);
  assert_true(json_number_value(json_object_get(doc, "chi2")) == res.chi2);
  assert_string_equal(json_string_value(json_object_get(doc, "sigmas")),
                      with_sigma ? "given" : "rms of the measurements");
  assert_true(json_number_value(json_object_get(json_array_get(json_object_get(doc, "residuals"), 1),
                                                "sigma")) == res.residuals[1].sigma);
  json_decref(doc);
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
}

static void test_calibration_given_sigmas(void **state) {
  (void)state;
  cal_case(1);
}

static void test_calibration_rms_sigmas(void **state) {
  (void)state;
  cal_case(0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_morris_values),
      cmocka_unit_test(test_sobol_values),
      cmocka_unit_test(test_uq_sample_sets),
      cmocka_unit_test(test_statistic_every_position),
      cmocka_unit_test(test_uq_nominal_fails),
      cmocka_unit_test(test_uq_samples_fail),
      cmocka_unit_test(test_calibration_given_sigmas),
      cmocka_unit_test(test_calibration_rms_sigmas),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
