/*
 * test_stiffness -- lateral, axial and torsional stiffness of the stages
 * against the paper's closed forms (docs/model.md 2; Eqs. 11, 19, 35).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "model/model.h"

#define REL(a, b, tol) assert_true(fabs((a) - (b)) <= (tol)*fabs(b))

/* Eq. 11's Hessian, exactly as printed: (3/1058) 224^2 + (192/529)(211 + 225), ... */
static const double H11 = 3.0 * 224 * 224 / 1058.0 + 192.0 * (211 + 225) / 529.0;
static const double H12 = -3.0 * 224 * 192 / 1058.0 - 192.0 * (286 + 390) / 529.0;
static const double H22 = 3.0 * 192 * 192 / 1058.0 + 192.0 * (508 + 676) / 529.0;

static void eq11_hessian(void **state) {
  (void)state;
  /* the printed two-decimal values */
  REL(H11, 300.52, 5e-5);
  REL(H12, -367.30, 5e-5);
  REL(H22, 534.26, 5e-5);
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, &p, 1, NULL, 0), SIDETRACK_OK);
  double L = p.L1 + p.L2 + p.L3, s = sm.d.EI / (L * L * L);
  /* the inverse flexibility is exact; 1e-13 leaves room for the 2x2 inverse */
  REL(sm.Klat[0], H11 * s, 1e-13);
  REL(sm.Klat[1], H12 * s, 1e-13);
  REL(sm.Klat[2], H12 * s, 1e-13);
  REL(sm.Klat[3], H22 * s, 1e-13);
}

static void midspan_48(void **state) {
  (void)state;
  double EI = 2.3e7, S = 1.7, z = S / 2, K;
  assert_int_equal(sidetrack_lateral_stiffness(EI, S, 1, &z, &K), SIDETRACK_OK);
  REL(K, 48.0 * EI / (S * S * S), 1e-14);
  /* stage 2 of the paper: node A at 2/3 of the span: 60.75 EI/S^3 = 144 EI/L^3 */
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  st_stage sm;
  assert_int_equal(st_stage_init(&sm, &p, 2, NULL, 0), SIDETRACK_OK);
  double L = p.L1 + p.L2 + p.L3;
  REL(sm.Klat[0], 60.75 * sm.d.EI / pow(sm.span, 3), 1e-13);
  REL(sm.Klat[0], 144.0 * sm.d.EI / (L * L * L), 1e-13);
}

static void symmetric_positive(void **state) {
  (void)state;
  double z[2] = {0.3, 1.1}, K[4];
  assert_int_equal(sidetrack_lateral_stiffness(1.0, 2.0, 2, z, K), SIDETRACK_OK);
  assert_true(K[1] == K[2]);
  assert_true(K[0] > 0 && K[3] > 0 && K[0] * K[3] - K[1] * K[2] > 0);
  /* bad input */
  double bad[2] = {0.3, 2.5};
  assert_int_equal(sidetrack_lateral_stiffness(1.0, 2.0, 2, bad, K), SIDETRACK_EDOMAIN);
  assert_int_equal(sidetrack_lateral_stiffness(-1.0, 2.0, 2, z, K), SIDETRACK_EINVAL);
  double same[2] = {0.7, 0.7};
  assert_int_equal(sidetrack_lateral_stiffness(1.0, 2.0, 2, same, K), SIDETRACK_EDOMAIN);
}

/* simulation.lateral_stiffness = paper reproduces Eqs. 19 and 35, and the
 * chains give k_w = 2EA/L and k_phi = 4GI/L for the segment L/2 (Eq. 19). */
static void paper_option(void **state) {
  (void)state;
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  p.lateral = SIDETRACK_LATERAL_PAPER;
  st_stage s1, s2;
  assert_int_equal(st_stage_init(&s1, &p, 1, NULL, 0), SIDETRACK_OK);
  assert_int_equal(st_stage_init(&s2, &p, 2, NULL, 0), SIDETRACK_OK);
  double L = p.L1 + p.L2 + p.L3, EI = s1.d.EI;
  REL(s1.Klat[0], 33.0 * EI / (L * L * L), 1e-15);
  REL(s1.Klat[3], 33.0 * EI / (L * L * L), 1e-15);
  assert_true(s1.Klat[1] == 0.0 && s1.Klat[2] == 0.0);
  REL(s2.Klat[0], 48.0 * EI / (L * L * L), 1e-15);
  REL(s1.ka[0], 2.0 * p.E * s1.d.A_s / L, 1e-15);
  REL(s1.kt[0], 4.0 * p.G * s1.d.I / L, 1e-15);
  /* segments of L/4 are twice as stiff */
  REL(s1.ka[1], 4.0 * p.E * s1.d.A_s / L, 1e-15);
}

/* Lumped masses (docs/model.md 1): 230 kg in all for the paper's tool; carried
 * masses in stages 2 and 3 add up to the same total. */
static void masses(void **state) {
  (void)state;
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  st_stage s[3];
  for (int k = 0; k < 3; k++) assert_int_equal(st_stage_init(&s[k], &p, k + 1, NULL, 0), SIDETRACK_OK);
  double tot = s[0].m[0] + s[0].m[1] + s[0].m[2];
  REL(tot, p.rho * s[0].d.A_s * (p.L1 / 2 + p.L2 + p.L3), 1e-14);
  assert_true(tot > 229 && tot < 232);
  REL(s[1].m[0] + s[1].m[1], tot, 1e-14);
  REL(s[2].m[0], tot, 1e-14);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(eq11_hessian), cmocka_unit_test(midspan_48), cmocka_unit_test(symmetric_positive),
      cmocka_unit_test(paper_option), cmocka_unit_test(masses),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
