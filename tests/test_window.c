/*
 * test_window -- Eq. 59 (docs/model.md 7): the chord of two circles.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>

#include "sidetrack.h"

static const double D = 0.24448, d = 0.18415, delta = 0.01384;

static void max_is_d(void **state) {
  (void)state;
  double W, x;
  assert_int_equal(sidetrack_window_ideal(D, d, delta, &W, &x), SIDETRACK_OK);
  assert_true(fabs(W - d) <= 1e-14 * d);
  assert_true(x > 0 && x < d);
  /* no point of the domain is wider: the chord cannot exceed the smaller circle */
  for (int i = 0; i <= 4000; i++) {
    double xi = (d + delta) * i / 4000.0, Wi;
    assert_int_equal(sidetrack_window_width(D, d, delta, xi, &Wi), SIDETRACK_OK);
    assert_true(Wi <= d * (1 + 1e-15));
  }
  /* other sizes, d < D */
  double pairs[3][2] = {{0.3, 0.1}, {0.2, 0.199}, {1.0, 0.5}};
  for (int k = 0; k < 3; k++) {
    assert_int_equal(sidetrack_window_ideal(pairs[k][0], pairs[k][1], 0.01, &W, NULL), SIDETRACK_OK);
    assert_true(fabs(W - pairs[k][1]) <= 1e-14 * pairs[k][1]);
  }
}

/* W depends on s only through s^2 + s*^4/s^2: W(s) = W(s*^2/s); it vanishes at
 * both tangencies, x = 0 (s = (D-d)/2) and x = d (s = (D+d)/2). */
static void symmetry(void **state) {
  (void)state;
  double s0 = (D - d) / 2, ss2 = (D * D - d * d) / 4, W0, Wd;
  assert_int_equal(sidetrack_window_width(D, d, delta, 0.0, &W0), SIDETRACK_OK);
  assert_int_equal(sidetrack_window_width(D, d, delta, d, &Wd), SIDETRACK_OK);
  assert_true(W0 < 1e-6 * d && Wd < 1e-6 * d); /* sqrt of a rounding-level radicand */
  for (int i = 1; i < 20; i++) {
    double x1 = 0.05 * d * i * 0.5, s1 = s0 + x1, s2 = ss2 / s1, x2 = s2 - s0, W1, W2;
    if (x2 < 0 || x2 > d + delta) continue;
    assert_int_equal(sidetrack_window_width(D, d, delta, x1, &W1), SIDETRACK_OK);
    assert_int_equal(sidetrack_window_width(D, d, delta, x2, &W2), SIDETRACK_OK);
    assert_true(fabs(W1 - W2) <= 1e-9 * d);
  }
  /* past the outer tangency the circles do not meet: W = 0 */
  double W;
  assert_int_equal(sidetrack_window_width(D, d, delta, d + delta / 2, &W), SIDETRACK_OK);
  assert_true(W == 0.0);
}

static void bad_domains(void **state) {
  (void)state;
  double W;
  assert_int_equal(sidetrack_window_width(D, d, delta, -1e-9, &W), SIDETRACK_EDOMAIN);
  assert_int_equal(sidetrack_window_width(D, d, delta, d + delta + 1e-9, &W), SIDETRACK_EDOMAIN);
  assert_int_equal(sidetrack_window_width(D, D, delta, 0.01, &W), SIDETRACK_EDOMAIN);
  assert_int_equal(sidetrack_window_width(d, D, delta, 0.01, &W), SIDETRACK_EDOMAIN);
  assert_int_equal(sidetrack_window_width(D, d, delta, NAN, &W), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_window_width(-D, d, delta, 0.01, &W), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_window_ideal(D, D * 1.01, delta, &W, NULL), SIDETRACK_EDOMAIN);
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(max_is_d), cmocka_unit_test(symmetry),
                                     cmocka_unit_test(bad_domains)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
