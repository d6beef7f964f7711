/*
 * bench_accuracy -- the accuracy-budget study of the README ("Evaluation
 * speed"): for the paper case and seven varied designs, every reported
 * metric's relative error against a converged reference (rtol 1e-10,
 * atol 1e-14, Dormand-Prince) as a function of rtol, for each method.
 *
 *   bench_accuracy [-v] [-m erk|erk8|cvode] [RTOL...]   (default all methods, 1e-4 .. 1e-9)
 *
 * Prints one markdown table per method: for each rtol the worst relative
 * error of each metric over all designs, the worst design, the steps of the
 * paper case and its evaluation time. -v also prints every design's row.
 * The relative error of the clearance is taken on max(|clearance|, beta/10)
 * (beta = the nominal radial gap), so that a design whose clearance is
 * nearly zero is not charged a vanishing denominator.
 */
#define _POSIX_C_SOURCE 200809L
#include "base/base.h"
#include "sidetrack.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  const char *name;
  const char *sets; /* "key=value;key=value" in SI */
} design;

static const design designs[] = {
    {"paper", ""},
    {"short spacing", "tool.L2=0.25;tool.L3=0.25"},
    {"long spacing", "tool.L2=0.45;tool.L3=0.45"},
    {"widest body", "tool.outer_diameter=0.225"},
    {"slimmest body", "tool.outer_diameter=0.2"},
    {"casing contact", "tool.outer_diameter=0.2435"},
    {"high speed", "operation.speed=8;operation.wob=60000"},
    {"min-overcut optimum",
     "tool.L2=0.25;tool.L3=0.25;tool.outer_diameter=0.22311183214342337;tool.window_mill_diameter=0."
     "19250412430330624;operation.wob=60000;operation.speed=1.5"},
};
#define ND (int)(sizeof designs / sizeof designs[0])

#define NM 10
static const char *mnames[NM] = {"overcut",  "w1",         "w2",    "w3",    "clearance",
                                 "peak T_b", "stick-slip", "WOB 1", "WOB 2", "WOB 3"};

static void metrics(const sidetrack_result *r, double *v) {
  v[0] = r->metrics.overcut;
  v[1] = r->metrics.w1;
  v[2] = r->metrics.w2;
  v[3] = r->metrics.w3;
  v[4] = r->metrics.clearance;
  v[5] = r->metrics.peak_bit_torque;
  v[6] = r->metrics.stick_slip;
  for (int s = 0; s < 3; s++) v[7 + s] = r->stage[s].mean_wob;
}

static int setup(sidetrack_params *p, const design *d) {
  sidetrack_params_preset(p, "paper");
  char buf[512];
  snprintf(buf, sizeof buf, "%s", d->sets);
  char *save = NULL;
  for (char *kv = strtok_r(buf, ";", &save); kv; kv = strtok_r(NULL, ";", &save)) {
    char *eq = strchr(kv, '=');
    if (!eq) return -1;
    *eq = '\0';
    char msg[256];
    if (sidetrack_params_set(p, kv, eq + 1, msg, sizeof msg) != SIDETRACK_OK) {
      fprintf(stderr, "bench_accuracy: %s: %s\n", kv, msg);
      return -1;
    }
  }
  return 0;
}

static int run(sidetrack_sim sim, const sidetrack_params *p, double *v, long *steps, double *wall) {
  sidetrack_result r;
  double t0 = st_now();
  if (sidetrack_sim_run(sim, p, &r) != SIDETRACK_OK) {
    fprintf(stderr, "bench_accuracy: %s\n", sidetrack_sim_errmsg(sim));
    return -1;
  }
  *wall = st_now() - t0;
  metrics(&r, v);
  *steps = r.stage[0].steps + r.stage[1].steps + r.stage[2].steps;
  return 0;
}

int main(int argc, char **argv) {
  int verbose = 0, only = -1;
  double rt[16];
  int nr = 0;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "-v") == 0)
      verbose = 1;
    else if (strcmp(argv[i], "-m") == 0 && i + 1 < argc) {
      i++;
      only = strcmp(argv[i], "cvode") == 0  ? SIDETRACK_CVODE
             : strcmp(argv[i], "erk8") == 0 ? SIDETRACK_ERK8
                                            : SIDETRACK_ERK;
    } else if (nr < 16)
      rt[nr++] = atof(argv[i]);
  }
  if (nr == 0)
    for (int k = 4; k <= 9; k++) rt[nr++] = pow(10.0, -k);
  sidetrack_sim sim = sidetrack_sim_create();
  double ref[ND][NM], scale[ND][NM];
  for (int d = 0; d < ND; d++) {
    sidetrack_params p;
    if (setup(&p, &designs[d]) != 0) return 2;
    p.rtol = 1e-10;
    p.atol = 1e-14;
    p.max_steps = 2e7;
    long st;
    double w;
    if (run(sim, &p, ref[d], &st, &w) != 0) return 1;
    for (int j = 0; j < NM; j++) scale[d][j] = fabs(ref[d][j]);
    /* clearance: on the scale of the nominal gap when it is nearly closed */
    double beta = 0.5 * (p.Dc - p.Do) * 1e3;
    scale[d][4] = fmax(scale[d][4], 0.1 * fabs(beta));
    if (verbose) {
      printf("reference %-20s", designs[d].name);
      for (int j = 0; j < NM; j++) printf(" %s %.10g", mnames[j], ref[d][j]);
      printf("  (%ld steps)\n", st);
    }
  }
  const sidetrack_method meth[3] = {SIDETRACK_ERK, SIDETRACK_ERK8, SIDETRACK_CVODE};
  for (int m = 0; m < 3; m++) {
    if (only >= 0 && (int)meth[m] != only) continue;
    printf("\nmethod %s (relative error, worst over %d designs; atol 1e-12)\n\n",
           sidetrack_method_name(meth[m]), ND);
    printf("| rtol |");
    for (int j = 0; j < NM; j++) printf(" %s |", mnames[j]);
    printf(" worst | worst design | paper steps | paper ms |\n|---|");
    for (int j = 0; j < NM + 4; j++) printf("---|");
    printf("\n");
    for (int k = 0; k < nr; k++) {
      double worst[NM] = {0}, all = 0, pms = 0;
      long psteps = 0;
      int wd = 0;
      for (int d = 0; d < ND; d++) {
        sidetrack_params p;
        setup(&p, &designs[d]);
        p.method = meth[m];
        p.rtol = rt[k];
        double v[NM], w;
        long st;
        if (run(sim, &p, v, &st, &w) != 0) {
          printf("| %.0e | %s failed |\n", rt[k], designs[d].name);
          continue;
        }
        if (d == 0) {
          psteps = st;
          pms = w * 1e3;
        }
        if (verbose) printf("  %-20s rtol %.0e:", designs[d].name, rt[k]);
        for (int j = 0; j < NM; j++) {
          double e = scale[d][j] > 0 ? fabs(v[j] - ref[d][j]) / scale[d][j] : fabs(v[j]);
          if (verbose) printf(" %.1e", e);
          if (e > worst[j]) worst[j] = e;
          if (e > all) {
            all = e;
            wd = d;
          }
        }
        if (verbose) printf("\n");
      }
      printf("| %.0e |", rt[k]);
      for (int j = 0; j < NM; j++) printf(" %.1e |", worst[j]);
      printf(" **%.1e** | %s | %ld | %.1f |\n", all, designs[wd].name, psteps, pms);
      fflush(stdout);
    }
  }
  sidetrack_sim_destroy(sim);
  return 0;
}
