/*
 * test_physics -- every force law and derived metric of docs/model.md 1-7 against
 * values worked out by hand from docs/model.md's formulas and Table 1 (docs/model.md 8),
 * and against invariants.
 *
 * The literals below were computed from docs/model.md alone by
 * tests/physics_values.py (no sidetrack code; run it to re-derive them);
 * the short ones are worked out in the comments. Table 1, SI:
 *   Do = 0.2159, Di = 0.0861, Dc = 0.2445, L1, L2, L3 = 0.64, 0.32, 0.32,
 *   rho = 7800, E = 2.1e11, G = 7.7e10, e = 0.008, W0 = 3e4, theta = 3.14,
 *   phi_t0 = 10 deg, k_p = 1e8, c_p = 5e3, mu_r = 0.1, k_c = 2.5e7,
 *   mu_e = 0.35, mu_d = 0.1, eps = 0.5, tau = 1, zeta = 0.1, s0 = 1e-3,
 *   n_b = 3, c1 = 1.35e-8, c2 = 1.9e-4, d = 0.18415, delta = 0.01384,
 *   alpha = 2 deg, F_ob = 2e5, c_a = c_b = 5e3, c_t = 100, g = 9.81.
 * Each comparison is relative, at 1e-12 for closed forms evaluated in a
 * different order (a few ulps of cancellation), at the solver tolerance for
 * quantities that come out of a simulation.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>

#include "solve/solve.h"

#define CLOSE(a, b, rel)                                                                              \
  do {                                                                                                \
    double a_ = (a), b_ = (b);                                                                        \
    if (!(fabs(a_ - b_) <= (rel)*fabs(b_)))                                                           \
      fail_msg("%s = %.17g, want %.17g (rel diff %.2e > %.1e)", #a, a_, b_, fabs(a_ - b_) / fabs(b_), \
               (double)(rel));                                                                        \
  } while (0)

static sidetrack_params paper(void) {
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.rtol = 1e-8; /* explicit: the tests do not rely on the default */
  p.atol = 1e-12;
  return p;
}

/* ---------------------------------------------------- docs/model.md 1, 4, 7 constants */

static void section_masses_constants(void **state) {
  (void)state;
  sidetrack_params p = paper();
  st_derived d;
  st_derive(&p, &d);
  /* A_s = pi/4 (0.2159^2 - 0.0861^2) = pi/4 x 0.03919960 */
  CLOSE(d.A_s, 0.03078729384591462, 1e-13);
  CLOSE(d.I, 0.00010395718456657876, 1e-13);
  CLOSE(d.Ip, 2 * 0.00010395718456657876, 1e-13);
  /* m_A = rho A_s (L1 + L2)/2 = 7800 x 0.0307873 x 0.48 = 115.27 kg */
  CLOSE(d.m[0], 115.26762815910433, 1e-13);
  CLOSE(d.m[1], 76.845085439402894, 1e-13);
  CLOSE(d.m[2], 38.422542719701447, 1e-13);
  /* J = m (Do^2 + Di^2)/8 */
  CLOSE(d.J[0], 0.77843139803454175, 1e-13);
  CLOSE(d.J[1], 0.51895426535636124, 1e-13);
  CLOSE(d.J[2], 0.25947713267818062, 1e-13);
  /* beta = (0.2445 - 0.2159)/2 = 14.3 mm */
  CLOSE(d.beta, 0.0143, 1e-13);
  CLOSE(d.r, 0.10795, 1e-15);
  /* Eq. 57: ROP = 1.35e-8 x 3e4 x sqrt(3.14) + 1.9e-4 = 7.1766e-4 + 1.9e-4 m/s */
  CLOSE(d.rop, 0.00090766182844010854, 1e-13);
  CLOSE(d.v0, d.rop, 0);
  CLOSE(d.omega, 3.14, 0);
  /* Eq. 56: delta_c = 2 pi ROP / theta = 1.8162 mm */
  CLOSE(d.delta_c, 0.0018162444153957478, 1e-13);
  /* F_ob sin(alpha) = 2e5 sin 2 deg = 6979.9 N */
  CLOSE(d.F_whip, 200e3 * sin(2.0 * M_PI / 180.0), 1e-15);
  CLOSE(d.g, 9.81, 0);
}

/* ------------------------------------------------------ docs/model.md 3: contact */

