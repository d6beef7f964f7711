/*
 * test_beam -- the stage-3 static beam-column (docs/model.md 6) against its closed
 * forms: T = P = 0 (cantilever), T = 0 < P (beam-column), and the general
 * complex solution with k1,2 = (T +- sqrt(T^2 + 4 EI P)) / (2 EI).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "sidetrack.h"

#include <complex.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static double EI, L = 1.28;
static const double F = 23.3e3;

static int setup(void **state) {
  (void)state;
  double A, I2;
  sidetrack_section(0.2159, 0.0861, &A, &I2);
  EI = 2.1e11 * I2;
  return 0;
}

/* docs/model.md 6 closed form for P > 0 (any T). */
static double complex closed(double P, double T, double z) {
  double complex r = csqrt(T * T + 4.0 * EI * P);
  double complex k1 = (T + r) / (2 * EI), k2 = (T - r) / (2 * EI);
  double complex E1 = cexp(I * k1 * L), E2 = cexp(I * k2 * L);
  double complex det = k1 * E2 - k2 * E1;
  double complex C1 = (F * E2 / P + k2 * T * F / (P * P)) / det;
  double complex C2 = (-k1 * T * F / (P * P) - E1 * F / P) / det;
  double complex a = -(C1 + C2), b = -I * F / P;
  return C1 * cexp(I * k1 * z) + C2 * cexp(I * k2 * z) + a + b * z;
}

static void cantilever(void **state) {
  (void)state;
  double z[6] = {0, 0.2, 0.5, 0.64, 1.0, L}, x[6], y[6];
  assert_int_equal(sidetrack_beam_column(EI, L, 0, 0, F, 6, z, x, y), SIDETRACK_OK);
  for (int i = 0; i < 6; i++) {
    double ref = F * z[i] * z[i] * (3 * L - z[i]) / (6 * EI);
    assert_true(fabs(y[i] - ref) <= 1e-13 * F * L * L * L / EI);
    assert_true(x[i] == 0.0);
  }
}

static void beam_column_T0(void **state) {
  (void)state;
  double Pcr = M_PI * M_PI * EI / (4 * L * L);
  double Ps[3] = {3e4, 0.2 * Pcr, 0.8 * Pcr};
  for (int k = 0; k < 3; k++) {
    double P = Ps[k], kk = sqrt(P / EI);
    double z[4] = {0.3, 0.64, 1.1, L}, x[4], y[4];
    assert_int_equal(sidetrack_beam_column(EI, L, P, 0, F, 4, z, x, y), SIDETRACK_OK);
    double tip = F * (tan(kk * L) - kk * L) / (P * kk);
    /* the closed form cancels ~1/(kL)^2 of its digits: allow that */
    double tol = 1e-13 / (kk * L * kk * L) + 1e-13;
    assert_true(fabs(y[3] - tip) <= tol * fabs(tip));
    for (int i = 0; i < 4; i++) {
      assert_true(x[i] == 0.0); /* no torque, no x */
      assert_true(fabs(y[i] - cimag(closed(P, 0, z[i]))) <= tol * fabs(tip));
    }
  }
}

static void greenhill(void **state) {
  (void)state;
  double Pcr = M_PI * M_PI * EI / (4 * L * L);
  double P = 0.3 * Pcr, T = 0.1 * M_PI * EI / L;
  double z[5] = {0.1, 0.4, 0.64, 0.9, L}, x[5], y[5];
  assert_int_equal(sidetrack_beam_column(EI, L, P, T, F, 5, z, x, y), SIDETRACK_OK);
  double complex wt = closed(P, T, L);
  for (int i = 0; i < 5; i++) {
    double complex w = closed(P, T, z[i]);
    assert_true(fabs(x[i] - creal(w)) <= 1e-11 * cabs(wt));
    assert_true(fabs(y[i] - cimag(w)) <= 1e-11 * cabs(wt));
  }
  assert_true(fabs(x[4]) > 1e-3 * fabs(y[4])); /* the torque really moves x */
}

static void x_grows_with_T(void **state) {
  (void)state;
  double z = 0.64, prev = 0;
  double Ts[5] = {1e2, 1e3, 1e4, 1e5, 1e6};
  for (int k = 0; k < 5; k++) {
    double x, y;
    assert_int_equal(sidetrack_beam_column(EI, L, 3e4, Ts[k], F, 1, &z, &x, &y), SIDETRACK_OK);
    assert_true(fabs(x) > prev);
    prev = fabs(x);
  }
  /* and at P = 0 the same holds (the limit the closed form lacks) */
  double x1, x2, y;
  assert_int_equal(sidetrack_beam_column(EI, L, 0, 1e4, F, 1, &z, &x1, &y), SIDETRACK_OK);
  assert_int_equal(sidetrack_beam_column(EI, L, 0, 2e4, F, 1, &z, &x2, &y), SIDETRACK_OK);
  assert_true(fabs(x2) > fabs(x1) && fabs(x1) > 0);
  /* continuity at P -> 0: P = 1e-6 N is indistinguishable from P = 0 */
  double x3;
  assert_int_equal(sidetrack_beam_column(EI, L, 1e-6, 1e4, F, 1, &z, &x3, &y), SIDETRACK_OK);
  assert_true(fabs(x3 - x1) <= 1e-9 * fabs(x1));
}

static void bad_input(void **state) {
  (void)state;
  double z = 0.5, x, y, Pcr = M_PI * M_PI * EI / (4 * L * L);
  assert_int_equal(sidetrack_beam_column(EI, L, -1, 0, F, 1, &z, &x, &y), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_beam_column(EI, L, NAN, 0, F, 1, &z, &x, &y), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_beam_column(EI, L, 1.01 * Pcr, 0, F, 1, &z, &x, &y), SIDETRACK_EDOMAIN);
  z = 1.5;
  assert_int_equal(sidetrack_beam_column(EI, L, 0, 0, F, 1, &z, &x, &y), SIDETRACK_EDOMAIN);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(cantilever), cmocka_unit_test(beam_column_T0),
                                     cmocka_unit_test(greenhill), cmocka_unit_test(x_grows_with_T),
                                     cmocka_unit_test(bad_input)};
  return cmocka_run_group_tests(tests, setup, NULL);
}
