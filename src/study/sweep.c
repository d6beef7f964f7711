/*
 * sweep.c -- the full-factorial grid of `sidetrack sweep` (the axis
 * grammar is spec/axis.c's, the metric list every study reports
 * spec/metric_name.c's).
 *
 * An axis is a numeric model key with LOWER < UPPER (SI) and N >= 2 points,
 * spaced linearly or, with `log`, geometrically (both bounds > 0). The grid
 * of several axes is their full factorial in row-major order: point p has
 * index j_a on axis a with p = ((j_0 n_1 + j_1) n_2 + j_2) ..., so the last
 * axis varies fastest (as C arrays and the JSON's "points"). The values are
 * computed from the index alone (never accumulated), so the ends are the
 * bounds exactly and a point's design is the same in every run.
 *
 * Evaluation goes through sidetrack_batch (batch.c); this file only makes
 * the rows.
 */
#define _POSIX_C_SOURCE 200809L
#include "study.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

double sidetrack_sweep_axis_value(const sidetrack_sweep_axis *ax, int j) {
  if (!ax || ax->n < 2 || j < 0 || j >= ax->n) return NAN;
  if (j == 0) return ax->lower;
  if (j == ax->n - 1) return ax->upper;
  double t = (double)j / (double)(ax->n - 1);
  if (ax->log) return ax->lower * pow(ax->upper / ax->lower, t);
  return ax->lower + t * (ax->upper - ax->lower);
}

sidetrack_status sidetrack_sweep_grid(size_t naxes, const sidetrack_sweep_axis *axes, size_t *npoints,
                                      double **designs, char *msg, size_t msglen) {
  if (!npoints || !designs || (naxes > 0 && !axes) || naxes == 0) {
    st_msg(msg, msglen, "a sweep needs at least one axis");
    return SIDETRACK_EINVAL;
  }
  *npoints = 0, *designs = NULL;
  double total = 1;
  for (size_t a = 0; a < naxes; a++) {
    if (axes[a].n < 2 || !(axes[a].lower < axes[a].upper) || (axes[a].log && !(axes[a].lower > 0))) {
      st_msg(msg, msglen, "%s: not a valid axis", axes[a].key);
      return SIDETRACK_EINVAL;
    }
    for (size_t b = 0; b < a; b++)
      if (strcmp(axes[a].key, axes[b].key) == 0) {
        st_msg(msg, msglen, "%s: swept twice", axes[a].key);
        return SIDETRACK_EINVAL;
      }
    total *= axes[a].n;
  }
  if (total > 1e7) {
    st_msg(msg, msglen, "%.0f grid points: more than 10 million", total);
    return SIDETRACK_EINVAL;
  }
  size_t n = (size_t)total;
  double *x = malloc(n * naxes * sizeof *x);
  if (!x) {
    st_msg(msg, msglen, "out of memory for %zu grid points", n);
    return SIDETRACK_ENOMEM;
  }
  for (size_t p = 0; p < n; p++) {
    if ((p & 0xffff) == 0 && sidetrack_interrupted()) { /* Ctrl-C while a 1e7-point grid is laid out */
      free(x);
      st_msg(msg, msglen, "interrupted while laying out %zu grid points", n);
      return SIDETRACK_EINTERRUPTED;
    }
    size_t rest = p;
    for (size_t a = naxes; a-- > 0;) { /* the last axis varies fastest */
      size_t na = (size_t)axes[a].n;
      x[p * naxes + a] = sidetrack_sweep_axis_value(&axes[a], (int)(rest % na));
      rest /= na;
    }
  }
  *npoints = n, *designs = x;
  return SIDETRACK_OK;
}