static void contact_hand_values(void **state) {
  (void)state;
  sidetrack_params p = paper();
  const double beta = 0.0143, r = 0.10795, rho = beta + 1e-3;
  st_contact c;
  /* node at radius beta + 1 mm in direction n = (0.6, 0.8), t = (-0.8, 0.6),
   * velocity (0.1, -0.2) m/s, phi' = theta:
   *   v_n = 0.06 - 0.16 = -0.1 m/s (moving back toward the centre: the damping lowers F_n)
   *   F_n = 1e8 x 1e-3 + 5e3 x (-0.1) = 1e5 - 500 = 99 500 N
   *   v_r = -0.08 - 0.12 + 0.10795 x 3.14 = 0.138963 m/s
   *   F_t = 0.1 [tanh(0.277926) + 0.277926/(1 + 4 x 0.0193107)] F_n = 5263.37 N
   *   F_x = -F_n 0.6 + F_t 0.8, F_y = -F_n 0.8 - F_t 0.6, T = F_t r */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, 0.6 * rho, 0.8 * rho, 0.1, -0.2, 3.14, &c);
  CLOSE(c.delta, 1e-3, 1e-12);
  CLOSE(c.Fn, 99500.0, 1e-12);
  CLOSE(c.Ft, 5263.3708429088247, 1e-12);
  CLOSE(c.Fx, -55489.303325672881, 1e-12);
  CLOSE(c.Fy, -82758.022505745234, 1e-12);
  CLOSE(c.T, 568.18088249200764, 1e-12);
  CLOSE(c.T, c.Ft * r, 1e-15);

  /* the reversed spin reverses the friction (v_r = -0.2 - 0.338963), not F_n */
  st_contact d;
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, 0.6 * rho, 0.8 * rho, 0.1, -0.2, -3.14, &d);
  CLOSE(d.Fn, 99500.0, 1e-12);
  assert_true(d.Ft < 0 && d.T < 0);
}

static void contact_invariants(void **state) {
  (void)state;
  sidetrack_params p = paper();
  const double beta = 0.0143, r = 0.10795;
  st_contact c;
  /* inside the clearance: nothing, whatever the velocity */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, 0.01, -0.01, 3.0, 2.0, 100.0, &c);
  assert_true(c.delta < 0);
  assert_true(c.Fx == 0 && c.Fy == 0 && c.Fn == 0 && c.Ft == 0 && c.T == 0);
  /* 10 um inside, moving out at 2 m/s: k_p delta + c_p v_n = -1e3 + 1e4 N
   * would be positive, but there is no contact yet */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, 0, beta - 1e-5, 0, 2.0, 100.0, &c);
  assert_true(c.delta < 0);
  assert_true(c.Fx == 0 && c.Fy == 0 && c.Fn == 0 && c.Ft == 0 && c.T == 0);

  /* without friction the force points along -n (the radius), whatever the
   * velocity; F_n >= 0 always, = 0 when separating fast */
  for (int k = 0; k < 24; k++) {
    double a = 2 * M_PI * k / 24.0, rho = beta + 1e-4 * (1 + k % 5);
    double x = rho * cos(a), y = rho * sin(a), xd = 0.3 * sin(3.0 * k), yd = 0.2 * cos(5.0 * k);
    st_contact_force(p.k_p, p.c_p, 0.0, beta, r, x, y, xd, yd, 50.0, &c);
    double vn = (x * xd + y * yd) / rho;
    double want = fmax(0.0, p.k_p * (rho - beta) + p.c_p * vn);
    CLOSE(c.Fn, want, 1e-12);
    assert_true(c.Fn >= 0);
    assert_true(c.Ft == 0);
    /* the cross product with n is zero, the dot product is -F_n */
    assert_true(fabs(c.Fx * y - c.Fy * x) <= 1e-12 * c.Fn * rho + 1e-300);
    if (c.Fn > 0) CLOSE(-(c.Fx * x + c.Fy * y) / rho, c.Fn, 1e-12);
  }
  /* separating at v_n = -30 m/s: k_p delta = 1e4 < c_p 30 = 1.5e5: no pull */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, beta + 1e-4, 0, -30.0, 0, 3.0, &c);
  assert_true(c.Fn == 0 && c.Fx == 0 && c.Fy == 0 && c.T == 0);

  /* the jump at onset: just outside, F_n = k_p delta + c_p v_n -> c_p v_n
   * = 5e3 x 0.2 = 1000 N (the discontinuity integrate.c roots on) */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, beta + 1e-15, 0, 0.2, 0, 0.0, &c);
  CLOSE(c.Fn, 1000.0, 1e-9);
  /* on +x, t = (0, 1): F_t along -t with v_r = r phi' > 0 */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, beta + 1e-3, 0, 0, 0, 3.14, &c);
  CLOSE(c.Fn, 1e5, 1e-12);
  CLOSE(c.Fx, -1e5, 1e-12);
  assert_true(c.Fy < 0);
  CLOSE(-c.Fy, c.Ft, 1e-15);
  /* v_r = 0.338963: F_t = 0.1 [tanh(0.677926) + 0.677926/(1 + 4 x 0.114896)] 1e5 */
  double vr = 0.10795 * 3.14;
  CLOSE(c.Ft, 0.1 * (tanh(2 * vr) + 2 * vr / (1 + 4 * vr * vr)) * 1e5, 1e-13);
  /* far out the friction coefficient tends to mu_r, at rest to 0 */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, beta + 1e-3, 0, 0, 0, 1e6, &c);
  CLOSE(c.Ft / c.Fn, 0.1, 1e-5); /* 2 v_r/(1 + 4 v_r^2) ~ 1/(2 v_r) = 4.6e-6 is left */
  st_contact_force(p.k_p, p.c_p, p.mu_r, beta, r, beta + 1e-3, 0, 0, 0, 0.0, &c);
  assert_true(c.Ft == 0);
}

