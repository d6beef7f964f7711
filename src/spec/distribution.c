/*
 * distribution.c -- the distributions of [uncertain]: the grammar KEY =
 * DIST(ARGS) in the key's unit syntax, each distribution's inverse CDF
 * (GSL's gsl_cdf_*_Pinv; the triangular one in closed form) and the factor
 * scale of a sensitivity study over uncertain keys. The sample set drawn
 * through these is uq.c's.
 */
#include "spec.h"

#include <gsl/gsl_cdf.h>

#include <math.h>
#include <string.h>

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

const char *sidetrack_dist_name(sidetrack_dist d) {
  for (size_t i = 0; i < NDISTS; i++)
    if (dists[i].dist == d) return dists[i].name;
  return "?";
}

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
  st_trim(value, strlen(value), v, sizeof v);
  const char *open = strchr(v, '('), *close = strrchr(v, ')');
  if (!open || !close || close < open || close[1] != '\0') {
    st_msg(why, whylen,
           "'%s' is not DISTRIBUTION(ARGS): uniform(LOWER, UPPER), normal(MEAN, SD [, LO, HI]), "
           "lognormal(MEDIAN, LOG_SD [, LO, HI]) or triangular(LOWER, MODE, UPPER)",
           v);
    return SIDETRACK_ESYNTAX;
  }
  char dname[32];
  st_trim(v, (size_t)(open - v), dname, sizeof dname);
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
  st_trim(open + 1, (size_t)(close - open - 1), args, sizeof args);
  int na = 0;
  const char *p = args;
  for (;;) {
    const char *comma = strchr(p, ',');
    size_t len = comma ? (size_t)(comma - p) : strlen(p);
    char one[256], sub[512] = "";
    st_trim(p, len, one, sizeof one);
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
