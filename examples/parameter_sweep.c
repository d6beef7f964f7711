/*
 * parameter_sweep.c -- a parameter loop that writes CSV.
 *
 * Shows: changing one model value in SI between runs (sidetrack_params_set_si
 * on a copy of the problem's parameters), reusing one simulator for every
 * run, and writing a CSV with a header row: the design variable and a few
 * metrics (by name, so the columns follow the library's metric table).
 * This is the loop by hand, one simulator and one key; sweep_map.c runs
 * a grid of several keys on threads, with the operating window, through
 * the sweep handle (sidetrack_sweep).
 *
 * Run:   ./example_parameter_sweep problems/paper.ini tool.L2 0.25 0.45 5 > sweep.csv
 *        (KEY FROM TO N: N values of KEY from FROM to TO, SI units)
 */
#include <sidetrack.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  const char *key = argc > 2 ? argv[2] : "tool.L2";
  double from = argc > 3 ? atof(argv[3]) : 0.25, to = argc > 4 ? atof(argv[4]) : 0.45;
  int n = argc > 5 ? atoi(argv[5]) : 5;
  if (n < 2) n = 2;
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate_model(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  const char *cols[] = {"overcut_mm", "clearance_mm", "milling_time_h", "peak_bit_torque_Nm"};
  enum { NCOLS = sizeof cols / sizeof cols[0] };
  size_t nm = sidetrack_metric_count();
  double *m = malloc(nm * sizeof *m);
  sidetrack_sim sim = sidetrack_sim_create();
  if (!m || !sim) return 1;

  printf("%s", key);
  for (int c = 0; c < NCOLS; c++) printf(",%s", cols[c]);
  printf("\n");
  int failures = 0;
  for (int i = 0; i < n; i++) {
    sidetrack_params p = *sidetrack_problem_params(pb); /* a plain struct: copy and change */
    double x = from + (to - from) * i / (n - 1);
    char msg[256];
    sidetrack_result res;
    if (sidetrack_params_set_si(&p, key, x) != SIDETRACK_OK ||
        sidetrack_params_validate(&p, msg, sizeof msg) != SIDETRACK_OK) {
      fprintf(stderr, "%s = %g: not a valid value\n", key, x);
      failures++;
      continue;
    }
    if (sidetrack_sim_run(sim, &p, &res) != SIDETRACK_OK) {
      /* a failed design is data too: an empty row, and go on */
      fprintf(stderr, "%s = %g: %s\n", key, x, sidetrack_sim_errmsg(sim));
      printf("%.6g%s\n", x, ",,,,");
      failures++;
      continue;
    }
    sidetrack_metrics_vector(&res, m);
    printf("%.6g", x);
    for (int c = 0; c < NCOLS; c++) printf(",%.9g", m[sidetrack_metric_index(cols[c])]);
    printf("\n");
  }
  free(m);
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return failures ? 1 : 0;
}
