/*
 * evaluate.c -- one evaluation of a parameter set, the step every study
 * shares (optimise.c, batch.c, verify_uq.c): the plugged-in evaluator or
 * the full simulation, and the rule that a metric that is not finite is a
 * failure.
 */
#include "study.h"

#include <math.h>

static sidetrack_status sim_evaluator(void *ud, const sidetrack_params *p, double *metrics, long *steps,
                                      long *rhs, char *reason, size_t n) {
  sidetrack_sim sim = ud;
  sidetrack_result r;
  sidetrack_status st = sidetrack_sim_run(sim, p, &r);
  *steps = *rhs = 0;
  for (int s = 0; s < SIDETRACK_NSTAGES; s++) {
    *steps += r.stage[s].steps;
    *rhs += r.stage[s].rhs_evals;
  }
  if (st != SIDETRACK_OK) {
    st_msg(reason, n, "%s", sidetrack_sim_errmsg(sim));
    return st;
  }
  sidetrack_metrics_vector(&r, metrics);
  return SIDETRACK_OK;
}

/* One evaluation of validated parameters (study.h): the plugged-in
 * evaluator, or the full simulation on sim; a metric that is not finite
 * is a failure (ENONFINITE) with the metric named. */
sidetrack_status st_evaluate(sidetrack_evaluator_fn fn, void *ud_or_sim, const sidetrack_params *p,
                             double *metrics, long *steps, long *rhs, char *reason, size_t n) {
  sidetrack_status st = fn ? fn(ud_or_sim, p, metrics, steps, rhs, reason, n)
                           : sim_evaluator(ud_or_sim, p, metrics, steps, rhs, reason, n);
  size_t nm = sidetrack_metric_count();
  for (size_t k = 0; st == SIDETRACK_OK && k < nm; k++)
    if (!isfinite(metrics[k])) {
      st = SIDETRACK_ENONFINITE;
      st_msg(reason, n, "metric %s is not finite", sidetrack_metric_name(k));
    }
  return st;
}
