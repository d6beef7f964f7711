/*
 * test_energy -- mechanical energy of the stage models (docs/model.md 2).
 *
 * With damping, contact, bit, unbalance and whipstock load switched off and
 * the top held still, each stage is a conservative linear system (gravity
 * and the top's fixed twist are constant loads whose potentials are counted),
 * so its total energy must stay constant up to the integration error. The
 * measured relative drift over 0.05 s is 1.2 .. 6.8 rtol with ERK (DP5) and
 * 110 .. 880 rtol with CVODE (BDF damps the fastest, ~3e4 rad/s, mode
 * numerically); the limits are ten times the worst: 70 rtol and 9000 rtol.
 * With damping on, energy never rises (beyond the same 70 rtol).
 *
 * Power balance with every force on (power_balance): the energy change
 * over a run equals the work of the non-conservative forces, integrated
 * with the solution as extra states of the same ERK integration:
 *   E(T) - E(0) = W(T),  W' = P(t, y) = sum of
 *     damping      - c_b (x'^2 + y'^2) - c_a z'^2 - c_t phi'^2
 *     contact      F_x x' + F_y y' - T_i phi_i' - tanh(z_i'/v_s) mu_r F_n z_i'
 *     unbalance    m_i e phi_i'^2 (cos phi_i x' + sin phi_i y')
 *     bit          - W_b z_tip' - T_b phi_tip'
 *     top drive    - k_a,1 (z_1 - z_top) v0 - k_t,1 (phi_1 - phi_top) theta
 * (E: kinetic + strain relative to the moving top + gravity + whipstock).
 * P is assembled here from docs/model.md 2's list of forces, not from the RHS, so a
 * force the RHS gets wrong (sign, factor, missing term) breaks the balance.
 * Scale: A = integral of |P| dt (a third extra state).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "solve/solve.h"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>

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
  st_integ *ig = st_integ_create(ctx, m, sm.neq, 0);
  assert_non_null(ig);
  st_observer ob;
  st_obs_init(&ob, &sm, 1, 1e-5);
  st_run_stats rs;
  char msg[256];
  assert_int_equal(st_integ_run(ig, &sm, y0, &ob, NULL, &rs, msg, sizeof msg), SIDETRACK_OK);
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
      print_message("stage %d %s: energy drift %.3e = %.1f rtol over %ld steps (bound %.0f rtol)\n", s,
                    m ? "cvode" : "erk", drift, drift / rtol, n, m ? 9000.0 : 70.0);
      assert_true(drift <= (m ? 9000.0 : 70.0) * rtol);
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
    assert_true(rise <= 70.0 * rtol);
    assert_true(drift > 0.5); /* damping really dissipates: measured 0.96 .. 1.0 of E0 */
  }
}

/* ---------------------------------------------------------- power balance */

/* The power of the non-conservative forces and of the top drive (header). */
static double power(const st_stage *sm, double t, const double *y) {
  const sidetrack_params *p = sm->p;
  const int nq = sm->ndof;
  const double *q = y, *v = y + nq;
  double P = 0;
  for (int i = 0; i < sm->nf; i++) {
    double xd = v[st_ix(sm, i)], yd = v[st_iy(sm, i)], zd = v[st_iz(sm, i)];
    double phi = q[st_iphi(sm, i)], phid = v[st_iphi(sm, i)];
    P -= p->c_b * (xd * xd + yd * yd);
    st_contact c;
    st_contact_force(p->k_p, p->c_p, p->mu_r, sm->d.beta, sm->d.r, q[st_ix(sm, i)], q[st_iy(sm, i)], xd, yd,
                     phid, &c);
    P += c.Fx * xd + c.Fy * yd - c.T * phid - tanh(zd / p->v_s) * p->mu_r * c.Fn * zd;
    double fu = sm->m[i] * p->e * phid * phid;
    P += fu * (cos(phi) * xd + sin(phi) * yd);
  }
  for (int k = 0; k < sm->na; k++) {
    double zd = v[st_iz(sm, k)], phid = v[st_iphi(sm, k)];
    P -= p->c_a * zd * zd + p->c_t * phid * phid;
  }
  int tip = sm->na - 1;
  double W, T;
  st_bit_forces(sm, t, q[st_iz(sm, tip)], q[st_iphi(sm, tip)], v[st_iphi(sm, tip)], &W, &T);
  P -= W * v[st_iz(sm, tip)] + T * v[st_iphi(sm, tip)];
  P -= sm->ka[0] * (q[st_iz(sm, 0)] - st_ztop(sm, t)) * sm->d.v0;
  P -= sm->kt[0] * (q[st_iphi(sm, 0)] - st_phitop(sm, t)) * sm->d.omega;
  return P;
}

