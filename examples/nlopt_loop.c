/*
 * nlopt_loop.c -- the model inside your own NLopt loop.
 *
 * Shows: sidetrack as the function evaluation of someone else's optimiser.
 * NLopt's COBYLA minimises the overcut over tool.L2 and tool.L3 with the
 * clearance to the casing kept at or above a bound, both from one
 * sidetrack_sim_run per design. (`sidetrack optimise` does the same with a
 * journal, restarts and threads; this is the bare loop.)
 *
 * Run:   ./example_nlopt_loop problems/paper.ini 12
 *        (PROBLEM, evaluation budget)
 */
#include <sidetrack.h>

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct {
  sidetrack_params base; /* the problem's values; the design changes L2, L3 */
  sidetrack_sim sim;
  double *metrics; /* sidetrack_metric_count() values of the last design */
  double last[2];  /* the design they belong to */
  int evaluations, failures;
} model;

/* Simulate design x once; objective and constraint share the result. */
static int evaluate(model *md, const double *x) {
  if (md->evaluations > 0 && x[0] == md->last[0] && x[1] == md->last[1]) return 0;
  sidetrack_params p = md->base;
  sidetrack_params_set_si(&p, "tool.L2", x[0]);
  sidetrack_params_set_si(&p, "tool.L3", x[1]);
  sidetrack_result res;
  md->evaluations++;
  md->last[0] = x[0], md->last[1] = x[1];
  if (sidetrack_sim_run(md->sim, &p, &res) != SIDETRACK_OK) {
    md->failures++;
    return -1;
  }
  sidetrack_metrics_vector(&res, md->metrics);
  return 0;
}

static double objective(unsigned n, const double *x, double *grad, void *ud) {
  (void)n, (void)grad; /* COBYLA is derivative-free */
  model *md = ud;
  if (evaluate(md, x) != 0) return HUGE_VAL; /* a failed simulation: as bad as it gets */
  return md->metrics[sidetrack_metric_index("overcut_mm")];
}

/* NLopt constraints are c(x) <= 0: clearance >= 10 mm becomes 10 - clearance <= 0. */
static double clearance_constraint(unsigned n, const double *x, double *grad, void *ud) {
  (void)n, (void)grad;
  model *md = ud;
  if (evaluate(md, x) != 0) return HUGE_VAL;
  return 10.0 - md->metrics[sidetrack_metric_index("clearance_mm")];
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  int budget = argc > 2 ? atoi(argv[2]) : 12;
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate_model(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  model md = {*sidetrack_problem_params(pb), sidetrack_sim_create(), NULL, {0, 0}, 0, 0};
  md.metrics = malloc(sidetrack_metric_count() * sizeof *md.metrics);
  if (!md.sim || !md.metrics) {
    free(md.metrics);
    sidetrack_sim_destroy(md.sim);
    sidetrack_problem_destroy(pb);
    return 1;
  }

  nlopt_opt opt = nlopt_create(NLOPT_LN_COBYLA, 2);
  const double lb[2] = {0.25, 0.25}, ub[2] = {0.45, 0.45}, step[2] = {0.02, 0.02};
  nlopt_set_lower_bounds(opt, lb);
  nlopt_set_upper_bounds(opt, ub);
  nlopt_set_initial_step(opt, step);
  nlopt_set_min_objective(opt, objective, &md);
  nlopt_add_inequality_constraint(opt, clearance_constraint, &md, 1e-6);
  nlopt_set_maxeval(opt, budget);
  nlopt_set_xtol_rel(opt, 1e-4);

  double x[2] = {md.base.L2, md.base.L3}, f = 0;
  printf("start: tool.L2 = %.4f m, tool.L3 = %.4f m\n", x[0], x[1]);
  nlopt_result r = nlopt_optimize(opt, x, &f);
  int failed = r < 0 || !isfinite(f);
  /* re-evaluate the returned design: its metrics, not the last one tried */
  if (!failed) failed = evaluate(&md, x) != 0;
  if (failed) {
    fprintf(stderr, "nlopt: result %d, %d of %d evaluations failed\n", (int)r, md.failures, md.evaluations);
  } else {
    double c = md.metrics[sidetrack_metric_index("clearance_mm")];
    printf("best:  tool.L2 = %.4f m, tool.L3 = %.4f m\n", x[0], x[1]);
    printf("overcut_mm %.6f, clearance_mm %.4f (>= 10: %s)\n", f, c, c >= 10 - 1e-6 ? "yes" : "no");
    printf("nlopt result %d after %d evaluations\n", (int)r, md.evaluations);
  }
  nlopt_destroy(opt);
  free(md.metrics);
  sidetrack_sim_destroy(md.sim);
  sidetrack_problem_destroy(pb);
  return failed ? 1 : 0;
}
