/*
 * verify_uq.c -- `verify` of a robust optimum (a problem with [uncertain]).
 *
 * A robust design's metrics are statistics over a fixed sample set, so the
 * checks of verify.c (one re-simulation per setting) do not apply as they
 * are. Instead:
 *   same-samples   the design on the problem's own samples (same sampling,
 *                  count and seed): the nominal base metrics and every
 *                  statistic reproduce exactly (common random numbers make
 *                  the robust objective a deterministic function);
 *   twice-samples  the design on twice the samples (same sampling and seed:
 *                  for sobol and random the first n points are the same
 *                  set plus n more): each statistic's value and how far it
 *                  moved, and each constraint's value and whether it still
 *                  holds. These rows state the sampling error; they always
 *                  pass (a min or max over more samples moves outwards by
 *                  construction, so an active bound on it would fail every
 *                  time), and the report's note says so.
 * The report's active list names the constraints within 1e-9 (relative) of
 * their bound on the same samples.
 */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static int add(sidetrack_verify_report *rep, size_t *cap, const char *check, double ref, double value,
               double tol, int pass, const char *fmt, ...) ST_PRINTF(8, 9);
static int add(sidetrack_verify_report *rep, size_t *cap, const char *check, double ref, double value,
               double tol, int pass, const char *fmt, ...) {
  if (rep->nchecks == *cap) {
    size_t nc = *cap ? 2 * *cap : 32;
    sidetrack_verify_check *c = realloc(rep->checks, nc * sizeof *c);
    if (!c) return -1;
    rep->checks = c;
    *cap = nc;
  }
  sidetrack_verify_check *c = &rep->checks[rep->nchecks++];
  memset(c, 0, sizeof *c);
  snprintf(c->check, sizeof c->check, "%s", check);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(c->quantity, sizeof c->quantity, fmt, ap);
  va_end(ap);
  c->reference = ref, c->value = value, c->diff = value - ref, c->tolerance = tol;
  c->pass = pass != 0;
  return 0;
}

static int holds(const sidetrack_constraint *c, double v) {
  return c->op == SIDETRACK_LE ? v <= c->bound : v >= c->bound;
}

sidetrack_status st_verify_robust(const sidetrack_problem pb, const double *design, const double *ref_metrics,
                                  sidetrack_evaluator_fn eval, void *eval_ud, sidetrack_verify_report *rep,
                                  char *msg, size_t msglen) {
  size_t npm = sidetrack_problem_metric_count(pb), nb = sidetrack_metric_count();
  sidetrack_uq uq = sidetrack_uq_create(pb);
  double *m1 = calloc(npm, sizeof *m1), *m2 = calloc(npm, sizeof *m2);
  if (!uq || !m1 || !m2) {
    sidetrack_uq_destroy(uq), free(m1), free(m2);
    st_msg(msg, msglen, "verify: cannot create the uncertainty study");
    return SIDETRACK_ENOMEM;
  }
  sidetrack_uq_set_evaluator(uq, eval, eval_ud);
  size_t cap = 0;
  int nomem = 0;
  sidetrack_uq_result res;
  char reason[512] = "";
  sidetrack_status st = sidetrack_uq_run(uq, design, &res);
  if (st == SIDETRACK_OK) st = sidetrack_uq_problem_metrics(uq, &res, m1, reason, sizeof reason);
  if (st != SIDETRACK_OK) {
    st_msg(msg, msglen, "verify: the design on its samples: %s",
           reason[0] ? reason : sidetrack_uq_errmsg(uq));
    sidetrack_uq_destroy(uq), free(m1), free(m2);
    return SIDETRACK_ESOLVER;
  }
  for (size_t k = 0; k < npm && !nomem; k++)
    nomem |= add(rep, &cap, "same-samples", ref_metrics[k], m1[k], 0.0, m1[k] == ref_metrics[k], "%s%s",
                 sidetrack_problem_metric_name(pb, k), k < nb ? " (nominal)" : "") != 0;
  rep->active[0] = '\0';
  for (size_t i = 0; i < sidetrack_problem_nconstraints(pb); i++) {
    const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
    int mi = sidetrack_problem_metric_index(pb, c->metric);
    if (mi < 0) continue;
    if (fabs(m1[mi] - c->bound) <= 1e-9 * fmax(fabs(c->bound), 1.0)) {
      size_t used = strlen(rep->active);
      snprintf(rep->active + used, sizeof rep->active - used, "%s%s", used ? ", " : "", c->metric);
    }
  }
  /* twice the samples */
  sidetrack_uq_options o = *sidetrack_uq_options_of(uq);
  o.samples *= 2;
  st = sidetrack_uq_set_options(uq, &o);
  if (st == SIDETRACK_OK) st = sidetrack_uq_run(uq, design, &res);
  if (st == SIDETRACK_OK) st = sidetrack_uq_problem_metrics(uq, &res, m2, reason, sizeof reason);
  if (st != SIDETRACK_OK) {
    nomem |= add(rep, &cap, "twice-samples", NAN, NAN, 0.0, 0, "%ld samples: %s", o.samples,
                 reason[0] ? reason : sidetrack_uq_errmsg(uq)) != 0;
  } else {
    for (size_t k = nb; k < npm && !nomem; k++)
      nomem |= add(rep, &cap, "twice-samples", m1[k], m2[k], 0.0, 1, "%s (%ld samples, stated)",
                   sidetrack_problem_metric_name(pb, k), o.samples) != 0;
    for (size_t i = 0; i < sidetrack_problem_nconstraints(pb) && !nomem; i++) {
      const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
      int mi = sidetrack_problem_metric_index(pb, c->metric);
      if (mi < 0) continue;
      nomem |= add(rep, &cap, "twice-samples", c->bound, m2[mi], 0.0, 1, "%s %s %g %s with %ld samples",
                   c->metric, c->op == SIDETRACK_LE ? "<=" : ">=", c->bound,
                   holds(c, m2[mi]) ? "holds" : "does NOT hold", o.samples) != 0;
    }
  }
  sidetrack_uq_destroy(uq), free(m1), free(m2);
  if (nomem) {
    sidetrack_verify_report_free(rep);
    st_msg(msg, msglen, "verify: out of memory");
    return SIDETRACK_ENOMEM;
  }
  rep->verified = 1;
  for (size_t i = 0; i < rep->nchecks; i++) rep->verified &= rep->checks[i].pass;
  rep->tolerance = 0.0;
  return SIDETRACK_OK;
}