/* ---------------------------------------------------------- docs/model.md 4: bit */

static void bit_friction_limits(void **state) {
  (void)state;
  sidetrack_params p = paper();
  /* f(0) = 0; f odd */
  assert_true(st_bit_friction(&p, 0.0) == 0.0);
  CLOSE(st_bit_friction(&p, -1e3), -st_bit_friction(&p, 1e3), 0);
  /* slope at rest (2/pi) eps mu_e = 0.6366 x 0.5 x 0.35 = 0.111408: the
   * static coefficient mu_e governs slow slip */
  CLOSE(st_bit_friction(&p, 1e-6) / 1e-6, 0.11140838058692547, 1e-9);
  CLOSE(st_bit_friction(&p, 1e-6) / 1e-6, (2 / M_PI) * 0.5 * 0.35, 1e-6);
  /* at speed mu_d: f(1e3) = (2/pi) atan(500) (0.25/1001 + 0.1) = 0.1001221 */
  CLOSE(st_bit_friction(&p, 1e3), 0.10012210847357131, 1e-13);
  CLOSE(st_bit_friction(&p, 1e9), 0.1, 1e-8);
  /* at theta: (2/pi) atan(1.57) (0.25/4.14 + 0.1) = 0.1024784 */
  CLOSE(st_bit_friction(&p, 3.14), 0.10247840267476416, 1e-13);
}

