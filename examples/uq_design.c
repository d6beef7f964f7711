/*
 * uq_design.c -- the spread of a design's metrics under uncertain inputs.
 *
 * Shows: sidetrack_uq on a problem with [uncertain] parameters (fewer
 * samples set through the API), a run at the model's design, statistics
 * of a metric over the samples (sidetrack_uq_stat), and the problem's own
 * metrics of the design: the nominal values, then the statistics its
 * objective and constraints name (overcut_mm.p90 ...).
 *
 * Run:   ./example_uq_design problems/robust-min-overcut.ini 8
 *        (PROBLEM with [uncertain], SAMPLES)
 */
#include <sidetrack.h>

#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/robust-min-overcut.ini";
  long samples = argc > 2 ? atol(argv[2]) : 8;
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  sidetrack_uq uq = sidetrack_uq_create(pb); /* NULL without [uncertain] */
  if (!uq) {
    fprintf(stderr, "%s: no [uncertain] parameters\n", path);
    sidetrack_problem_destroy(pb);
    return 2;
  }
  sidetrack_uq_options o = *sidetrack_uq_options_of(uq); /* the problem's sampling and seed */
  o.samples = samples;
  sidetrack_uq_result res;
  if (sidetrack_uq_set_options(uq, &o) != SIDETRACK_OK || sidetrack_uq_run(uq, NULL, &res) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", sidetrack_uq_errmsg(uq));
    sidetrack_uq_destroy(uq);
    sidetrack_problem_destroy(pb);
    return 1;
  }
  printf("%zu samples of", res.nsamples);
  for (size_t k = sidetrack_problem_ndesign(pb); k < sidetrack_uq_nkeys(uq); k++)
    printf(" %s", sidetrack_uq_key(uq, k)); /* the design keys come first */
  printf(", %ld failed\n", res.failed_samples);

  int io = sidetrack_metric_index("overcut_mm");
  double mean, p10, p90;
  sidetrack_uq_stat(&res, (size_t)io, "mean", &mean);
  sidetrack_uq_stat(&res, (size_t)io, "p10", &p10);
  sidetrack_uq_stat(&res, (size_t)io, "p90", &p90);
  printf("overcut_mm: nominal %.4f, mean %.4f, p10 %.4f, p90 %.4f\n", res.nominal[io], mean, p10, p90);

  /* the problem's metrics: what a robust optimisation of it sees */
  size_t nm = sidetrack_problem_metric_count(pb);
  double *m = malloc(nm * sizeof *m);
  char reason[512];
  int code = 0;
  if (!m || sidetrack_uq_problem_metrics(uq, &res, m, reason, sizeof reason) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", m ? reason : "out of memory");
    code = 1;
  } else {
    for (size_t k = sidetrack_metric_count(); k < nm; k++)
      printf("  %-24s %.6g\n", sidetrack_problem_metric_name(pb, k), m[k]);
  }
  free(m);
  sidetrack_uq_destroy(uq);
  sidetrack_problem_destroy(pb);
  return code;
}
