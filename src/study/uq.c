/*
 * uq.c -- uncertainty propagation: [uncertain] distributions, the sample
 * set, statistics of metrics over it, and the uq handle that evaluates a
 * design on the samples through a batch (robust optimisation and `uq`).
 *
 * Sample set. The problem's nu uncertain keys get n points u in (0, 1)^nu,
 * mapped through each key's inverse CDF (GSL's gsl_cdf_*_Pinv; the
 * triangular one in closed form). The points are
 *   sobol:  GSL's Sobol' sequence (gsl_qrng_sobol, at most 40 dimensions),
 *           shifted modulo 1 by one uniform per dimension drawn from
 *           MT19937(seed) (Cranley-Patterson randomisation: the seed
 *           matters, and no point sits on the cube's faces where the normal
 *           quantile is infinite);
 *   lhs:    Latin hypercube: per dimension (in key order) a random
 *           permutation pi of the n strata (gsl_ran_shuffle), then
 *           u_i = (pi_i + U_i)/n, U_i uniform in (0, 1) -- exactly one point
 *           per stratum [j/n, (j+1)/n) in each dimension;
 *   random: independent uniforms, row by row.
 * Everything is drawn from one MT19937 seeded with the seed, so the set is
 * a deterministic function of (sampling, samples, seed) and the problem's
 * distributions: every design of a study is evaluated on the same samples
 * (common random numbers), and a robust objective is a deterministic
 * function of the design that the optimisers handle as any other.
 *
 * Statistics (sidetrack_statistic): mean; std = sample standard deviation
 * (n - 1); min; max; pNN = Hyndman-Fan type 7 (linear interpolation of
 * order statistics, the default of R and NumPy). With Sobol' or LHS points
 * the samples are not independent; the mean's 95 % interval of `uq`
 * (mean +- t(0.975, n-1) s/sqrt(n)) is the i.i.d. formula and thus
 * conservative for them.
 *
 * Evaluation at a design. The uq handle owns a batch whose keys are the
 * problem's design keys followed by its uncertain keys. Row 0 is the
 * nominal model at the design (uncertain keys at their model values), rows
 * 1..n the samples. So sample simulations go through the batch's journal
 * cache (an interrupted robust optimisation resumes), threads and ranks,
 * and `uq` at a design an optimisation visited costs nothing. The problem
 * metrics of a design are the nominal row's base metrics followed by the
 * statistics the problem names; a failed sample fails the design (a
 * statistic over the survivors would be biased towards the easy samples).
 */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_qrng.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define UQ_MAX_SAMPLES 100000L
#define SOBOL_MAX_DIM 40

/* ------------------------------------------------------------- options */

sidetrack_status sidetrack_uq_options_preset(sidetrack_uq_options *o, const char *name) {
  if (!o || !name || strcmp(name, "default") != 0) return SIDETRACK_EINVAL;
  o->samples = 32;
  o->sampling = SIDETRACK_SAMPLING_SOBOL;
  o->seed = 1;
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_uq_options_validate(const sidetrack_uq_options *o, char *msg, size_t msglen) {
  if (!o) return SIDETRACK_EINVAL;
  if (o->samples < 2 || o->samples > UQ_MAX_SAMPLES) {
    st_msg(msg, msglen, "samples: %ld is not in 2..%ld", o->samples, UQ_MAX_SAMPLES);
    return SIDETRACK_EINVAL;
  }
  if (o->sampling != SIDETRACK_SAMPLING_SOBOL && o->sampling != SIDETRACK_SAMPLING_LHS &&
      o->sampling != SIDETRACK_SAMPLING_RANDOM) {
    st_msg(msg, msglen, "sampling: not sobol, lhs or random");
    return SIDETRACK_EINVAL;
  }
  return SIDETRACK_OK;
}

static void trim(const char *s, size_t n, char *buf, size_t bufn) {
  while (n > 0 && (*s == ' ' || *s == '\t')) s++, n--;
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) n--;
  if (n >= bufn) n = bufn - 1;
  memcpy(buf, s, n);
  buf[n] = '\0';
}

static int parse_ulong(const char *text, unsigned long long *out) {
  if (!text[0]) return -1;
  for (const char *p = text; *p; p++)
    if (*p < '0' || *p > '9') return -1;
  errno = 0;
  char *end;
  *out = strtoull(text, &end, 10);
  return errno || *end ? -1 : 0;
}