static void bit_forces_hand_values(void **state) {
  (void)state;
  sidetrack_params p = paper();
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, &p, 1, NULL, 0), SIDETRACK_OK);
  /* docs/model.md 5: the static state (Cramer's rule in physics_values.py) and the
   * rock surface z_r0 = z_s,C - W0/k_c = z_s,C - 1.2 mm */
  CLOSE(sm.zs[0], -3.4380999434152347e-06, 1e-11);
  CLOSE(sm.zs[1], -5.2128927440585364e-06, 1e-11);
  CLOSE(sm.zs[2], -7.0247725564946681e-06, 1e-11);
  CLOSE(sm.zr0, -0.0012070247725564946, 1e-13);

  double W, T;
  /* t = 0, initial state: p = W0/k_c, W_b = W0 exactly;
   * T_b = W0 [(2/3) r f(theta) + zeta sqrt(r delta_c)]
   *     = 3e4 [0.0719667 x 0.1024784 + 0.1 x 0.0140022] = 263.258 N m */
  st_bit_forces(&sm, 0.0, sm.zs[2], 0.0, 3.14, &W, &T);
  CLOSE(W, 30e3, 1e-12);
  CLOSE(T, 263.25768346259201, 1e-12);
  /* t = 0.01 s, z_tip = z_s,C + v0 t + 0.3 mm, phi = 0.2, phi' = 2:
   * p = 1.2 mm + 0.3 mm - 1 mm sin(0.6) = 0.935358 mm, W_b = 23 383.9 N */
  double t = 0.01, ztip = sm.zs[2] + sm.d.v0 * t + 3e-4;
  CLOSE(st_bit_penetration(&sm, t, ztip, 0.2), 0.00093535752660496433, 1e-10);
  st_bit_forces(&sm, t, ztip, 0.2, 2.0, &W, &T);
  CLOSE(W, 23383.938165124109, 1e-10);
  CLOSE(T, 187.00536418013277, 1e-10);
  /* lift-off: p < 0 gives W_b = T_b = 0 (the 1 mm lobes lift a tip that sits
   * only 0.5 mm into the rock at sin(n_b phi) = 1) */
  st_bit_forces(&sm, t, sm.zs[2] + sm.d.v0 * t - 0.7e-3, M_PI / 6, 2.0, &W, &T);
  assert_true(W == 0 && T == 0);
  /* T_b is linear in W_b at a given speed: p doubled, torque doubled */
  double W1, T1, W2, T2;
  double z1 = sm.zr0 + 1e-4, z2 = sm.zr0 + 2e-4;
  st_bit_forces(&sm, 0.0, z1, 0.0, -5.0, &W1, &T1);
  st_bit_forces(&sm, 0.0, z2, 0.0, -5.0, &W2, &T2);
  CLOSE(W1, 2500.0, 1e-9);
  CLOSE(W2, 2 * W1, 1e-9);
  CLOSE(T2, 2 * T1, 1e-9);
  /* backwards spin: the friction part changes sign, the cutting part not:
   * T_b(-w) + T_b(w) = 2 W zeta sqrt(r delta_c) */
  double Tp;
  st_bit_forces(&sm, 0.0, z1, 0.0, 5.0, &W, &Tp);
  CLOSE(T1 + Tp, 2 * 2500.0 * 0.1 * sqrt(0.10795 * 0.0018162444153957478), 1e-9);
}

/* --------------------------------------- docs/model.md 2: the stage right-hand side */

/* Stage 1 at one state with every force on: node A 1 mm into the casing
 * (contact, its friction torque and the axial friction), node B free, the
 * bit cutting, every spring stretched, gravity and the whipstock load. */
static void stage1_rhs_hand_values(void **state) {
  (void)state;
  sidetrack_params p = paper();
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, &p, 1, NULL, 0), SIDETRACK_OK);
  /* lateral stiffness: Eq. 11's Hessian */
  double EI = p.E * sm.d.I, L3c = 1.28 * 1.28 * 1.28;
  CLOSE(sm.Klat[0] * L3c / EI, 300.5217391304347, 1e-12);
  CLOSE(sm.Klat[1] * L3c / EI, -367.30434782608683, 1e-12);
  CLOSE(sm.Klat[3] * L3c / EI, 534.26086956521726, 1e-12);
  const double y[20] = {/* x_A y_A x_B y_B z_A z_B z_C phi_A phi_B phi_C */
                        0.013769999999999996, -0.006669269999999998, 0.002, 0.001, 6.5619000565847661e-06,
                        -2.5212892744058537e-05, 0.00029297522744350528, 0.1, 0.15, 0.2,
                        /* their velocities */
                        0.05, 0.02, -0.03, 0.04, 2e-4, -3e-4, 1e-3, 5.0, 4.0, 2.0};
  static const double want[10] = {
      -308211.47155255941, 214451.50732955334,  540407.9324663321,  -404218.97010340315, -5979.9331583265803,
      92022.314154610955,  -168095.27885694031, 5908811.2479339251, -770.7808311854352,  -9641914.0629856121,
  };
  double ydot[20];
  assert_int_equal(st_stage_rhs(&sm, 0.003, y, ydot), 0);
  for (int i = 0; i < 10; i++) CLOSE(ydot[i], y[10 + i], 0); /* q' = v */
  /* Scale of each row: the accelerations come out of sums of forces up to
   * ~1e6 N; 1e-9 relative leaves room for the order of summation and the
   * code's Thomas sweep against Cramer's rule for z_s (used inside z_r0). */
  for (int i = 0; i < 10; i++) CLOSE(ydot[10 + i], want[i], 1e-9);
}

