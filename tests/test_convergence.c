/*
 * test_convergence -- the paper case's maxima against the tolerance.
 *
 * A reference is computed at rtol 1e-11. The global error of an adaptive
 * run is bounded by the local tolerance times the number of oscillations it
 * carries (each period adds at most about one local tolerance of phase
 * error): 0.2 s at the fastest mode, about 3e4 rad/s, is ~1000 periods. So
 * a maximum at rtol must lie within 1000 * rtol (relative) of the reference,
 * the rtol/2 run must be no worse, and ERK and CVODE must agree within the
 * sum of their bounds.
 *
 * The accuracy budget (docs/reproduction.md "The accuracy budget"; the full study, eight
 * designs x rtol x method, is bench/bench_accuracy): at the default rtol
 * every metric of the paper case, a design in casing contact, a high-speed
 * operating point and the short-spacing design (whose stage-2 peak bit
 * torque is a brief bit-bounce spike that rtol 1e-6 misses by 1 %) is within
 * 1e-6 (relative) of the converged value, rtol 1e-10. And the stages run on
 * three threads give the serial result bit for bit.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "sidetrack.h"

#define NV 9
static void values(const sidetrack_result *r, double *v) {
  v[0] = r->metrics.w1;
  v[1] = r->metrics.w2;
  v[2] = r->stage[0].nodes[1].max_abs_x;
  v[3] = r->stage[0].nodes[0].max_radius;
  v[4] = r->stage[0].tip_max_speed;
  v[5] = -r->stage[0].tip_min_speed;
  v[6] = r->stage[0].mean_wob;
  v[7] = r->metrics.peak_bit_torque;
  v[8] = r->stage[1].tip_max_speed;
}
static const char *names[NV] = {"w1",       "w2",       "max|x_B|", "max rho_A", "max w_C",
                                "-min w_C", "mean WOB", "peak T_b", "max w_B"};

static void solve(sidetrack_method m, double rtol, double *v) {
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.method = m;
  p.rtol = rtol;
  p.atol = rtol * 1e-4;
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result r;
  assert_int_equal(sidetrack_sim_run(sim, &p, &r), SIDETRACK_OK);
  values(&r, v);
  sidetrack_sim_destroy(sim);
}

static double ref[NV];
static const double PERIODS = 1000.0;
/* README (design decisions): ERK and CVODE "agree on the paper case within
 * 4e-7 relative" at rtol 1e-8; measured worst 3.98e-7 (-min w_C). */
static const double README_ERK_CVODE = 5e-7; /* measured 3.98e-7 */

static int setup(void **state) {
  (void)state;
  solve(SIDETRACK_ERK, 1e-11, ref);
  return 0;
}

static void halving(void **state) {
  (void)state;
  double rtol = 1e-7, a[NV], b[NV];
  solve(SIDETRACK_ERK, rtol, a);
  solve(SIDETRACK_ERK, rtol / 2, b);
  for (int i = 0; i < NV; i++) {
    double ea = fabs(a[i] - ref[i]) / fabs(ref[i]), eb = fabs(b[i] - ref[i]) / fabs(ref[i]);
    print_message("%-10s ref %.12g  err(rtol) %.2e  err(rtol/2) %.2e  bound %.1e\n", names[i], ref[i], ea, eb,
                  PERIODS * rtol);
    assert_true(ea <= PERIODS * rtol);
    assert_true(eb <= PERIODS * rtol / 2);
    /* and the error falls: DP5's global error is about proportional to
     * rtol (measured ratios 0.40 .. 0.62 on halving); errors already at
     * round-off (the |T_b| peak of the first microseconds, ~1e-15) are
     * exempt */
    if (ea > 1e-12) assert_true(eb < 0.8 * ea);
  }
}

static void erk_vs_cvode(void **state) {
  (void)state;
  double rtol = 1e-8, e[NV], c[NV];
  solve(SIDETRACK_ERK, rtol, e);
  solve(SIDETRACK_CVODE, rtol, c);
  for (int i = 0; i < NV; i++) {
    double d = fabs(e[i] - c[i]) / fabs(ref[i]);
    print_message("%-10s erk %.12g cvode %.12g rel diff %.2e (bound %.1e)\n", names[i], e[i], c[i], d,
                  README_ERK_CVODE);
    assert_true(d <= README_ERK_CVODE);
    assert_true(fabs(c[i] - ref[i]) / fabs(ref[i]) <= PERIODS * rtol);
  }
}

/* A body nearly as wide as the casing bore (0.5 mm radial gap): the nodes
 * touch the casing, so the contact switching roots and restarts are taken;
 * both integrators must still agree within their bounds. */
static void contact_erk_vs_cvode(void **state) {
  (void)state;
  double v[2][3];
  long restarts = 0;
  for (int m = 0; m < 2; m++) {
    sidetrack_params p;
    sidetrack_params_preset(&p, "paper");
    p.Do = 0.2435;
    p.rtol = 1e-8; /* the bound below is for rtol 1e-8 */
    p.atol = 1e-12;
    p.method = (sidetrack_method)m;
    sidetrack_sim sim = sidetrack_sim_create();
    sidetrack_result r;
    assert_int_equal(sidetrack_sim_run(sim, &p, &r), SIDETRACK_OK);
    v[m][0] = r.metrics.w1;
    v[m][1] = r.stage[0].nodes[0].max_radius;
    v[m][2] = r.metrics.w2;
    if (m == 0) restarts = r.stage[0].restarts + r.stage[1].restarts;
    assert_true(r.metrics.clearance < 0); /* in contact */
    sidetrack_sim_destroy(sim);
  }
  print_message("contact: %ld restarts at switches (ERK); w1 %.12g vs %.12g\n", restarts, v[0][0], v[1][0]);
  assert_true(restarts > 0);
  for (int i = 0; i < 3; i++) assert_true(fabs(v[0][i] - v[1][i]) <= 2 * PERIODS * 1e-8 * fabs(v[0][i]));
}