sidetrack_status st_uq_set_option(sidetrack_uq_options *o, const char *name, const char *value, char *why,
                                  size_t whylen) {
  char v[128];
  trim(value, strlen(value), v, sizeof v);
  unsigned long long n;
  if (strcmp(name, "samples") == 0) {
    if (parse_ulong(v, &n) != 0 || n < 2 || n > (unsigned long long)UQ_MAX_SAMPLES) {
      st_msg(why, whylen, "'%s' is not a whole number in 2..%ld", v, UQ_MAX_SAMPLES);
      return SIDETRACK_EINVAL;
    }
    o->samples = (long)n;
  } else if (strcmp(name, "sampling") == 0) {
    if (strcmp(v, "sobol") == 0)
      o->sampling = SIDETRACK_SAMPLING_SOBOL;
    else if (strcmp(v, "lhs") == 0)
      o->sampling = SIDETRACK_SAMPLING_LHS;
    else if (strcmp(v, "random") == 0)
      o->sampling = SIDETRACK_SAMPLING_RANDOM;
    else {
      st_msg(why, whylen, "'%s' is not sobol, lhs or random", v);
      return SIDETRACK_EINVAL;
    }
  } else if (strcmp(name, "seed") == 0) {
    if (parse_ulong(v, &n) != 0 || n < 1 || n > SIDETRACK_SEED_MAX) {
      st_msg(why, whylen, "'%s' is not a whole number in 1..%lu (the generator, MT19937, uses 32 bits)", v,
             SIDETRACK_SEED_MAX);
      return SIDETRACK_EINVAL;
    }
    o->seed = (unsigned long)n;
  } else {
    st_msg(why, whylen, "unknown option");
    return SIDETRACK_EKEY;
  }
  return SIDETRACK_OK;
}

/* -------------------------------------------------------- distributions */

static const struct {
  const char *name;
  sidetrack_dist dist;
  int nargs;
  const char *args;
} dists[] = {
    {"uniform", SIDETRACK_DIST_UNIFORM, 2, "LOWER, UPPER"},
    {"normal", SIDETRACK_DIST_NORMAL, 2, "MEAN, SD [, LO, HI]"},
    {"lognormal", SIDETRACK_DIST_LOGNORMAL, 2, "MEDIAN, LOG_SD [, LO, HI]"},
    {"triangular", SIDETRACK_DIST_TRIANGULAR, 3, "LOWER, MODE, UPPER"},
};
#define NDISTS (sizeof dists / sizeof dists[0])

sidetrack_status st_parse_uncertain(const char *key, const char *value, sidetrack_uncertain_var *u, char *why,
                                    size_t whylen) {
  memset(u, 0, sizeof *u);
  const sidetrack_param_info *info = sidetrack_param_find(key);
  if (!info) {
    st_msg(why, whylen,
           "unknown model key '%s' (an [uncertain] line is KEY = DISTRIBUTION(...), or "
           "samples, sampling, seed)",
           key);
    return SIDETRACK_EKEY;
  }
  if (info->dim == SIDETRACK_DIM_CHOICE || info->choices) {
    st_msg(why, whylen, "not a numeric key, it cannot be uncertain");
    return SIDETRACK_EINVAL;
  }
  char v[512];
  trim(value, strlen(value), v, sizeof v);
  const char *open = strchr(v, '('), *close = strrchr(v, ')');
  if (!open || !close || close < open || close[1] != '\0') {
    st_msg(why, whylen,
           "'%s' is not DISTRIBUTION(ARGS): uniform(LOWER, UPPER), normal(MEAN, SD [, LO, HI]), "
           "lognormal(MEDIAN, LOG_SD [, LO, HI]) or triangular(LOWER, MODE, UPPER)",
           v);
    return SIDETRACK_ESYNTAX;
  }
  char dname[32];
  trim(v, (size_t)(open - v), dname, sizeof dname);
  size_t di = NDISTS;
  for (size_t i = 0; i < NDISTS; i++)
    if (strcmp(dists[i].name, dname) == 0) di = i;
  if (di == NDISTS) {
    st_msg(why, whylen, "unknown distribution '%s' (uniform, normal, lognormal, triangular)", dname);
    return SIDETRACK_EKEY;
  }
  /* the arguments */
  double a[5] = {0, 0, 0, 0, 0};
  /* normal and lognormal take LO, HI after their two: a truncation */
  int truncatable = dists[di].dist == SIDETRACK_DIST_NORMAL || dists[di].dist == SIDETRACK_DIST_LOGNORMAL;
  int maxargs = truncatable ? 4 : dists[di].nargs;
  char args[512];
  trim(open + 1, (size_t)(close - open - 1), args, sizeof args);
  int na = 0;
  const char *p = args;
  for (;;) {
    const char *comma = strchr(p, ',');
    size_t len = comma ? (size_t)(comma - p) : strlen(p);
    char one[256], sub[512] = "";
    trim(p, len, one, sizeof one);
    if (na < maxargs) {
      sidetrack_dim dim =
          dists[di].dist == SIDETRACK_DIST_LOGNORMAL && na == 1 ? SIDETRACK_DIM_NONE : info->dim;
      if (!one[0]) {
        st_msg(why, whylen, "%s(%s): empty argument %d", dname, dists[di].args, na + 1);
        return SIDETRACK_ESYNTAX;
      }
      sidetrack_status st = sidetrack_parse_quantity(one, dim, &a[na], sub, sizeof sub);
      if (st != SIDETRACK_OK) {
        st_msg(why, whylen, "%s(%s): argument %d: %s", dname, dists[di].args, na + 1, sub);
        return st;
      }
    }
    na++;
    if (!comma) break;
    p = comma + 1;
  }
  if (na != dists[di].nargs && !(truncatable && na == 4)) {
    if (truncatable)
      st_msg(why, whylen, "%s(%s) takes 2 arguments, or 4 with the truncation LO, HI; got %d", dname,
             dists[di].args, na);
    else
      st_msg(why, whylen, "%s(%s) takes %d arguments, got %d", dname, dists[di].args, dists[di].nargs, na);
    return SIDETRACK_ESYNTAX;
  }
  int truncated = na == 4;
  if (truncated && !(a[2] < a[3])) {
    st_msg(why, whylen, "%s(%s): the truncation LO %g >= HI %g (SI)", dname, dists[di].args, a[2], a[3]);
    return SIDETRACK_EINVAL;
  }
  switch (dists[di].dist) {
    case SIDETRACK_DIST_UNIFORM:
      if (!(a[0] < a[1])) {
        st_msg(why, whylen, "uniform(LOWER, UPPER): LOWER %g >= UPPER %g (SI)", a[0], a[1]);
        return SIDETRACK_EINVAL;
      }
      break;
    case SIDETRACK_DIST_NORMAL:
      if (!(a[1] > 0)) {
        st_msg(why, whylen, "normal(MEAN, SD): SD %g is not > 0", a[1]);
        return SIDETRACK_EINVAL;
      }
      break;
    case SIDETRACK_DIST_LOGNORMAL:
      if (!(a[0] > 0) || !(a[1] > 0)) {
        st_msg(why, whylen, "lognormal(MEDIAN, LOG_SD): %s %g is not > 0", a[0] > 0 ? "LOG_SD" : "MEDIAN",
               a[0] > 0 ? a[1] : a[0]);
        return SIDETRACK_EINVAL;
      }
      break;
    case SIDETRACK_DIST_TRIANGULAR:
      if (!(a[0] < a[2]) || !(a[1] >= a[0] && a[1] <= a[2])) {
        st_msg(why, whylen,
               "triangular(LOWER, MODE, UPPER): need LOWER < UPPER and LOWER <= MODE <= UPPER (got %g, %g, "
               "%g SI)",
               a[0], a[1], a[2]);
        return SIDETRACK_EINVAL;
      }
      break;
  }
  snprintf(u->key, sizeof u->key, "%s", info->key);
  u->dist = dists[di].dist;
  u->a = a[0], u->b = a[1], u->c = truncated ? 0 : a[2];
  if (truncated) u->truncated = 1, u->lo = a[2], u->hi = a[3];
  if (truncated && !(st_uncertain_cdf(u, u->hi) - st_uncertain_cdf(u, u->lo) > 1e-12)) {
    st_msg(why, whylen, "%s(%s): the truncation [%g, %g] (SI) holds no probability", dname, dists[di].args,
           a[2], a[3]);
    return SIDETRACK_EINVAL;
  }
  return SIDETRACK_OK;
}

