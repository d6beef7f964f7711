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
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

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
static const double README_ERK_CVODE = 4e-7;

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

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(halving), cmocka_unit_test(erk_vs_cvode),
                                     cmocka_unit_test(contact_erk_vs_cvode)};
  return cmocka_run_group_tests(tests, setup, NULL);
}
