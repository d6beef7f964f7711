/*
 * test_energy -- mechanical energy of the stage models (MODEL 2).
 *
 * With damping, contact, bit, unbalance and whipstock load switched off and
 * the top held still, each stage is a conservative linear system (gravity
 * and the top's fixed twist are constant loads whose potentials are counted),
 * so its total energy must stay constant up to the integration error. Each
 * accepted step makes a local error below rtol in the weighted norm, so the
 * relative energy drift over N steps is bounded by N * rtol (errors adding
 * up with one sign, the worst case). With damping on, energy never rises.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "integrate.h"

static void run(int stage, sidetrack_method m, double rtol, int damped, double *drift, double *rise,
                long *steps) {
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.flags = SIDETRACK_NO_BIT | SIDETRACK_NO_CONTACT | SIDETRACK_NO_UNBALANCE | SIDETRACK_TOP_FIXED |
            SIDETRACK_NO_WHIPSTOCK;
  if (!damped) p.c_a = p.c_b = p.c_t = 0;
  p.duration = 0.05;
  p.rtol = rtol;
  p.atol = 1e-14;
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, &p, stage, NULL, 0), SIDETRACK_OK);
  double y0[ST_MAX_NEQ];
  st_stage_initial_state(&sm, y0);
  /* lateral motion to conserve too: displaced and moving free nodes */
  for (int i = 0; i < sm.nf; i++) {
    y0[st_ix(&sm, i)] = 1e-4 * (i + 1);
    y0[sm.ndof + st_iy(&sm, i)] = -0.05;
  }
  y0[sm.ndof + st_iz(&sm, 0)] = 1e-3;
  SUNContext ctx;
  assert_int_equal(SUNContext_Create(NULL, &ctx), 0);
  st_integ *ig = st_integ_create(ctx, m, sm.neq);
  assert_non_null(ig);
  st_observer ob;
  st_obs_init(&ob, &sm, 1, 1e-5);
  st_run_stats rs;
  char msg[256];
  assert_int_equal(st_integ_run(ig, &sm, y0, &ob, &rs, msg, sizeof msg), SIDETRACK_OK);
  double E0 = st_stage_energy(&sm, 0, y0), dmax = 0, rmax = 0, Eprev = E0;
  for (size_t r = 0; r < ob.nrows; r++) {
    const double *row = ob.rows + r * ob.ncols;
    double E = st_stage_energy(&sm, row[0], row + 1);
    dmax = fmax(dmax, fabs(E - E0) / fabs(E0));
    rmax = fmax(rmax, (E - Eprev) / fabs(E0));
    Eprev = E;
  }
  *drift = dmax;
  *rise = rmax;
  *steps = rs.steps;
  st_obs_free(&ob);
  st_integ_destroy(ig);
  SUNContext_Free(&ctx);
}

static void conserved(void **state) {
  (void)state;
  for (int s = 1; s <= 3; s++)
    for (int m = 0; m < 2; m++) {
      double drift, rise;
      long n;
      double rtol = 1e-9;
      run(s, (sidetrack_method)m, rtol, 0, &drift, &rise, &n);
      print_message("stage %d %s: energy drift %.3e over %ld steps (bound %.3e)\n", s, m ? "cvode" : "erk",
                    drift, n, (double)n * rtol);
      assert_true(drift <= (double)n * rtol);
      /* and it converges: 100 times tighter, clearly smaller drift */
      double drift2;
      long n2;
      run(s, (sidetrack_method)m, rtol / 100, 0, &drift2, &rise, &n2);
      assert_true(drift2 < drift / 10 || drift2 <= (double)n2 * rtol / 100 * 1e-3);
    }
}

static void damped_never_rises(void **state) {
  (void)state;
  for (int s = 1; s <= 3; s++) {
    double drift, rise;
    long n;
    double rtol = 1e-10;
    run(s, SIDETRACK_ERK, rtol, 1, &drift, &rise, &n);
    print_message("stage %d damped: largest rise between samples %.3e, energy lost %.3e\n", s, rise, drift);
    /* a rise may only be integration error, bounded as above */
    assert_true(rise <= (double)n * rtol);
    assert_true(drift > 1e3 * (double)n * rtol); /* damping really dissipates */
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(conserved), cmocka_unit_test(damped_never_rises)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