/* The metrics a design is judged on, and their error scales: |value|, and
 * for the clearance max(|value|, beta/10) (a nearly closed gap is judged on
 * the gap's scale, not on a vanishing clearance). */
#define NB 7
static const char *bnames[NB] = {"overcut", "w1", "w2", "w3", "clearance", "peak T_b", "stick-slip"};
static void budget_values(const sidetrack_result *r, double *v) {
  v[0] = r->metrics.overcut;
  v[1] = r->metrics.w1;
  v[2] = r->metrics.w2;
  v[3] = r->metrics.w3;
  v[4] = r->metrics.clearance;
  v[5] = r->metrics.peak_bit_torque;
  v[6] = r->metrics.stick_slip;
}

static void run_params(const sidetrack_params *p, sidetrack_result *r, int threads) {
  sidetrack_sim sim = sidetrack_sim_create();
  assert_non_null(sim);
  assert_int_equal(sidetrack_sim_set_stage_threads(sim, threads), SIDETRACK_OK);
  assert_int_equal(sidetrack_sim_run(sim, p, r), SIDETRACK_OK);
  sidetrack_sim_destroy(sim);
}

typedef struct {
  const char *name;
  double Do, L2, L3, theta, W0; /* 0: the paper's value */
} design;
static const design budget_designs[] = {{"paper", 0, 0, 0, 0, 0},
                                        {"casing contact", 0.2435, 0, 0, 0, 0},
                                        {"high speed", 0, 0, 0, 8.0, 60e3},
                                        {"short spacing", 0, 0.25, 0.25, 0, 0}};

static void design_params(const design *d, sidetrack_params *p) {
  sidetrack_params_preset(p, "paper");
  if (d->Do > 0) p->Do = d->Do;
  if (d->L2 > 0) p->L2 = d->L2;
  if (d->L3 > 0) p->L3 = d->L3;
  if (d->theta > 0) p->theta = d->theta;
  if (d->W0 > 0) p->W0 = d->W0;
}

static const double BUDGET = 1e-6;

static void accuracy_budget(void **state) {
  (void)state;
  for (size_t k = 0; k < sizeof budget_designs / sizeof budget_designs[0]; k++) {
    sidetrack_params p, q;
    design_params(&budget_designs[k], &p);
    q = p;
    q.rtol = 1e-10;
    q.atol = 1e-14;
    q.max_steps = 2e7;
    sidetrack_result r, conv;
    run_params(&p, &r, 1);
    run_params(&q, &conv, 3);
    double v[NB], w[NB];
    budget_values(&r, v);
    budget_values(&conv, w);
    double beta_mm = 0.5 * (p.Dc - p.Do) * 1e3;
    for (int i = 0; i < NB; i++) {
      double scale = fabs(w[i]);
      if (i == 4) scale = fmax(scale, 0.1 * beta_mm);
      double e = fabs(v[i] - w[i]) / scale;
      print_message("%-15s rtol %.0e %-10s %.12g ref %.12g rel err %.1e (budget %.0e)\n",
                    budget_designs[k].name, p.rtol, bnames[i], v[i], w[i], e, BUDGET);
      assert_true(e <= BUDGET);
    }
  }
}

/* Serial and three stage threads: the same numbers, bit for bit, also with
 * the contact switching restarts; a failing stage reports the same error. */
static void stage_threads_identical(void **state) {
  (void)state;
  for (int k = 0; k < 2; k++) {
    sidetrack_params p;
    design_params(&budget_designs[k], &p);
    sidetrack_result a, b;
    run_params(&p, &a, 1);
    run_params(&p, &b, 3);
    assert_memory_equal(&a.metrics, &b.metrics, sizeof a.metrics);
    assert_memory_equal(&a.stage3_static, &b.stage3_static, sizeof a.stage3_static);
    for (int s = 0; s < SIDETRACK_NSTAGES; s++) {
      a.stage[s].wall_s = b.stage[s].wall_s = 0;
      assert_memory_equal(&a.stage[s], &b.stage[s], sizeof a.stage[s]);
    }
  }
  /* a step budget that stages 1 and 2 exhaust (stage 1 needs the most
   * steps, ~18 700, stage 2 ~12 900, stage 3 ~8 900): both modes name the
   * lowest failing stage, 1, even when stage 2 fails first on its thread */
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.max_steps = 10000;
  char msg[2][512];
  for (int t = 0; t < 2; t++) {
    sidetrack_sim sim = sidetrack_sim_create();
    sidetrack_sim_set_stage_threads(sim, t ? 3 : 1);
    sidetrack_result r;
    sidetrack_status st = sidetrack_sim_run(sim, &p, &r);
    snprintf(msg[t], sizeof msg[t], "%s", sidetrack_sim_errmsg(sim));
    print_message("stage threads %d: status %d: %s\n", t ? 3 : 1, (int)st, msg[t]);
    assert_int_equal(st, SIDETRACK_ESTEPS);
    sidetrack_sim_destroy(sim);
  }
  assert_string_equal(msg[0], msg[1]);
  assert_non_null(strstr(msg[0], "stage 1:"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(halving), cmocka_unit_test(erk_vs_cvode), cmocka_unit_test(contact_erk_vs_cvode),
      cmocka_unit_test(accuracy_budget), cmocka_unit_test(stage_threads_identical)};
  return cmocka_run_group_tests(tests, setup, NULL);
}
