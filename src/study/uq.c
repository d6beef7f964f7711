/*
 * uq.c -- uncertainty propagation: the sample set, statistics of metrics
 * over it, and the uq handle that evaluates a design on the samples through
 * a batch (robust optimisation and `uq`). The [uncertain] distributions and
 * their grammar are spec/distribution.c's.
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
#include "study.h"

#include <gsl/gsl_qrng.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define SOBOL_MAX_DIM 40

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
  sidetrack_uncertain_var unc[SIDETRACK_MAX_UNCERTAIN];
  for (size_t k = 0; k < nu && k < SIDETRACK_MAX_UNCERTAIN; k++) unc[k] = *sidetrack_problem_uncertain(pb, k);
  return draw(nu, unc, o, out, msg, msglen);
}

/* ---------------------------------------------------------- statistics */

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

sidetrack_status sidetrack_statistic(const double *v, size_t n, const char *stat, double *out) {
  if (!v || !stat || !out || n == 0) return SIDETRACK_EINVAL;
  double pct = 0;
  int kind = st_stat_kind(stat, &pct);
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
  for (size_t i = nb; i < npm && out->n < SIDETRACK_MAX_METRICS; i++) {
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

struct sidetrack_uq_s {
  size_t nd, nu, nk, nm; /* design keys, uncertain keys, nd + nu, base metrics */
  char keys[SIDETRACK_MAX_KEYS][SIDETRACK_NAME_MAX];
  double design0[SIDETRACK_MAX_KEYS]; /* model values of the design keys */
  double nominal[SIDETRACK_MAX_KEYS]; /* model values of the uncertain keys */
  sidetrack_uncertain_var unc[SIDETRACK_MAX_UNCERTAIN];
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
  if (!pb || nu == 0 || nd + nu > SIDETRACK_MAX_KEYS) return NULL;
  sidetrack_uq uq = calloc(1, sizeof *uq);
  if (!uq) return NULL;
  uq->nd = nd, uq->nu = nu, uq->nk = nd + nu, uq->nm = sidetrack_metric_count();
  const sidetrack_params *p = sidetrack_problem_params(pb);
  const char *kp[SIDETRACK_MAX_KEYS];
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

/* ------------------------------------------------ public read access */

/* Design value k (the design keys are the first nkeys - nuncertain of
 * sidetrack_uq_key) of the last run, before any run the model value; NaN
 * beyond the design keys or for a NULL handle. */
double sidetrack_uq_design_value(const sidetrack_uq uq, size_t k) {
  return uq && k < uq->nd ? st_uq_design_value(uq, k, NAN) : NAN;
}

/* Why sample i of the last run failed ("" when it did not, or out of range). */
const char *sidetrack_uq_reason(const sidetrack_uq uq, size_t i) { return uq ? st_uq_reason(uq, i) : ""; }
