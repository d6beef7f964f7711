/*
 * output_uq.c -- the JSON of `uq` (and of `calibrate`, calibrate.c builds
 * its own document and writes it with st_write_json_doc, output.c).
 *
 * uq: {"problem", "samples", "sampling", "seed", "design": {KEY: SI},
 *      "nominal": {METRIC: value}, "statistics": {METRIC: {"mean", "std",
 *      "min", "max", "p05", "p10", "p50", "p90", "p95", "mean_conf95":
 *      [lo, hi]}}, "failed_samples", "evaluations", "cached_evaluations",
 *      "journal_digest", "points": [{"parameters": {KEY: SI}, "metrics":
 *      {METRIC: value} | null, "status": "ok" | "failed", "reason"}]}
 * Statistics are over the successful samples; mean_conf95 is mean +-
 * t(0.975, n-1) s / sqrt(n) (the i.i.d. interval, conservative for Sobol'
 * and LHS points). Written atomically (temporary file, rename) or to
 * standard output for "-".
 */
#define _POSIX_C_SOURCE 200809L
#include "report.h"

#include <gsl/gsl_cdf.h>
#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A finite number, or null (JSON has no NaN). */
static json_t *num(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static const char *const report_stats[] = {"mean", "std", "min", "max", "p05", "p10", "p50", "p90", "p95"};
#define NREPORT (sizeof report_stats / sizeof report_stats[0])

sidetrack_status sidetrack_write_uq_json(const char *path, const sidetrack_problem pb, const sidetrack_uq uq,
                                         const sidetrack_uq_result *res, char *msg, size_t msglen) {
  if (!path || !*path || !pb || !uq || !res) {
    st_msg(msg, msglen, "write_uq_json: missing argument");
    return SIDETRACK_EINVAL;
  }
  const sidetrack_uq_options *o = sidetrack_uq_options_of(uq);
  size_t nm = res->nmetrics, nd = sidetrack_uq_nkeys(uq) - res->nuncertain;
  json_t *root = json_object(), *design = json_object(), *nominal = json_object(), *stats = json_object(),
         *points = json_array();
  int bad = !root || !design || !nominal || !stats || !points;
  if (!bad) {
    bad |= json_object_set_new(root, "problem", json_string(sidetrack_problem_path(pb))) != 0;
    bad |= st_json_source(root, pb) != 0;
    bad |= json_object_set_new(root, "samples", json_integer((json_int_t)res->nsamples)) != 0;
    bad |= json_object_set_new(root, "sampling", json_string(sidetrack_sampling_name(o->sampling))) != 0;
    bad |= json_object_set_new(root, "seed", json_integer((json_int_t)o->seed)) != 0;
    json_t *unc = json_array();
    for (size_t k = 0; unc && k < res->nuncertain; k++)
      json_array_append_new(unc, json_string(sidetrack_uq_key(uq, nd + k)));
    bad |= json_object_set_new(root, "uncertain", unc) != 0;
  }
  /* the design of the last run (the caller's, or the model values) */
  const sidetrack_params *p = sidetrack_problem_params(pb);
  for (size_t k = 0; !bad && k < nd; k++) {
    double v = NAN;
    sidetrack_params_get(p, sidetrack_uq_key(uq, k), &v);
    bad |= json_object_set_new(design, sidetrack_uq_key(uq, k), num(st_uq_design_value(uq, k, v))) != 0;
  }
  if (!bad) {
    bad |= json_object_set_new(root, "design", design) != 0;
    design = NULL;
    bad |= json_object_set_new(root, "nominal", res->nominal_ok ? nominal : json_null()) != 0;
    if (!res->nominal_ok) json_decref(nominal);
    nominal = NULL;
  }
  for (size_t m = 0; !bad && m < nm; m++) {
    if (res->nominal_ok) {
      json_t *nom = json_object_get(root, "nominal");
      bad |= json_object_set_new(nom, sidetrack_metric_name(m), num(res->nominal[m])) != 0;
    }
    json_t *s = json_object();
    for (size_t k = 0; s && k < NREPORT; k++) {
      double v = NAN;
      sidetrack_uq_stat(res, m, report_stats[k], &v);
      json_object_set_new(s, report_stats[k], num(v));
    }
    double mean = NAN, sd = NAN;
    sidetrack_uq_stat(res, m, "mean", &mean);
    sidetrack_uq_stat(res, m, "std", &sd);
    size_t nok = res->nsamples - (size_t)res->failed_samples;
    double half = nok > 1 ? gsl_cdf_tdist_Pinv(0.975, (double)(nok - 1)) * sd / sqrt((double)nok) : NAN;
    json_t *ci = json_array();
    if (ci) json_array_append_new(ci, num(mean - half)), json_array_append_new(ci, num(mean + half));
    if (s && ci) json_object_set_new(s, "mean_conf95", ci);
    bad |= !s || !ci || json_object_set_new(stats, sidetrack_metric_name(m), s) != 0;
  }
  if (!bad) {
    bad |= json_object_set_new(root, "statistics", stats) != 0;
    stats = NULL;
    bad |= json_object_set_new(root, "failed_samples", json_integer((json_int_t)res->failed_samples)) != 0;
    bad |= json_object_set_new(root, "evaluations", json_integer((json_int_t)res->evaluations)) != 0;
    bad |= json_object_set_new(root, "cached_evaluations",
                               json_integer((json_int_t)res->cached_evaluations)) != 0;
    bad |= json_object_set_new(root, "journal_digest", json_string(sidetrack_uq_digest(uq))) != 0;
  }
  for (size_t i = 0; !bad && i < res->nsamples; i++) {
    json_t *pt = json_object(), *par = json_object(), *met = NULL;
    bad |= !pt || !par || json_array_append_new(points, pt) != 0;
    if (bad) {
      json_decref(par);
      break;
    }
    for (size_t k = 0; k < res->nuncertain; k++)
      json_object_set_new(par, sidetrack_uq_key(uq, nd + k), num(res->samples[i * res->nuncertain + k]));
    json_object_set_new(pt, "parameters", par);
    int ok = res->status[i] == SIDETRACK_EVAL_OK;
    if (ok && (met = json_object()) != NULL)
      for (size_t m = 0; m < nm; m++)
        json_object_set_new(met, sidetrack_metric_name(m), num(res->metrics[i * nm + m]));
    json_object_set_new(pt, "metrics", ok && met ? met : json_null());
    json_object_set_new(pt, "status", json_string(ok ? "ok" : "failed"));
    json_object_set_new(pt, "reason", json_string(ok ? "" : st_uq_reason(uq, i)));
  }
  if (!bad) {
    bad |= json_object_set_new(root, "points", points) != 0;
    points = NULL;
  }
  json_decref(design), json_decref(nominal), json_decref(stats), json_decref(points);
  if (bad) {
    json_decref(root);
    st_msg(msg, msglen, "%s: out of memory building the JSON", path);
    return SIDETRACK_ENOMEM;
  }
  return st_write_json_doc(path, root, msg, msglen);
}

/* ---------------------------------------------------------- calibrate */

/* calibrate: {"problem", "status", "evaluations", "cached_evaluations",
 * "iterations", "starts", "best_start", "parameters": [{"key", "value",
 * "start", "lower", "upper", "std_error", "ci95": [lo, hi], "at_bound",
 * "identifiable"}], "correlation": [[...]], "residuals": [{"row",
 * "metric", "measured", "predicted", "sigma", "normalised"}], "chi2",
 * "dof", "reduced_chi2", "sigmas": "given" | "rms of the measurements",
 * "condition_number", "fd_step", "warnings": [...]}; an unidentifiable
 * parameter's std_error, ci95 and correlations are null. */
sidetrack_status sidetrack_write_cal_json(const char *path, const sidetrack_problem pb,
                                          const sidetrack_cal_result *res, char *msg, size_t msglen) {
  if (!path || !*path || !pb || !res) {
    st_msg(msg, msglen, "write_cal_json: missing argument");
    return SIDETRACK_EINVAL;
  }
  json_t *root = json_object(), *pars = json_array(), *corr = json_array(), *resid = json_array(),
         *warn = json_array();
  if (!root || !pars || !corr || !resid || !warn) {
    json_decref(root), json_decref(pars), json_decref(corr), json_decref(resid), json_decref(warn);
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  json_object_set_new(root, "problem", json_string(sidetrack_problem_path(pb)));
  if (st_json_source(root, pb) != 0) {
    json_decref(root), json_decref(pars), json_decref(corr), json_decref(resid), json_decref(warn);
    st_msg(msg, msglen, "%s: out of memory", path);
    return SIDETRACK_ENOMEM;
  }
  json_object_set_new(root, "status", json_string(res->status ? res->status : ""));
  json_object_set_new(root, "evaluations", json_integer(res->evaluations));
  json_object_set_new(root, "cached_evaluations", json_integer(res->cached_evaluations));
  json_object_set_new(root, "iterations", json_integer(res->iterations));
  json_object_set_new(root, "starts", json_integer(res->starts));
  json_object_set_new(root, "best_start", json_integer(res->best_start));
  for (size_t k = 0; k < res->nparams; k++) {
    const sidetrack_cal_param *p = &res->params[k];
    json_t *o = json_object(), *ci = json_array();
    if (!o || !ci) {
      json_decref(o), json_decref(ci);
      continue;
    }
    json_object_set_new(o, "key", json_string(p->key));
    json_object_set_new(o, "value", num(p->value));
    json_object_set_new(o, "start", num(p->start));
    json_object_set_new(o, "lower", num(p->lower));
    json_object_set_new(o, "upper", num(p->upper));
    json_object_set_new(o, "std_error", num(p->std_error));
    json_array_append_new(ci, num(p->ci95[0]));
    json_array_append_new(ci, num(p->ci95[1]));
    json_object_set_new(o, "ci95", ci);
    json_object_set_new(o, "at_bound", json_boolean(p->at_bound));
    json_object_set_new(o, "identifiable", json_boolean(p->identifiable));
    json_array_append_new(pars, o);
    json_t *row = json_array();
    for (size_t j = 0; row && j < res->nparams; j++)
      json_array_append_new(row, num(res->correlation[k * res->nparams + j]));
    if (row) json_array_append_new(corr, row);
  }
  for (size_t i = 0; i < res->nresiduals; i++) {
    const sidetrack_cal_residual *r = &res->residuals[i];
    json_t *o = json_object();
    if (!o) continue;
    json_object_set_new(o, "row", json_integer(r->row));
    json_object_set_new(o, "metric", json_string(r->metric));
    json_object_set_new(o, "measured", num(r->measured));
    json_object_set_new(o, "predicted", num(r->predicted));
    json_object_set_new(o, "sigma", num(r->sigma));
    json_object_set_new(o, "normalised", num(r->normalised));
    json_array_append_new(resid, o);
  }
  json_object_set_new(root, "parameters", pars);
  json_object_set_new(root, "correlation", corr);
  json_object_set_new(root, "residuals", resid);
  json_object_set_new(root, "chi2", num(res->chi2));
  json_object_set_new(root, "dof", json_integer(res->dof));
  json_object_set_new(root, "reduced_chi2", num(res->reduced_chi2));
  json_object_set_new(root, "sigmas", json_string(res->sigmas_given ? "given" : "rms of the measurements"));
  json_object_set_new(root, "condition_number", num(res->condition_number));
  json_object_set_new(root, "fd_step", num(res->fd_step));
  char w[sizeof res->warnings];
  snprintf(w, sizeof w, "%s", res->warnings);
  for (char *line = strtok(w, "\n"); line; line = strtok(NULL, "\n"))
    json_array_append_new(warn, json_string(line));
  json_object_set_new(root, "warnings", warn);
  return st_write_json_doc(path, root, msg, msglen);
}
