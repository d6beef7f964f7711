/*
 * evaluate_design.c -- evaluate one design and print its metrics.
 *
 * Shows: the smallest complete use of the library. Load a problem file,
 * override a key the way `--set` does, run the three milling stages and the
 * window model (sidetrack_sim_run), and print every named metric, the same
 * names that objectives and constraints use ("overcut_mm", ...).
 *
 * Run:   ./example_evaluate_design problems/paper.ini "tool.L2=300 mm"
 * Build: in the main build (build/examples/), or against an installed
 *        sidetrack: cmake -S examples -B build-ex -DCMAKE_PREFIX_PATH=PREFIX
 */
#include <sidetrack.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/paper.ini";
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb) return 1;
  /* every call returns a sidetrack_status; the handle keeps a one-line
   * message naming the file, line and key */
  if (sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      (argc > 2 && sidetrack_problem_set(pb, argv[2]) != SIDETRACK_OK) ||
      sidetrack_problem_validate_model(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", sidetrack_problem_errmsg(pb));
    sidetrack_problem_destroy(pb);
    return 2;
  }
  const sidetrack_params *p = sidetrack_problem_params(pb); /* SI values */

  sidetrack_sim sim = sidetrack_sim_create(); /* one per thread; reusable */
  sidetrack_result res;
  sidetrack_status st = sim ? sidetrack_sim_run(sim, p, &res) : SIDETRACK_ENOMEM;
  if (st != SIDETRACK_OK) {
    fprintf(stderr, "%s: %s\n", path, sim ? sidetrack_sim_errmsg(sim) : sidetrack_strerror(st));
    sidetrack_sim_destroy(sim);
    sidetrack_problem_destroy(pb);
    return 1;
  }

  /* the metrics by name, in the units their names carry */
  size_t nm = sidetrack_metric_count();
  double *m = malloc(nm * sizeof *m);
  if (!m) return 1;
  sidetrack_metrics_vector(&res, m);
  printf("design: tool.L2 = %.4f m, tool.L3 = %.4f m\n", p->L2, p->L3);
  for (size_t i = 0; i < nm; i++) printf("  %-20s %14.6f\n", sidetrack_metric_name(i), m[i]);
  /* or the struct fields directly, SI */
  printf("overcut %.4f mm = w1 + w2 + w3 (%.4f + %.4f + %.2e mm)\n", res.metrics.overcut * 1e3,
         res.metrics.w1 * 1e3, res.metrics.w2 * 1e3, res.metrics.w3 * 1e3);
  free(m);
  sidetrack_sim_destroy(sim);
  sidetrack_problem_destroy(pb);
  return 0;
}