/* The untruncated distribution's CDF at x (normal and lognormal). */
static double base_cdf(const sidetrack_uncertain_var *u, double x) {
  if (u->dist == SIDETRACK_DIST_NORMAL) return gsl_cdf_ugaussian_P((x - u->a) / u->b);
  return x > 0 ? gsl_cdf_ugaussian_P(log(x / u->a) / u->b) : 0;
}

double st_uncertain_cdf(const sidetrack_uncertain_var *u, double x) {
  if (u->dist != SIDETRACK_DIST_NORMAL && u->dist != SIDETRACK_DIST_LOGNORMAL) return NAN;
  return base_cdf(u, x);
}

/* A normal or lognormal truncated to [lo, hi]? */
static int is_truncated(const sidetrack_uncertain_var *u) {
  return u->truncated && (u->dist == SIDETRACK_DIST_NORMAL || u->dist == SIDETRACK_DIST_LOGNORMAL);
}

void st_uncertain_support(const sidetrack_uncertain_var *u, double *lo, double *hi) {
  switch (u->dist) {
    case SIDETRACK_DIST_UNIFORM:
      *lo = u->a, *hi = u->b;
      return;
    case SIDETRACK_DIST_TRIANGULAR:
      *lo = u->a, *hi = u->c;
      return;
    case SIDETRACK_DIST_NORMAL:
      *lo = is_truncated(u) ? u->lo : -INFINITY, *hi = is_truncated(u) ? u->hi : INFINITY;
      return;
    case SIDETRACK_DIST_LOGNORMAL:
      *lo = is_truncated(u) && u->lo > 0 ? u->lo : 0, *hi = is_truncated(u) ? u->hi : INFINITY;
      return;
  }
  *lo = *hi = NAN;
}