static int aug_rhs(realtype t, N_Vector yv, N_Vector ydv, void *ud) {
  const st_stage *sm = ud;
  const double *y = N_VGetArrayPointer(yv);
  double *yd = N_VGetArrayPointer(ydv);
  int rc = st_stage_rhs(sm, t, y, yd);
  double P = power(sm, t, y);
  yd[sm->neq] = P;
  yd[sm->neq + 1] = fabs(P);
  return rc;
}

/* Integrates stage s with the work as extra states; returns
 * |E(T) - E(0) - W(T)| / A(T) and the scale A(T). */
static double balance(const sidetrack_params *p, int stage, double rtol, double *A, double *dE) {
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, p, stage, NULL, 0), SIDETRACK_OK);
  assert_true(sm.bit_on && sm.contact_on && sm.unbalance_on);
  SUNContext ctx;
  assert_int_equal(SUNContext_Create(NULL, &ctx), 0);
  N_Vector y = N_VNew_Serial(sm.neq + 2, ctx);
  double *yy = N_VGetArrayPointer(y);
  st_stage_initial_state(&sm, yy);
  yy[sm.neq] = yy[sm.neq + 1] = 0;
  double E0 = st_stage_energy(&sm, 0, yy);
  void *mem = ERKStepCreate(aug_rhs, 0.0, y, ctx);
  assert_non_null(mem);
  ERKStepSetUserData(mem, &sm);
  assert_int_equal(ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5), ARK_SUCCESS);
  ERKStepSStolerances(mem, rtol, 1e-12);
  ERKStepSetMaxNumSteps(mem, 10000000);
  ERKStepSetStopTime(mem, p->duration);
  double t;
  assert_int_equal(ERKStepEvolve(mem, p->duration, y, &t, ARK_NORMAL), ARK_SUCCESS);
  double E1 = st_stage_energy(&sm, t, yy);
  *A = yy[sm.neq + 1];
  *dE = E1 - E0;
  double err = fabs(E1 - E0 - yy[sm.neq]) / *A;
  ERKStepFree(&mem);
  N_VDestroy(y);
  SUNContext_Free(&ctx);
  return err;
}

/* Every force on: the paper case (bit cutting, unbalance, the twisted top
 * drive; no contact) and a body 0.5 mm from the casing (contact on both
 * nodes of stage 1 and node A of stage 2, with its friction torque and axial
 * friction). Measured at rtol 1e-9: 0.7 .. 8 rtol of A (A = 4e5 .. 7e5 J,
 * most of it the 10 deg twist dissipated); 100x tighter, the error falls
 * more than tenfold. The limit is 80 rtol A, ten times the worst. */
static void power_balance(void **state) {
  (void)state;
  for (int c = 0; c < 2; c++) {
    sidetrack_params p;
    sidetrack_params_preset(&p, "paper");
    p.duration = 0.05;
    if (c) p.Do = 0.2435;
    for (int s = 1; s <= 3; s++) {
      if (c && s == 3) continue; /* no free node: the same as the paper case */
      double A, dE, A2, dE2;
      double rtol = 1e-9;
      double e1 = balance(&p, s, rtol, &A, &dE);
      double e2 = balance(&p, s, rtol / 100, &A2, &dE2);
      print_message(
          "%s stage %d: dE %.6e J, work scale %.6e J, |dE - W|/A %.2e = %.2f rtol (rtol/100: %.2e)\n",
          c ? "contact" : "paper", s, dE, A, e1, e1 / rtol, e2);
      assert_true(e1 <= 80 * rtol);
      assert_true(e2 <= 80 * rtol / 100 && e2 < e1 / 10);
    }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(conserved), cmocka_unit_test(damped_never_rises),
                                     cmocka_unit_test(power_balance)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
