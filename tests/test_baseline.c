/*
 * test_baseline -- docs/model.md 7's "What moves the baseline's metrics" table and
 * its "Expected magnitudes", as a regression test against numbers that come
 * from an independent implementation of the baseline (docs/model.md), not from
 * files sidetrack wrote.
 *
 * Every row is a full three-stage evaluation of the paper case with one
 * value changed, at rtol 1e-8, atol 1e-12 set here (docs/model.md 8's defaults, so
 * the test holds whatever simulation.rtol defaults to). A metric passes when
 * it rounds to the digits printed in docs/model.md 7: |value - printed| <= half a
 * unit of the last printed digit.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <string.h>

#include "sidetrack.h"

typedef struct {
  const char *change; /* KEY=VALUE (problem-file syntax), NULL: the paper case */
  double overcut;     /* mm */
  int od;             /* its printed decimals */
  double clearance;   /* mm */
  int cd;
  double time; /* h */
  int td;
} row;

/* docs/model.md 7, row by row (a/b columns split into two rows) */
static const row table[] = {
    {NULL, 1.264, 3, 13.27, 2, 1.735, 3},
    {"tool.L2=250 mm", 1.025, 3, 13.46, 2, 1.735, 3},
    {"tool.L2=400 mm", 1.528, 3, 13.06, 2, 1.735, 3},
    {"tool.L3=250 mm", 1.115, 3, 13.44, 2, 1.735, 3},
    {"tool.L3=400 mm", 1.394, 3, 13.13, 2, 1.735, 3},
    {"tool.outer_diameter=200 mm", 1.354, 3, 21.16, 2, 1.735, 3},
    {"tool.outer_diameter=230 mm", 1.168, 3, 6.30, 2, 1.735, 3},
    {"operation.wob=15 kN", 1.2638, 4, 13.27, 2, 2.870, 3},
    {"operation.wob=45 kN", 1.2635, 4, 13.27, 2, 1.244, 3},
    {"operation.speed=2 rad/s", 1.262, 3, 13.27, 2, 2.065, 3},
    {"operation.speed=6 rad/s", 1.268, 3, 13.27, 2, 1.332, 3},
};

static void evaluate(const char *change, const char *change2, sidetrack_result *r) {
  sidetrack_params p;
  sidetrack_params_preset(&p, "paper");
  char msg[256];
  const char *ch[2] = {change, change2};
  for (int k = 0; k < 2; k++) {
    if (!ch[k]) continue;
    char key[64];
    const char *eq = strchr(ch[k], '=');
    assert_non_null(eq);
    snprintf(key, sizeof key, "%.*s", (int)(eq - ch[k]), ch[k]);
    if (sidetrack_params_set(&p, key, eq + 1, msg, sizeof msg) != SIDETRACK_OK)
      fail_msg("%s: %s", ch[k], msg);
  }
  p.rtol = 1e-8;
  p.atol = 1e-12;
  sidetrack_sim sim = sidetrack_sim_create();
  assert_non_null(sim);
  if (sidetrack_sim_run(sim, &p, r) != SIDETRACK_OK) fail_msg("%s: %s", change, sidetrack_sim_errmsg(sim));
  sidetrack_sim_destroy(sim);
}

static int printed(double value, double want, int decimals) {
  /* half a unit of the last printed digit, plus rounding of the decimal literal */
  return fabs(value - want) <= 0.5 * pow(10.0, -decimals) * (1 + 1e-9);
}

static void what_moves_the_metrics(void **state) {
  (void)state;
  int bad = 0;
  for (size_t i = 0; i < sizeof table / sizeof table[0]; i++) {
    const row *w = &table[i];
    sidetrack_result r;
    evaluate(w->change, NULL, &r);
    double oc = r.metrics.overcut * 1e3, cl = r.metrics.clearance * 1e3, tm = r.metrics.milling_time / 3600;
    int ok =
        printed(oc, w->overcut, w->od) && printed(cl, w->clearance, w->cd) && printed(tm, w->time, w->td);
    print_message("%-28s overcut %.6f (%.*f)  clearance %.5f (%.*f)  time %.5f (%.*f)  %s\n",
                  w->change ? w->change : "paper case", oc, w->od, w->overcut, cl, w->cd, w->clearance, tm,
                  w->td, w->time, ok ? "ok" : "DIFFERS");
    bad += !ok;
  }
  assert_int_equal(bad, 0);
}

/* docs/model.md 7's "Expected magnitudes for the baseline paper case": the printed
 * "about" values, to their printed digits (two significant figures unless
 * more are printed). */
static void expected_magnitudes(void **state) {
  (void)state;
  sidetrack_result r;
  evaluate(NULL, NULL, &r);
  const sidetrack_stage_result *s1 = &r.stage[0];
  print_message("w1 %.6f mm, w2 %.6f mm, w3 %.3e mm, tip speed %.1f .. %.1f rad/s, mean WOB %.1f N\n",
                r.metrics.w1 * 1e3, r.metrics.w2 * 1e3, r.metrics.w3 * 1e3, s1->tip_min_speed,
                s1->tip_max_speed, s1->mean_wob);
  assert_true(printed(r.metrics.w1 * 1e3, 1.0, 1));     /* "w1 is about 1.0 mm" */
  assert_true(printed(r.metrics.w2 * 1e3, 0.26, 2));    /* "w2 about 0.26 mm" */
  assert_true(r.metrics.w3 * 1e3 < 1e-6);               /* "w3 below 1e-6 mm with the auto loads" */
  assert_true(printed(s1->tip_min_speed, -1060.0, -1)); /* "between about -1060 */
  assert_true(printed(s1->tip_max_speed, 1170.0, -1));  /* and +1170 rad/s" */
  assert_true(printed(s1->mean_wob / 1e3, 8.8, 1));     /* "the mean WOB over 0.2 s is about 8.8 kN" */
  assert_true(printed(r.metrics.ideal_width * 1e3, 184.15, 2));
  assert_true(printed(r.metrics.final_width * 1e3, 185.4, 1)); /* "about 185.4 mm" */

  /* "about 3e-4 mm with the paper's printed 5 t and 130 kN m" */
  evaluate("stage3.wob=5 t", "stage3.torque=130 kN*m", &r);
  print_message("printed loads: w3 %.3e mm\n", r.metrics.w3 * 1e3);
  assert_true(printed(r.metrics.w3 * 1e3 * 1e4, 3.0, 0));

  /* "With no initial twist the lateral amplitudes fall to about 5e-5 mm" */
  evaluate("operation.initial_twist=0", NULL, &r);
  print_message("no twist: w1 %.3e mm, w2 %.3e mm\n", r.metrics.w1 * 1e3, r.metrics.w2 * 1e3);
  assert_true(printed(r.metrics.w1 * 1e3 * 1e5, 5.0, 0));
}

int main(void) {
  const struct CMUnitTest tests[] = {cmocka_unit_test(what_moves_the_metrics),
                                     cmocka_unit_test(expected_magnitudes)};
  return cmocka_run_group_tests(tests, NULL, NULL);
}