double sidetrack_uncertain_quantile(const sidetrack_uncertain_var *u, double q) {
  if (!u || !(q > 0 && q < 1)) return NAN;
  if (is_truncated(u)) { /* the quantile of the mass between lo and hi */
    double flo = base_cdf(u, u->lo), fhi = base_cdf(u, u->hi), p = flo + q * (fhi - flo);
    double z = gsl_cdf_ugaussian_Pinv(p);
    double x = u->dist == SIDETRACK_DIST_NORMAL ? u->a + u->b * z : u->a * exp(u->b * z);
    return x < u->lo ? u->lo : x > u->hi ? u->hi : x;
  }
  switch (u->dist) {
    case SIDETRACK_DIST_UNIFORM:
      return u->a + q * (u->b - u->a);
    case SIDETRACK_DIST_NORMAL:
      return u->a + u->b * gsl_cdf_ugaussian_Pinv(q);
    case SIDETRACK_DIST_LOGNORMAL:
      return u->a * exp(u->b * gsl_cdf_ugaussian_Pinv(q));
    case SIDETRACK_DIST_TRIANGULAR: {
      /* F(x) = (x-a)^2/((c-a)(m-a)) below the mode m, 1 - (c-x)^2/((c-a)(c-m)) above */
      double a = u->a, m = u->b, c = u->c, fm = (m - a) / (c - a);
      return q < fm ? a + sqrt(q * (c - a) * (m - a)) : c - sqrt((1 - q) * (c - a) * (c - m));
    }
  }
  return NAN;
}

/* The factor scale of a sensitivity study over [uncertain] keys: t in
 * [0, 1] is the probability the value has below it, except that the
 * unbounded distributions are cut at their 0.1 % and 99.9 % quantiles --
 * the span validate_uncertain (problem.c) proves to be valid model values;
 * a Morris level at t = 0 or 1 would otherwise be infinite. Sampling t
 * uniformly then samples the distribution itself (truncated to 99.8 % of its
 * mass for normal and lognormal), so Sobol' indices decompose the variance
 * the uncertainty causes, and a Morris effect is per this span. */
#define FACTOR_TAIL 0.001
double sidetrack_uncertain_factor(const sidetrack_uncertain_var *u, double t) {
  if (!u || !(t >= 0 && t <= 1)) return NAN;
  switch (u->dist) {
    case SIDETRACK_DIST_UNIFORM:
      return t == 1 ? u->b : u->a + t * (u->b - u->a);
    case SIDETRACK_DIST_TRIANGULAR:
      return t == 0 ? u->a : t == 1 ? u->c : sidetrack_uncertain_quantile(u, t);
    case SIDETRACK_DIST_NORMAL:
    case SIDETRACK_DIST_LOGNORMAL:
      return sidetrack_uncertain_quantile(u, FACTOR_TAIL + (1 - 2 * FACTOR_TAIL) * t);
  }
  return NAN;
}

/* ------------------------------------------------------------ samples */

static double open_unit(double u) {
  const double eps = 0x1.0p-53;
  return u < eps ? eps : u > 1 - eps ? 1 - eps : u;
}

