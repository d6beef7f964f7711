/*
 * window.c -- the window geometry of Eq. 59 (docs/model.md 7).
 *
 * The window is the chord common to the casing circle (diameter D) and the
 * mill circle (diameter d) whose centres are s = (D - d)/2 + x apart:
 *   W(x) = 2 sqrt( (D^2 + d^2)/8 - s^2/4 - (D^2 - d^2)^2 / (64 s^2) ),
 *   x in [0, d + delta].
 * W^2/4 depends on s only through s^2 + s*^4/s^2 with s*^2 = (D^2 - d^2)/4,
 * so W is symmetric under s -> s*^2/s, vanishes at both tangencies (x = 0
 * and x = d) and peaks at s = s* with the value d: the chord cannot exceed
 * the smaller circle. The paper's 368.23 mm "ideal width" is about 2 d
 * (368.30 mm); sidetrack reports max W = d and says so in the README.
 * Where the circles do not meet (x > d) the radicand is negative: W = 0.
 */
#include "model.h"

#include <math.h>

static sidetrack_status check(double D, double d, double delta) {
  if (!(D > 0) || !(d > 0) || !(delta >= 0) || !isfinite(D) || !isfinite(d) || !isfinite(delta))
    return SIDETRACK_EINVAL;
  if (!(d < D)) return SIDETRACK_EDOMAIN;
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_window_width(double D, double d, double delta, double x, double *W) {
  sidetrack_status st = check(D, d, delta);
  if (st != SIDETRACK_OK) return st;
  if (!W || !isfinite(x)) return SIDETRACK_EINVAL;
  if (!(x >= 0 && x <= d + delta)) return SIDETRACK_EDOMAIN;
  double s = (D - d) / 2.0 + x;
  double q = (D * D - d * d);
  double rad = (D * D + d * d) / 8.0 - s * s / 4.0 - q * q / (64.0 * s * s);
  *W = rad > 0 ? 2.0 * sqrt(rad) : 0.0;
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_window_ideal(double D, double d, double delta, double *Wmax, double *x_at_max) {
  sidetrack_status st = check(D, d, delta);
  if (st != SIDETRACK_OK) return st;
  /* W is unimodal in x (concave radicand in s^2): the maximiser is s*, or
   * the nearer end of the domain when s* lies outside it. */
  double xs = sqrt(D * D - d * d) / 2.0 - (D - d) / 2.0;
  if (xs < 0) xs = 0;
  if (xs > d + delta) xs = d + delta;
  double W;
  st = sidetrack_window_width(D, d, delta, xs, &W);
  if (st != SIDETRACK_OK) return st;
  if (Wmax) *Wmax = W;
  if (x_at_max) *x_at_max = xs;
  return SIDETRACK_OK;
}
