/*
 * sweep_map.c -- an operating map with the sweep handle.
 *
 * Shows: a sweep in a few lines (sidetrack_sweep: create on a problem,
 * run, result), the grid of the problem's [sweep] section made coarser
 * through the API (the axes copied with fewer points), the operating window
 * of its [constraints] and the CSV writer the CLI uses.
 *
 * Run:   ./example_sweep_map problems/map-spacing.ini 3 map.csv
 *        (PROBLEM with [sweep], POINTS per axis, CSV output or - for none)
 */
#include <sidetrack.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/map-spacing.ini";
  int points = argc > 2 ? atoi(argv[2]) : 3;
  const char *csv = argc > 3 ? argv[3] : "-";
  char msg[1024];
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  sidetrack_sweep s = sidetrack_sweep_create(pb); /* the grid: the [sweep] axes */
  if (points >= 2) {                              /* the same axes with fewer points (as --grid would) */
    sidetrack_sweep_axis axes[SIDETRACK_MAX_AXES];
    size_t naxes = sidetrack_problem_nsweep(pb);
    for (size_t a = 0; a < naxes && a < SIDETRACK_MAX_AXES; a++) {
      axes[a] = *sidetrack_problem_sweep(pb, a);
      axes[a].n = points;
    }
    sidetrack_sweep_set_axes(s, naxes, axes);
  }
  if (sidetrack_sweep_run(s, NULL) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", sidetrack_sweep_errmsg(s));
    sidetrack_sweep_destroy(s);
    sidetrack_problem_destroy(pb);
    return 1;
  }
  const sidetrack_sweep_data *d = sidetrack_sweep_result(s);
  size_t ok = 0;
  for (size_t p = 0; p < d->npoints; p++) ok += d->status[p] == SIDETRACK_EVAL_OK;
  printf("%zu points over", d->npoints);
  for (size_t k = 0; k < d->nkeys; k++) printf(" %s", d->keys[k]);
  printf(", %zu ok\n", ok);

  /* the operating window: per value of the first axis, the feasible range
   * of the second (sidetrack_sweep_window_row) */
  sidetrack_sweep_window_row rows[64];
  size_t nrows = 0,
         nfeas = d->naxes && d->axes[0].n <= 64 ? sidetrack_sweep_window_of(s, NULL, rows, &nrows) : 0;
  printf("operating window: %zu of %zu points feasible\n", nfeas, d->npoints);
  for (size_t r = 0; r < nrows; r++) {
    if (d->naxes == 2)
      printf("  %s = %.4g:", d->keys[0], rows[r].value);
    else
      printf("  all:");
    printf(" %zu/%zu feasible", rows[r].feasible, rows[r].points);
    if (rows[r].feasible) printf(", %s %.4g to %.4g", d->keys[d->naxes - 1], rows[r].lower, rows[r].upper);
    printf("\n");
  }
  int code = 0;
  if (strcmp(csv, "-") != 0 && sidetrack_write_sweep_csv(csv, pb, d, msg, sizeof msg) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", msg);
    code = 2;
  }
  if (!code && ok != d->npoints) code = 1; /* a point failed */
  sidetrack_sweep_destroy(s);              /* d belongs to s */
  sidetrack_problem_destroy(pb);
  return code;
}