/* Eq. 18: m_i e phi_i'^2 (cos phi_i, sin phi_i) on each free node, at rest
 * in the centre: a = e phi'^2 (cos, sin) = 0.008 x 100^2 (cos 0.5, sin 0.5)
 * = 80 x (0.877583, 0.479426) = (70.2066, 38.3541) m/s^2. */
static void unbalance_force(void **state) {
  (void)state;
  sidetrack_params p = paper();
  for (int s = 1; s <= 2; s++) {
    st_stage sm;
    assert_int_equal(st_stage_init(&sm, &p, s, NULL, 0), SIDETRACK_OK);
    double y[ST_MAX_NEQ], ydot[ST_MAX_NEQ];
    st_stage_initial_state(&sm, y);
    for (int i = 0; i < sm.nf; i++) {
      y[st_iphi(&sm, i)] = 0.5 + i * M_PI / 2; /* B at 0.5 + 90 deg */
      y[sm.ndof + st_iphi(&sm, i)] = 100.0;
    }
    assert_int_equal(st_stage_rhs(&sm, 0.0, y, ydot), 0);
    for (int i = 0; i < sm.nf; i++) {
      double ax = ydot[sm.ndof + st_ix(&sm, i)], ay = ydot[sm.ndof + st_iy(&sm, i)];
      double c = i == 0 ? 0.87758256189037276 : -0.47942553860420301;
      double sn = i == 0 ? 0.47942553860420301 : 0.87758256189037276;
      CLOSE(ax, 80.0 * c, 1e-13);
      CLOSE(ay, 80.0 * sn, 1e-13);
    }
    /* the force is m_i e phi'^2 on the node's own mass: 115.268 kg x 80 N/kg */
    CLOSE(ydot[sm.ndof + 0] * sm.m[0], 115.26762815910433 * 80.0 * 0.87758256189037276, 1e-12);
  }
}

/* --------------------------------------- docs/model.md 7: metrics of the paper case */

static void paper_metrics(void **state) {
  (void)state;
  sidetrack_params p = paper();
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result r;
  assert_int_equal(sidetrack_sim_run(sim, &p, &r), SIDETRACK_OK);
  const sidetrack_metrics *m = &r.metrics;
  /* Eq. 57: 3.26758 m/h */
  CLOSE(m->rop, 0.00090766182844010854, 1e-13);
  /* (d + delta)/tan(alpha) = 0.19799 / 0.0349208 = 5.66969 m */
  CLOSE(m->window_length, 5.6696917874844601, 1e-13);
  /* window_length / ROP = 6246.48 s = 1.73513 h (docs/model.md 7's table: 1.735) */
  CLOSE(m->milling_time, 6246.4803628773188, 1e-13);
  /* Eq. 59 maximum = d */
  CLOSE(m->ideal_width, 0.18415, 1e-12);
  /* overcut = w1 + w2 + w3, w1 the larger node of stage 1, w2 node A of stage 2 */
  CLOSE(m->w1, fmax(r.stage[0].nodes[0].max_abs_x, r.stage[0].nodes[1].max_abs_x), 0);
  CLOSE(m->w2, r.stage[1].nodes[0].max_abs_x, 0);
  CLOSE(m->w3, fabs(r.stage3_static.x_at_A), 0);
  CLOSE(m->overcut, m->w1 + m->w2 + m->w3, 1e-15);
  CLOSE(m->final_width, 0.18415 + m->overcut, 1e-15);
  /* clearance = beta - the largest radius of a free node, beta = 14.3 mm */
  double rmax = fmax(fmax(r.stage[0].nodes[0].max_radius, r.stage[0].nodes[1].max_radius),
                     r.stage[1].nodes[0].max_radius);
  CLOSE(m->clearance, 0.0143 - rmax, 1e-13);
  assert_int_equal(r.stage[2].nfree, 0);
  /* stick_slip = max over the stages of (max - min of phi_tip')/(2 theta);
   * docs/model.md 7: the tip speed swings between about -1060 and +1170 rad/s,
   * so about 2230/6.28 = 355 */
  double ss = 0;
  for (int s = 0; s < 3; s++)
    ss = fmax(ss, (r.stage[s].tip_max_speed - r.stage[s].tip_min_speed) / (2 * 3.14));
  CLOSE(m->stick_slip, ss, 1e-15);
  assert_true(m->stick_slip > 350 && m->stick_slip < 360);
  /* peak bit torque: the largest |T_b| of the three stages */
  double tb =
      fmax(fmax(r.stage[0].max_abs_bit_torque, r.stage[1].max_abs_bit_torque), r.stage[2].max_abs_bit_torque);
  CLOSE(m->peak_bit_torque, tb, 0);
  /* the stage-3 auto loads: P = W0, T = max |T_b| of stage 3 */
  CLOSE(r.stage3_static.P, 30e3, 0);
  CLOSE(r.stage3_static.T, r.stage[2].max_abs_bit_torque, 0);
  sidetrack_sim_destroy(sim);
}

