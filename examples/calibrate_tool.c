/*
 * calibrate_tool.c -- fit model parameters to field data.
 *
 * Shows: sidetrack_cal on a problem with [calibrate] data and
 * [parameters]: create (the data file is read and checked then), threads,
 * run, and the result: each parameter with its standard error and 95 %
 * interval, the fit's chi2 and any identifiability warning.
 *
 * Run:   ./example_calibrate_tool examples/calibrate-torsional.ini
 *        (any PROBLEM with [calibrate] and [parameters], e.g.
 *        problems/calibrate-damping.ini: three parameters, about a minute)
 */
#include <sidetrack.h>

#include <stdio.h>

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "examples/calibrate-torsional.ini";
  char msg[1024];
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate(pb) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  sidetrack_cal cal = NULL;
  if (sidetrack_cal_create(&cal, pb, msg, sizeof msg) != SIDETRACK_OK) { /* "FILE:LINE: COLUMN: reason" */
    fprintf(stderr, "%s\n", msg);
    sidetrack_problem_destroy(pb);
    return 2;
  }
  sidetrack_cal_set_jobs(cal, 0); /* one thread per core */
  sidetrack_cal_result res;
  if (sidetrack_cal_run(cal, &res) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", sidetrack_cal_errmsg(cal));
    sidetrack_cal_destroy(cal);
    sidetrack_problem_destroy(pb);
    return 1;
  }
  printf("%s after %d iterations, %ld simulations\n", res.status, res.iterations, res.evaluations);
  for (size_t i = 0; i < res.nparams; i++) {
    const sidetrack_cal_param *p = &res.params[i];
    printf("  %-20s %.6g +- %.3g (95 %%: %.6g to %.6g)%s\n", p->key, p->value, p->std_error, p->ci95[0],
           p->ci95[1], p->at_bound ? " at a bound" : "");
  }
  printf("chi2 %.4g over %ld degrees of freedom\n", res.chi2, res.dof);
  if (res.warnings[0]) printf("%s", res.warnings);
  int code = res.converged ? 0 : 1;
  sidetrack_cal_destroy(cal);
  sidetrack_problem_destroy(pb);
  return code;
}
