/*
 * beam.c -- beam theory of the tool body.
 *
 * 1. Lateral stiffness of the laterally free nodes (docs/model.md 2, baseline
 *    `beam`): the tool between the top (z = 0) and the tip node (z = S) is a
 *    pinned-pinned Euler-Bernoulli beam; the flexibility for a <= b is
 *        f(a, b) = (S - b) a (S^2 - (S - b)^2 - a^2) / (6 E I S),
 *    and K_lat = F^-1 (the same matrix for x and y). At the paper's geometry
 *    this is exactly the Hessian of Eq. 11, EI/L^3 [[300.52, -367.30],
 *    [-367.30, 534.26]], and one node at mid-span gives 48 EI/S^3 (Eq. 35).
 *
 * 2. The stage-3 static beam-column (docs/model.md 6, paper Sec. 3.3): clamped at
 *    z = 0, free at z = L, tip load F in +y, compression P, axial torque T
 *    (Greenhill coupling). With w = x + i y,
 *        EI w'' - i T w' + P w = P w(L) + i F (L - z),  w(0) = w'(0) = 0.
 *    The closed form of docs/model.md 6 (roots k = (T +- sqrt(T^2 + 4 EI P))/(2 EI))
 *    loses digits as P -> 0 and needs a separate limit at P = 0. Here the
 *    linear ODE is written as Y' = B Y for Y = (w, w', 1, z, c) with the
 *    constant c = w(L), so that Y(z) = exp(z B) Y(0) holds uniformly for all
 *    P >= 0 and T; w(L) then follows from one scalar linear equation,
 *        w(L) = E02(L) + E04(L) w(L).
 *    The complex 5x5 exponential is taken as a real 10x10 one (GSL, scaling
 *    and squaring). Tests compare it with the closed forms of docs/model.md 6.
 */
#include "model.h"

#include <complex.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <math.h>

static double flex(double S, double EI, double a, double b) {
  if (a > b) {
    double t = a;
    a = b;
    b = t;
  }
  return (S - b) * a * (S * S - (S - b) * (S - b) - a * a) / (6.0 * EI * S);
}

sidetrack_status sidetrack_lateral_stiffness(double EI, double S, int n, const double *z, double *K) {
  if (!(EI > 0) || !(S > 0) || !z || !K || n < 1 || n > 2) return SIDETRACK_EINVAL;
  for (int i = 0; i < n; i++)
    if (!(z[i] > 0 && z[i] < S)) return SIDETRACK_EDOMAIN;
  if (n == 1) {
    K[0] = 1.0 / flex(S, EI, z[0], z[0]);
    return SIDETRACK_OK;
  }
  double f11 = flex(S, EI, z[0], z[0]), f22 = flex(S, EI, z[1], z[1]);
  double f12 = flex(S, EI, z[0], z[1]);
  double det = f11 * f22 - f12 * f12;
  if (!(det > 0)) return SIDETRACK_EDOMAIN; /* coincident nodes */
  K[0] = f22 / det;
  K[1] = K[2] = -f12 / det;
  K[3] = f11 / det;
  return SIDETRACK_OK;
}

/* exp(z B) of the complex 5x5 B given by (Br, Bi); returns entries (0,2) and
 * (0,4) of the result. */
static int expm_entries(const double Br[25], const double Bi[25], double z, double complex *e02,
                        double complex *e04) {
  double a[100], ea[100];
  for (int i = 0; i < 5; i++)
    for (int j = 0; j < 5; j++) {
      double re = z * Br[5 * i + j], im = z * Bi[5 * i + j];
      a[10 * i + j] = re;
      a[10 * i + j + 5] = -im;
      a[10 * (i + 5) + j] = im;
      a[10 * (i + 5) + j + 5] = re;
    }
  gsl_matrix_view A = gsl_matrix_view_array(a, 10, 10);
  gsl_matrix_view EA = gsl_matrix_view_array(ea, 10, 10);
  if (gsl_linalg_exponential_ss(&A.matrix, &EA.matrix, GSL_PREC_DOUBLE) != 0) return -1;
  *e02 = ea[2] + I * ea[10 * 5 + 2];
  *e04 = ea[4] + I * ea[10 * 5 + 4];
  return 0;
}

sidetrack_status sidetrack_beam_column(double EI, double L, double P, double T, double F, size_t nz,
                                       const double *z, double *x, double *y) {
  if (!(EI > 0) || !(L > 0) || !(P >= 0) || !isfinite(P) || !isfinite(T) || !isfinite(F))
    return SIDETRACK_EINVAL;
  if (nz > 0 && (!z || !x || !y)) return SIDETRACK_EINVAL;
  /* B for Y = (w, w', 1, z, c): w'' = (-P w + i T w' + i F L - i F z + P c)/EI */
  double Br[25] = {0}, Bi[25] = {0};
  Br[0 * 5 + 1] = 1.0;
  Br[1 * 5 + 0] = -P / EI;
  Bi[1 * 5 + 1] = T / EI;
  Bi[1 * 5 + 2] = F * L / EI;
  Bi[1 * 5 + 3] = -F / EI;
  Br[1 * 5 + 4] = P / EI;
  Br[3 * 5 + 2] = 1.0;
  double complex e02, e04;
  if (expm_entries(Br, Bi, L, &e02, &e04) != 0) return SIDETRACK_ESOLVER;
  /* 1 - e04 is cos(kL) when T = 0: it vanishes at the cantilever's Euler
   * load P = pi^2 EI / (4 L^2); past it the static problem has no meaning. */
  if (!(creal(1.0 - e04) > 0.0)) return SIDETRACK_EDOMAIN;
  double complex wL = e02 / (1.0 - e04);
  if (!isfinite(creal(wL)) || !isfinite(cimag(wL))) return SIDETRACK_ENONFINITE;
  for (size_t k = 0; k < nz; k++) {
    if (!(z[k] >= 0 && z[k] <= L)) return SIDETRACK_EDOMAIN;
    double complex w;
    if (z[k] == L) {
      w = wL;
    } else {
      if (expm_entries(Br, Bi, z[k], &e02, &e04) != 0) return SIDETRACK_ESOLVER;
      w = e02 + e04 * wL;
    }
    x[k] = creal(w);
    y[k] = cimag(w);
  }
  return SIDETRACK_OK;
}
