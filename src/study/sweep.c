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
  double *x = sidetrack_malloc_big(n * naxes * sizeof *x);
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

/* ---------------------------------------------------- operating window */

double sidetrack_constraint_margin(const sidetrack_constraint *c, double v) {
  if (!c || isnan(v)) return NAN;
  return c->op == SIDETRACK_LE ? c->bound - v : v - c->bound;
}

int sidetrack_study_feasible(const sidetrack_problem pb, const double *metrics, double *margins) {
  size_t nc = sidetrack_problem_nconstraints(pb);
  if (nc == 0) return -1;
  int feasible = 1;
  for (size_t c = 0; c < nc; c++) {
    const sidetrack_constraint *con = sidetrack_problem_constraint(pb, c);
    int mi = sidetrack_study_metric_index(pb, con->metric);
    double m = mi >= 0 && metrics ? sidetrack_constraint_margin(con, metrics[mi]) : NAN;
    if (margins) margins[c] = m;
    if (!(m >= 0)) feasible = 0; /* NaN too */
  }
  return feasible;
}

size_t sidetrack_sweep_window(const sidetrack_problem pb, const sidetrack_sweep_data *d, int *feasible,
                              sidetrack_sweep_window_row *rows, size_t *nrows) {
  if (nrows) *nrows = 0;
  if (!pb || !d) return 0;
  size_t nm = sidetrack_study_metric_count(pb), count = 0;
  int assessed = sidetrack_problem_nconstraints(pb) > 0;
  for (size_t p = 0; p < d->npoints; p++) {
    int f = -1;
    if (assessed)
      f = d->status[p] == SIDETRACK_EVAL_OK ? sidetrack_study_feasible(pb, d->metrics + p * nm, NULL) : 0;
    if (feasible) feasible[p] = f;
    count += f == 1;
  }
  if (!assessed || d->naxes < 1 || d->naxes > 2 || !d->axes) return count;
  size_t nr = d->naxes == 1 ? 1 : (size_t)d->axes[0].n;
  size_t nper = d->naxes == 1 ? (size_t)d->axes[0].n : (size_t)d->axes[1].n;
  const sidetrack_sweep_axis *ranged = &d->axes[d->naxes - 1];
  if (nr * nper != d->npoints) return count;
  for (size_t r = 0; rows && r < nr; r++) {
    sidetrack_sweep_window_row w = {
        d->naxes == 1 ? NAN : sidetrack_sweep_axis_value(&d->axes[0], (int)r), nper, 0, NAN, NAN, 0};
    long first = -1, last = -1;
    for (size_t j = 0; j < nper; j++) {
      size_t p = r * nper + j;
      int f = d->status[p] == SIDETRACK_EVAL_OK ? sidetrack_study_feasible(pb, d->metrics + p * nm, NULL) : 0;
      if (f != 1) continue;
      if (first < 0) first = (long)j;
      last = (long)j;
      w.feasible++;
    }
    if (first >= 0) {
      w.lower = sidetrack_sweep_axis_value(ranged, (int)first);
      w.upper = sidetrack_sweep_axis_value(ranged, (int)last);
      w.gaps = (size_t)(last - first + 1) != w.feasible;
    }
    rows[r] = w;
  }
  if (nrows) *nrows = nr;
  return count;
}

int sidetrack_is_constant(double min, double max) {
  if (!isfinite(min) || !isfinite(max)) return 0;
  return max - min <= SIDETRACK_CONSTANT_RTOL * fmax(fabs(min), fabs(max));
}