/* Stage 3 with the bit and the damping off is one torsional oscillator:
 * J phi'' = -k_t (phi - phi_top(t)), J = J_A + J_B + J_C = 1.55686 kg m^2
 * (node A carries all), k_t = G Ip / L1. With u = phi - phi_top,
 * u(0) = -phi_t0, u'(0) = 0: phi' = theta + phi_t0 omega sin(omega t),
 * omega = sqrt(k_t / J) = 4008.41 rad/s, so over more than half a period
 * max - min = 2 phi_t0 omega and stick_slip = phi_t0 omega / theta = 222.80.
 * This is also a closed form for the observer's extrema between steps. */
static void stick_slip_closed_form(void **state) {
  (void)state;
  sidetrack_params p = paper();
  p.flags = SIDETRACK_NO_BIT;
  p.c_t = 0;
  p.duration = 0.002; /* 1.3 periods */
  p.rtol = 1e-10;
  p.atol = 1e-14;
  sidetrack_sim sim = sidetrack_sim_create();
  sidetrack_result r;
  assert_int_equal(sidetrack_sim_run_stage(sim, &p, 3, &r), SIDETRACK_OK);
  const double om = 4008.412960987424, amp = 10.0 * M_PI / 180.0 * om;
  /* relative error ~ rtol x the ~2 periods carried: 1e-8 is 50 x that */
  CLOSE(r.stage[2].tip_max_speed, 3.14 + amp, 1e-8);
  CLOSE(r.stage[2].tip_min_speed, 3.14 - amp, 1e-8);
  CLOSE((r.stage[2].tip_max_speed - r.stage[2].tip_min_speed) / (2 * 3.14), 222.80256034664191, 1e-8);
  assert_true(r.stage[2].max_abs_bit_torque == 0 && r.stage[2].mean_wob == 0);
  /* stopped at T = 0.3 ms, before the first quarter period (0.392 ms): the
   * speed still rises, its maximum is theta + phi_t0 omega sin(omega T) at
   * the end of the run and its minimum theta at the start (no interior
   * extremum: the end points count) */
  p.duration = 3e-4;
  assert_int_equal(sidetrack_sim_run_stage(sim, &p, 3, &r), SIDETRACK_OK);
  CLOSE(r.stage[2].tip_max_speed, 3.14 + amp * sin(om * 3e-4), 1e-8);
  CLOSE(r.stage[2].tip_min_speed, 3.14, 1e-12);
  sidetrack_sim_destroy(sim);
}

/* ----------------------------- the observer against the recorded solution */

/* The extrema and the mean WOB of observe.c against the same solution
 * sampled on a 20 ns grid (dense output, record mode) over the first 3 ms,
 * where every extreme of the paper case lies: every maximum is at least the
 * grid's maximum (it is over the continuous solution), and at most the
 * grid's maximum plus the curvature between grid points, |q''| h^2/8. The
 * sharpest peak is |T_b|'s at t = 1.3 us (phi_tip' accelerates at ~3e6
 * rad/s^2 through the kink of Eq. 58's |w|): |T_b''| ~ 4.5e12 N m/s^2, so
 * 4.5e12 x (2e-8)^2 / 8 = 2.3e-4 N m = 8e-7 relative; the speeds (omega
 * ~ 3e4 rad/s) give (omega h)^2/8 = 5e-8. Bound: 2e-6 relative. A missed
 * refinement between the Lobatto nodes (2-3 us apart) costs ~1e-4. The
 * mean WOB equals the trapezoid rule on the grid within (omega h)^2/12. */
