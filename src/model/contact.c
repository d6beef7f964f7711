/*
 * contact.c -- mill/casing contact of one laterally free node (docs/model.md 3,
 * Eqs. 44-53 made geometrically consistent).
 *
 *   rho = sqrt(x^2 + y^2), beta = (D_c - Do)/2, delta = rho - beta
 *   n = (x, y)/rho, t = (-y, x)/rho
 *   v_n = x' n_x + y' n_y,  v_r = x' t_x + y' t_y + (Do/2) phi'
 *   F_n = max(0, k_p delta + c_p v_n) when delta > 0, else 0        (Eq. 48)
 *   F_t = mu_r [tanh(2 v_r) + 2 v_r / (1 + 4 v_r^2)] F_n             (Eq. 49)
 *   F_x = -F_n n_x - F_t t_x,  F_y = -F_n n_y - F_t t_y,  T = F_t Do/2
 * The printed Eqs. 50-52 exchange x and y inside the projections; that form
 * does not point along the radius, so docs/model.md 3 (and this code) does not use it.
 */
#include "model.h"

#include <math.h>

void st_contact_force(double k_p, double c_p, double mu_r, double beta, double r, double x, double y,
                      double xd, double yd, double phid, st_contact *c) {
  double rho = sqrt(x * x + y * y);
  c->delta = rho - beta;
  c->Fx = c->Fy = c->Fn = c->Ft = c->T = 0.0;
  if (!(c->delta > 0.0) || rho <= 0.0) return;
  double nx = x / rho, ny = y / rho, tx = -ny, ty = nx;
  double vn = xd * nx + yd * ny;
  double vr = xd * tx + yd * ty + r * phid;
  double Fn = k_p * c->delta + c_p * vn;
  if (Fn < 0.0) Fn = 0.0; /* the casing can push, not pull */
  double Ft = mu_r * (tanh(2.0 * vr) + 2.0 * vr / (1.0 + 4.0 * vr * vr)) * Fn;
  c->Fn = Fn;
  c->Ft = Ft;
  c->Fx = -Fn * nx - Ft * tx;
  c->Fy = -Fn * ny - Ft * ty;
  c->T = Ft * r;
}