/* The draws for nu distributions (the one implementation). */
static sidetrack_status draw(size_t nu, const sidetrack_uncertain_var *unc, const sidetrack_uq_options *o,
                             double *out, char *msg, size_t msglen) {
  if (!o || !out || nu == 0) {
    st_msg(msg, msglen, "the problem has no [uncertain] keys");
    return SIDETRACK_EINVAL;
  }
  if (sidetrack_uq_options_validate(o, msg, msglen) != SIDETRACK_OK) return SIDETRACK_EINVAL;
  size_t n = (size_t)o->samples;
  gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
  if (!r) return SIDETRACK_ENOMEM;
  gsl_rng_set(r, o->seed);
  sidetrack_status st = SIDETRACK_OK;
  if (o->sampling == SIDETRACK_SAMPLING_SOBOL) {
    if (nu > SOBOL_MAX_DIM) {
      st_msg(msg, msglen, "sobol sampling takes at most %d uncertain keys (use lhs)", SOBOL_MAX_DIM);
      gsl_rng_free(r);
      return SIDETRACK_EINVAL;
    }
    gsl_qrng *q = gsl_qrng_alloc(gsl_qrng_sobol, (unsigned)nu);
    if (!q) {
      gsl_rng_free(r);
      return SIDETRACK_ENOMEM;
    }
    double shift[SOBOL_MAX_DIM], x[SOBOL_MAX_DIM];
    for (size_t k = 0; k < nu; k++) shift[k] = gsl_rng_uniform(r);
    for (size_t i = 0; i < n; i++) {
      gsl_qrng_get(q, x);
      for (size_t k = 0; k < nu; k++) {
        double u = x[k] + shift[k];
        if (u >= 1) u -= 1;
        out[i * nu + k] = open_unit(u);
      }
    }
    gsl_qrng_free(q);
  } else if (o->sampling == SIDETRACK_SAMPLING_LHS) {
    size_t *perm = malloc(n * sizeof *perm);
    if (!perm) st = SIDETRACK_ENOMEM;
    for (size_t k = 0; perm && k < nu; k++) {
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
  if (st != SIDETRACK_OK) return st;
  for (size_t i = 0; i < n; i++)
    for (size_t k = 0; k < nu; k++) out[i * nu + k] = sidetrack_uncertain_quantile(&unc[k], out[i * nu + k]);
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_uq_samples(const sidetrack_problem pb, const sidetrack_uq_options *o, double *out,
                                      char *msg, size_t msglen) {
  size_t nu = sidetrack_problem_nuncertain(pb);
  sidetrack_uncertain_var unc[ST_MAX_UNCERTAIN];
  for (size_t k = 0; k < nu && k < ST_MAX_UNCERTAIN; k++) unc[k] = *sidetrack_problem_uncertain(pb, k);
  return draw(nu, unc, o, out, msg, msglen);
}

/* ---------------------------------------------------------- statistics */

/* "mean" .. "pNN": kind 0 mean, 1 std, 2 min, 3 max, 4 percentile. */
static int stat_kind(const char *stat, double *pct) {
  if (strcmp(stat, "mean") == 0) return 0;
  if (strcmp(stat, "std") == 0) return 1;
  if (strcmp(stat, "min") == 0) return 2;
  if (strcmp(stat, "max") == 0) return 3;
  if (stat[0] == 'p' && stat[1] >= '0' && stat[1] <= '9' &&
      (stat[2] == '\0' || (stat[2] >= '0' && stat[2] <= '9' && stat[3] == '\0'))) {
    int v = atoi(stat + 1);
    if (v >= 1 && v <= 99) {
      *pct = v;
      return 4;
    }
  }
  return -1;
}

sidetrack_status sidetrack_metric_parse(const char *name, int *base, char *msg, size_t msglen) {
  if (!name) return SIDETRACK_EINVAL;
  int bi = sidetrack_metric_index(name);
  if (bi >= 0) {
    if (base) *base = bi;
    return SIDETRACK_OK;
  }
  const char *dot = strrchr(name, '.');
  if (!dot) {
    st_msg(msg, msglen, "unknown metric '%s'", name);
    return SIDETRACK_EKEY;
  }
  char b[SIDETRACK_NAME_MAX];
  size_t bl = (size_t)(dot - name);
  if (bl >= sizeof b) bl = sizeof b - 1;
  memcpy(b, name, bl);
  b[bl] = '\0';
  bi = sidetrack_metric_index(b);
  if (bi < 0) {
    st_msg(msg, msglen, "unknown metric '%s' in the statistic '%s'", b, name);
    return SIDETRACK_EKEY;
  }
  double pct;
  if (stat_kind(dot + 1, &pct) < 0) {
    st_msg(msg, msglen,
           "unknown statistic '%s' of %s (mean, std, min, max, or pNN with NN in 1..99, e.g. p90)", dot + 1,
           b);
    return SIDETRACK_EKEY;
  }
  if (base) *base = bi;
  return SIDETRACK_OK;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

sidetrack_status sidetrack_statistic(const double *v, size_t n, const char *stat, double *out) {
  if (!v || !stat || !out || n == 0) return SIDETRACK_EINVAL;
  double pct = 0;
  int kind = stat_kind(stat, &pct);
  if (kind < 0) return SIDETRACK_EKEY;
  double mean = 0;
  for (size_t i = 0; i < n; i++) mean += v[i];
  mean /= (double)n;
  if (kind == 0) {
    *out = mean;
  } else if (kind == 1) {
    double ss = 0;
    for (size_t i = 0; i < n; i++) ss += (v[i] - mean) * (v[i] - mean);
    *out = n > 1 ? sqrt(ss / (double)(n - 1)) : 0.0;
  } else if (kind == 2 || kind == 3) {
    double m = v[0];
    for (size_t i = 1; i < n; i++) m = kind == 2 ? fmin(m, v[i]) : fmax(m, v[i]);
    *out = m;
  } else {
    double *s = malloc(n * sizeof *s);
    if (!s) return SIDETRACK_ENOMEM;
    memcpy(s, v, n * sizeof *s);
    qsort(s, n, sizeof *s, cmp_double);
    double h = (double)(n - 1) * pct / 100.0, fl = floor(h);
    size_t j = (size_t)fl;
    *out = j + 1 < n ? s[j] + (h - fl) * (s[j + 1] - s[j]) : s[n - 1];
    free(s);
  }
  return SIDETRACK_OK;
}

void st_stat_list_of(const sidetrack_problem pb, st_stat_list *out) {
  memset(out, 0, sizeof *out);
  size_t nb = sidetrack_metric_count(), npm = sidetrack_problem_metric_count(pb);
  for (size_t i = nb; i < npm && out->n < ST_MAX_PMETRICS; i++) {
    const char *name = sidetrack_problem_metric_name(pb, i), *dot = strrchr(name, '.');
    int b = -1;
    if (!dot || sidetrack_metric_parse(name, &b, NULL, 0) != SIDETRACK_OK) continue;
    out->base[out->n] = b;
    snprintf(out->stat[out->n], sizeof out->stat[0], "%s", dot + 1);
    out->n++;
  }
}

sidetrack_status st_stat_list_eval(const st_stat_list *l, size_t ns, const double *sm, size_t nm,
                                   double *out) {
  if (l->n == 0) return SIDETRACK_OK;
  double *v = malloc((ns ? ns : 1) * sizeof *v);
  if (!v) return SIDETRACK_ENOMEM;
  sidetrack_status st = SIDETRACK_OK;
  for (size_t j = 0; j < l->n && st == SIDETRACK_OK; j++) {
    for (size_t i = 0; i < ns; i++) v[i] = sm[i * nm + (size_t)l->base[j]];
    st = sidetrack_statistic(v, ns, l->stat[j], &out[j]);
  }
  free(v);
  return st;
}

/* -------------------------------------------------------- the uq handle */

#define UQ_MAXK 64

struct sidetrack_uq_s {
  size_t nd, nu, nk, nm; /* design keys, uncertain keys, nd + nu, base metrics */
  char keys[UQ_MAXK][SIDETRACK_NAME_MAX];
  double design0[UQ_MAXK]; /* model values of the design keys */
  double nominal[UQ_MAXK]; /* model values of the uncertain keys */
  sidetrack_uncertain_var unc[ST_MAX_UNCERTAIN];
  sidetrack_uq_options o;
  st_stat_list stats; /* the problem's statistic metrics, after the base ones */
  sidetrack_batch batch;
  double *samples; /* n x nu */
  double *rows;    /* (n + 1) x nk */
  double *metrics; /* (n + 1) x nm */
  sidetrack_eval_status *status;
  int have_run;
  pthread_mutex_t lock;
  char err[1024];
};

static sidetrack_status make_samples(sidetrack_uq uq) {
  size_t n = (size_t)uq->o.samples;
  double *s = malloc(n * uq->nu * sizeof *s), *r = malloc((n + 1) * uq->nk * sizeof *r),
         *m = malloc((n + 1) * uq->nm * sizeof *m);
  sidetrack_eval_status *es = malloc((n + 1) * sizeof *es);
  if (!s || !r || !m || !es) {
    free(s), free(r), free(m), free(es);
    return SIDETRACK_ENOMEM;
  }
  sidetrack_status st = draw(uq->nu, uq->unc, &uq->o, s, uq->err, sizeof uq->err);
  if (st != SIDETRACK_OK) {
    free(s), free(r), free(m), free(es);
    return st;
  }
  free(uq->samples), free(uq->rows), free(uq->metrics), free(uq->status);
  uq->samples = s, uq->rows = r, uq->metrics = m, uq->status = es;
  return SIDETRACK_OK;
}

sidetrack_uq sidetrack_uq_create(const sidetrack_problem pb) {
  size_t nd = sidetrack_problem_ndesign(pb), nu = sidetrack_problem_nuncertain(pb);
  if (!pb || nu == 0 || nd + nu > UQ_MAXK) return NULL;
  sidetrack_uq uq = calloc(1, sizeof *uq);
  if (!uq) return NULL;
  uq->nd = nd, uq->nu = nu, uq->nk = nd + nu, uq->nm = sidetrack_metric_count();
  const sidetrack_params *p = sidetrack_problem_params(pb);
  const char *kp[UQ_MAXK];
  for (size_t i = 0; i < nd; i++) {
    snprintf(uq->keys[i], SIDETRACK_NAME_MAX, "%s", sidetrack_problem_design(pb, i)->key);
    sidetrack_params_get(p, uq->keys[i], &uq->design0[i]);
  }
  for (size_t k = 0; k < nu; k++) {
    uq->unc[k] = *sidetrack_problem_uncertain(pb, k);
    snprintf(uq->keys[nd + k], SIDETRACK_NAME_MAX, "%s", uq->unc[k].key);
    sidetrack_params_get(p, uq->unc[k].key, &uq->nominal[k]);
  }
  for (size_t i = 0; i < uq->nk; i++) kp[i] = uq->keys[i];
  uq->o = *sidetrack_problem_uq_options(pb);
  st_stat_list_of(pb, &uq->stats);
  pthread_mutex_init(&uq->lock, NULL);
  uq->batch = sidetrack_batch_create(pb, uq->nk, kp);
  if (!uq->batch || make_samples(uq) != SIDETRACK_OK) {
    sidetrack_uq_destroy(uq);
    return NULL;
  }
  return uq;
}

void sidetrack_uq_destroy(sidetrack_uq uq) {
  if (!uq) return;
  sidetrack_batch_destroy(uq->batch);
  free(uq->samples), free(uq->rows), free(uq->metrics), free(uq->status);
  pthread_mutex_destroy(&uq->lock);
  free(uq);
}

const char *sidetrack_uq_errmsg(const sidetrack_uq uq) { return uq ? uq->err : "no uq handle"; }
const char *sidetrack_uq_digest(const sidetrack_uq uq) { return uq ? sidetrack_batch_digest(uq->batch) : ""; }
size_t sidetrack_uq_nkeys(const sidetrack_uq uq) { return uq ? uq->nk : 0; }
const char *sidetrack_uq_key(const sidetrack_uq uq, size_t i) {
  return uq && i < uq->nk ? uq->keys[i] : NULL;
}
const sidetrack_uq_options *sidetrack_uq_options_of(const sidetrack_uq uq) { return uq ? &uq->o : NULL; }

sidetrack_status sidetrack_uq_set_options(sidetrack_uq uq, const sidetrack_uq_options *o) {
  if (!uq || !o) return SIDETRACK_EINVAL;
  if (sidetrack_uq_options_validate(o, uq->err, sizeof uq->err) != SIDETRACK_OK) return SIDETRACK_EINVAL;
  pthread_mutex_lock(&uq->lock);
  size_t n = (size_t)o->samples;
  double *s = malloc(n * uq->nu * sizeof *s), *r = malloc((n + 1) * uq->nk * sizeof *r),
         *m = malloc((n + 1) * uq->nm * sizeof *m);
  sidetrack_eval_status *es = malloc((n + 1) * sizeof *es);
  sidetrack_status st =
      !s || !r || !m || !es ? SIDETRACK_ENOMEM : draw(uq->nu, uq->unc, o, s, uq->err, sizeof uq->err);
  if (st != SIDETRACK_OK) {
    free(s), free(r), free(m), free(es);
  } else {
    free(uq->samples), free(uq->rows), free(uq->metrics), free(uq->status);
    uq->samples = s, uq->rows = r, uq->metrics = m, uq->status = es;
    uq->o = *o;
    uq->have_run = 0;
  }
  pthread_mutex_unlock(&uq->lock);
  return st;
}

sidetrack_status sidetrack_uq_set_jobs(sidetrack_uq uq, int jobs) {
  if (!uq) return SIDETRACK_EINVAL;
  sidetrack_status st = sidetrack_batch_set_jobs(uq->batch, jobs);
  if (st != SIDETRACK_OK) st_msg(uq->err, sizeof uq->err, "%s", sidetrack_batch_errmsg(uq->batch));
  return st;
}

sidetrack_status sidetrack_uq_set_journal(sidetrack_uq uq, const char *path, int resume) {
  if (!uq) return SIDETRACK_EINVAL;
  sidetrack_status st = sidetrack_batch_set_journal(uq->batch, path, resume);
  if (st != SIDETRACK_OK) st_msg(uq->err, sizeof uq->err, "%s", sidetrack_batch_errmsg(uq->batch));
  return st;
}

sidetrack_status sidetrack_uq_set_journal_seed(sidetrack_uq uq, const char *path) {
  return uq ? sidetrack_batch_set_journal_seed(uq->batch, path) : SIDETRACK_EINVAL;
}

sidetrack_status sidetrack_uq_set_evaluator(sidetrack_uq uq, sidetrack_evaluator_fn fn, void *ud) {
  return uq ? sidetrack_batch_set_evaluator(uq->batch, fn, ud) : SIDETRACK_EINVAL;
}

sidetrack_status sidetrack_uq_set_progress(sidetrack_uq uq, sidetrack_progress_fn fn, void *ud) {
  return uq ? sidetrack_batch_set_progress(uq->batch, fn, ud) : SIDETRACK_EINVAL;
}

sidetrack_status sidetrack_uq_set_ranks(sidetrack_uq uq, int rank, int nranks, sidetrack_allgather_fn gather,
                                        void *ud) {
  if (!uq) return SIDETRACK_EINVAL;
  sidetrack_status st = sidetrack_batch_set_ranks(uq->batch, rank, nranks, gather, ud);
  if (st != SIDETRACK_OK) st_msg(uq->err, sizeof uq->err, "%s", sidetrack_batch_errmsg(uq->batch));
  return st;
}

void sidetrack_uq_stop(sidetrack_uq uq) {
  if (uq) sidetrack_batch_stop(uq->batch);
}

/* Under uq->lock. */
static sidetrack_status run_locked(sidetrack_uq uq, const double *design, sidetrack_uq_result *res) {
  size_t n = (size_t)uq->o.samples, nk = uq->nk, nd = uq->nd, nu = uq->nu;
  for (size_t i = 0; i <= n; i++) {
    double *row = uq->rows + i * nk;
    for (size_t k = 0; k < nd; k++) row[k] = design ? design[k] : uq->design0[k];
    for (size_t k = 0; k < nu; k++) row[nd + k] = i == 0 ? uq->nominal[k] : uq->samples[(i - 1) * nu + k];
  }
  sidetrack_batch_result br;
  uq->err[0] = '\0';
  sidetrack_status st = sidetrack_batch_run(uq->batch, n + 1, uq->rows, uq->metrics, uq->status, &br);
  uq->have_run = 1;
  memset(res, 0, sizeof *res);
  res->nsamples = n, res->nuncertain = nu, res->nmetrics = uq->nm;
  res->samples = uq->samples;
  res->metrics = uq->metrics + uq->nm;
  res->status = uq->status + 1;
  res->nominal = uq->metrics;
  res->nominal_ok = uq->status[0] == SIDETRACK_EVAL_OK;
  res->evaluations = br.evaluations;
  res->failed_evaluations = br.failed_evaluations;
  res->cached_evaluations = br.cached_evaluations;
  res->stopped = br.stopped;
  res->wall_s = br.wall_s;
  for (size_t i = 1; i <= n; i++) res->failed_samples += uq->status[i] != SIDETRACK_EVAL_OK;
  if (st != SIDETRACK_OK) st_msg(uq->err, sizeof uq->err, "%s", sidetrack_batch_errmsg(uq->batch));
  return st;
}

sidetrack_status sidetrack_uq_run(sidetrack_uq uq, const double *design, sidetrack_uq_result *res) {
  if (!uq || !res) return SIDETRACK_EINVAL;
  pthread_mutex_lock(&uq->lock);
  sidetrack_status st = run_locked(uq, design, res);
  pthread_mutex_unlock(&uq->lock);
  return st;
}

sidetrack_status sidetrack_uq_stat(const sidetrack_uq_result *res, size_t k, const char *stat, double *out) {
  if (!res || !out || k >= res->nmetrics) return SIDETRACK_EINVAL;
  double *v = malloc((res->nsamples ? res->nsamples : 1) * sizeof *v);
  if (!v) return SIDETRACK_ENOMEM;
  size_t m = 0;
  for (size_t i = 0; i < res->nsamples; i++)
    if (res->status[i] == SIDETRACK_EVAL_OK) v[m++] = res->metrics[i * res->nmetrics + k];
  sidetrack_status st = m > 0 ? sidetrack_statistic(v, m, stat, out) : SIDETRACK_EDOMAIN;
  if (m == 0) *out = NAN;
  free(v);
  return st;
}

sidetrack_status sidetrack_uq_problem_metrics(const sidetrack_uq uq, const sidetrack_uq_result *res,
                                              double *metrics, char *reason, size_t reasonlen) {
  if (!uq || !res || !metrics) return SIDETRACK_EINVAL;
  size_t total = uq->nm + uq->stats.n;
  for (size_t k = 0; k < total; k++) metrics[k] = NAN;
  if (res->stopped) {
    st_msg(reason, reasonlen, "stopped before every sample was evaluated");
    return SIDETRACK_ESOLVER;
  }
  if (!res->nominal_ok) {
    st_msg(reason, reasonlen, "nominal model: %s", sidetrack_batch_reason(uq->batch, 0));
    return SIDETRACK_ESOLVER;
  }
  for (size_t i = 0; i < res->nsamples; i++)
    if (res->status[i] != SIDETRACK_EVAL_OK) {
      st_msg(reason, reasonlen, "sample %zu of %zu failed: %s", i + 1, res->nsamples,
             sidetrack_batch_reason(uq->batch, i + 1));
      return SIDETRACK_ESOLVER;
    }
  sidetrack_status st = st_stat_list_eval(&uq->stats, res->nsamples, res->metrics, uq->nm, metrics + uq->nm);
  if (st != SIDETRACK_OK) {
    st_msg(reason, reasonlen, "statistics: %s", sidetrack_strerror(st));
    return st;
  }
  memcpy(metrics, res->nominal, uq->nm * sizeof *metrics);
  return SIDETRACK_OK;
}

/* The robust evaluation of optimise.c: the problem metrics at design x. */
sidetrack_status st_uq_eval_design(sidetrack_uq uq, const double *x, double *metrics, int *all_cached,
                                   char *reason, size_t reasonlen) {
  sidetrack_uq_result res;
  pthread_mutex_lock(&uq->lock);
  sidetrack_status st = run_locked(uq, x, &res);
  if (st != SIDETRACK_OK) {
    st_msg(reason, reasonlen, "%s", uq->err);
    size_t total = uq->nm + uq->stats.n;
    for (size_t k = 0; k < total; k++) metrics[k] = NAN;
  } else {
    st = sidetrack_uq_problem_metrics(uq, &res, metrics, reason, reasonlen);
  }
  pthread_mutex_unlock(&uq->lock);
  *all_cached = res.evaluations > 0 && res.cached_evaluations == res.evaluations;
  return st;
}

double st_uq_design_value(const sidetrack_uq uq, size_t k, double fallback) {
  if (!uq || k >= uq->nd) return fallback;
  return uq->have_run ? uq->rows[k] : uq->design0[k];
}

const char *st_uq_reason(const sidetrack_uq uq, size_t i) {
  return uq ? sidetrack_batch_reason(uq->batch, i + 1) : "";
}

/* Open the batch's journal now, without evaluating (optimise.c under MPI
 * ranks: a rank that cannot open its journal must say so before the first
 * run that gathers over the ranks). */
sidetrack_status st_uq_open_journal(sidetrack_uq uq, char *msg, size_t msglen) {
  sidetrack_batch_result br;
  pthread_mutex_lock(&uq->lock);
  sidetrack_status st = sidetrack_batch_run(uq->batch, 0, NULL, NULL, NULL, &br);
  if (st != SIDETRACK_OK) st_msg(msg, msglen, "%s", sidetrack_batch_errmsg(uq->batch));
  pthread_mutex_unlock(&uq->lock);
  return st;
}