static void observe_stage(const sidetrack_params *pp, int s, int all) {
  sidetrack_params p = *pp;
  {
    sidetrack_sim sim = sidetrack_sim_create();
    assert_int_equal(sidetrack_sim_set_record(sim, 1), SIDETRACK_OK);
    sidetrack_result r;
    assert_int_equal(sidetrack_sim_run_stage(sim, &p, s, &r), SIDETRACK_OK);
    sidetrack_series se;
    assert_int_equal(sidetrack_sim_series(sim, s, &se), SIDETRACK_OK);
    assert_true(se.nrows >= 150000);
    const sidetrack_stage_result *st = &r.stage[s - 1];
    int nf = st->nfree, ndof = 2 * nf + 2 * (4 - s);
    size_t cW = se.ncols - 2, cT = se.ncols - 1, cw = (size_t)(1 + ndof + ndof - 1);
    double wmax = -INFINITY, wmin = INFINITY, tmax = 0, xmax[2] = {0, 0}, rmax[2] = {0, 0}, wint = 0;
    for (size_t k = 0; k < se.nrows; k++) {
      const double *row = se.data + k * se.ncols;
      wmax = fmax(wmax, row[cw]);
      wmin = fmin(wmin, row[cw]);
      tmax = fmax(tmax, fabs(row[cT]));
      for (int i = 0; i < nf; i++) {
        xmax[i] = fmax(xmax[i], fabs(row[1 + 2 * i]));
        rmax[i] = fmax(rmax[i], hypot(row[1 + 2 * i], row[2 + 2 * i]));
      }
      if (k > 0) wint += 0.5 * (row[0] - row[-(ptrdiff_t)se.ncols]) * (row[cW] + row[cW - se.ncols]);
    }
    CLOSE(se.data[(se.nrows - 1) * se.ncols], p.duration, 1e-12);
    print_message(
        "stage %d: max w %.10g (grid %.10g), min w %.10g (grid %.10g), |T_b| %.10g (grid %.10g), "
        "mean WOB %.10g (grid %.10g)\n",
        s, st->tip_max_speed, wmax, st->tip_min_speed, wmin, st->max_abs_bit_torque, tmax, st->mean_wob,
        wint / p.duration);
    const double e = 2e-6;
    if (all) {
      assert_true(st->tip_max_speed >= wmax && st->tip_max_speed <= wmax + e * fabs(wmax));
      assert_true(st->tip_min_speed <= wmin && st->tip_min_speed >= wmin - e * fabs(wmin));
      assert_true(st->max_abs_bit_torque >= tmax && st->max_abs_bit_torque <= tmax * (1 + e));
    }
    for (int i = 0; i < nf; i++) {
      assert_true(st->nodes[i].max_abs_x >= xmax[i] && st->nodes[i].max_abs_x <= xmax[i] * (1 + e));
      assert_true(st->nodes[i].max_radius >= rmax[i] && st->nodes[i].max_radius <= rmax[i] * (1 + e));
    }
    if (all) CLOSE(st->mean_wob, wint / p.duration, 1e-8);
    sidetrack_sim_destroy(sim);
  }
}

static void observer_against_series(void **state) {
  (void)state;
  sidetrack_params p = paper();
  p.duration = 0.003;
  p.output_step = 2e-8;
  for (int s = 1; s <= 3; s++) observe_stage(&p, s, 1);
  /* The paper case swings +x (the unbalance pushes along (cos phi, sin phi)
   * with phi near 0 when phi' peaks). With the top held at phi_t0 = pi the
   * nodes swing through phi = pi at full speed and the largest |x| is on
   * the -x side (about -52 mm against +11 mm, deep in the casing): max |x|
   * must see it. */
  p.flags = SIDETRACK_TOP_FIXED;
  p.phi_t0 = M_PI;
  for (int s = 1; s <= 2; s++) observe_stage(&p, s, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(section_masses_constants), cmocka_unit_test(contact_hand_values),
      cmocka_unit_test(contact_invariants),       cmocka_unit_test(bit_friction_limits),
      cmocka_unit_test(bit_forces_hand_values),   cmocka_unit_test(stage1_rhs_hand_values),
      cmocka_unit_test(unbalance_force),          cmocka_unit_test(paper_metrics),
      cmocka_unit_test(stick_slip_closed_form),   cmocka_unit_test(observer_against_series),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
