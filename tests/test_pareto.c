/*
 * test_pareto -- two-objective fronts: the non-dominated filter on hand-made
 * sets and against a brute-force reference, and sidetrack_pareto_run through
 * its real plumbing (problem file, sub-problems, NLopt, threads, rank split,
 * journal merge, plot) with the simulation replaced by closed-form metrics.
 *
 * Analytic problem: design u = tool.L2, v = tool.L3 in [0.2, 0.5] m, a =
 * (0.25, 0.25), b = (0.45, 0.45), p = (u, v):
 *   overcut_mm   = f1 = 1000 |p - a|^2   minimised
 *   clearance_mm = f2 = 1000 |p - b|^2   minimised (or -f2, maximised)
 * Both are convex with minima a and b, so the Pareto set is the segment ab:
 * p = a + t (b - a), t in [0, 1], f1 = 80 t^2, f2 = 80 (1 - t)^2, i.e. the
 * front is  sqrt(f1) + sqrt(f2) = sqrt(80). Off the segment, sqrt(f1) +
 * sqrt(f2) = sqrt(1000) (|p - a| + |p - b|) > sqrt(80) (triangle inequality),
 * and the excess is at most 2 sqrt(1000) dist(p, ab).
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <math.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sidetrack.h"
#include "test_ranks.h"

static char dir[256];

#define XTOL 1e-6 /* xtol_rel of the analytic problems: a fraction of each range */
#define RANGE 0.3 /* upper - lower of both design variables [m] */
#define SQRT80 8.94427190999915878564

/* ------------------------------------------------------------ problem */

typedef struct {
  const char *sense2;      /* "minimize" or "maximize" (clearance_mm = -f2) */
  double u0, v0;           /* start design */
  const char *constraints; /* lines of [constraints], or NULL */
  const char *optimiser;   /* extra [optimiser] lines, or NULL */
} spec;

static const char *write_problem(const char *name, const spec *s) {
  static char path[512];
  char cwd[256];
  if (!getcwd(cwd, sizeof cwd)) fail();
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fprintf(f,
          "[problem]\nbase = %s/problems/paper.ini\n"
          "[design]\ntool.L2 = 0.2, 0.5, %.17g\ntool.L3 = 0.2, 0.5, %.17g\n"
          "[objective]\novercut_mm = minimize\nclearance_mm = %s\n",
          cwd, s->u0 > 0 ? s->u0 : 0.3, s->v0 > 0 ? s->v0 : 0.4, s->sense2 ? s->sense2 : "minimize");
  if (s->constraints) fprintf(f, "[constraints]\n%s", s->constraints);
  fprintf(f, "[optimiser]\nalgorithm = cobyla\nmax_evaluations = 600\nxtol_rel = %g\nftol_rel = 0\n%s", XTOL,
          s->optimiser ? s->optimiser : "");
  fclose(f);
  return path;
}

static sidetrack_problem load(const char *path) {
  sidetrack_problem pb = sidetrack_problem_create();
  if (sidetrack_problem_load(pb, path) != SIDETRACK_OK || sidetrack_problem_validate(pb) != SIDETRACK_OK)
    fail_msg("%s", sidetrack_problem_errmsg(pb));
  return pb;
}

/* The evaluator runs on several threads at once (jobs > 1): atomic counter. */
typedef struct {
  _Atomic long calls;
  int negate;         /* clearance_mm = -f2 */
  double fail_radius; /* fail within this distance of (0.35, 0.35) (0: never) */
  int fail_all;
} analytic;

static sidetrack_status closed_form(void *ud, const sidetrack_params *p, double *m, long *steps, long *rhs,
                                    char *reason, size_t n) {
  analytic *a = ud;
  a->calls++;
  *steps = *rhs = 0;
  for (size_t i = 0; i < sidetrack_metric_count(); i++) m[i] = 0;
  double u = p->L2, v = p->L3;
  if (a->fail_all || (a->fail_radius > 0 && hypot(u - 0.35, v - 0.35) < a->fail_radius)) {
    snprintf(reason, n, "scripted failure at (%g, %g)", u, v);
    return SIDETRACK_ESOLVER;
  }
  double f1 = 1000 * ((u - 0.25) * (u - 0.25) + (v - 0.25) * (v - 0.25));
  double f2 = 1000 * ((u - 0.45) * (u - 0.45) + (v - 0.45) * (v - 0.45));
  m[sidetrack_metric_index("overcut_mm")] = f1;
  m[sidetrack_metric_index("clearance_mm")] = a->negate ? -f2 : f2;
  return SIDETRACK_OK;
}

static sidetrack_pareto_options options(sidetrack_pareto_method method, int points, int jobs) {
  sidetrack_pareto_options po;
  memset(&po, 0, sizeof po);
  po.method = method;
  po.points = points;
  po.jobs = jobs;
  po.rank = 0;
  po.nranks = 1;
  return po;
}

static int I1, I2; /* metric indices of overcut_mm and clearance_mm */

static double f1_of(const sidetrack_pareto_point *pt) { return pt->metrics[I1]; }
static double f2_of(const sidetrack_pareto_point *pt, int negate) {
  return negate ? -pt->metrics[I2] : pt->metrics[I2];
}

/* Distance of a design from the segment ab. */
static double off_segment(const double *x) {
  double t = ((x[0] - 0.25) * 0.2 + (x[1] - 0.25) * 0.2) / (2 * 0.2 * 0.2);
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  return hypot(x[0] - 0.25 - 0.2 * t, x[1] - 0.25 - 0.2 * t);
}

/* Everything a front must be, whatever its points: sorted by f1 ascending,
 * pairwise non-dominated, on or above the true front; returns the largest
 * excess sqrt(f1) + sqrt(f2) - sqrt(80). */
static double check_front_shape(const sidetrack_pareto_result *r, int negate) {
  assert_true(r->npoints >= 1);
  double worst = 0;
  for (size_t i = 0; i < r->npoints; i++) {
    const sidetrack_pareto_point *p = &r->front[i];
    assert_int_equal(p->ndesign, 2);
    double a = f1_of(p), b = f2_of(p, negate);
    assert_true(a >= 0 && b >= 0);
    double excess = sqrt(a) + sqrt(b) - SQRT80;
    assert_true(excess >= -1e-12); /* nothing beats the true front */
    /* the excess bound of the header, from the design's distance */
    assert_true(excess <= 2 * sqrt(1000) * off_segment(p->design) + 1e-12);
    if (excess > worst) worst = excess;
    if (i > 0) assert_true(f1_of(&r->front[i - 1]) < a); /* strictly: equal f1 is dominance */
    for (size_t k = 0; k < r->npoints; k++) {
      if (k == i) continue;
      double c = f1_of(&r->front[k]), d = f2_of(&r->front[k], negate);
      assert_false(c <= a && d <= b && (c < a || d < b));
    }
  }
  return worst;
}

/* ------------------------------------------------------- nondominated */

static const sidetrack_sense MINMIN[2] = {SIDETRACK_MINIMIZE, SIDETRACK_MINIMIZE};
static const sidetrack_sense MINMAX[2] = {SIDETRACK_MINIMIZE, SIDETRACK_MAXIMIZE};
static const sidetrack_sense MAXMIN[2] = {SIDETRACK_MAXIMIZE, SIDETRACK_MINIMIZE};
static const sidetrack_sense MAXMAX[2] = {SIDETRACK_MAXIMIZE, SIDETRACK_MAXIMIZE};

static void expect_keep(size_t n, const double *f1, const double *f2, const sidetrack_sense *sense,
                        const int *want) {
  int keep[64];
  size_t want_n = 0;
  for (size_t i = 0; i < n; i++) want_n += (size_t)want[i];
  assert_int_equal(sidetrack_nondominated(n, f1, f2, sense, keep), want_n);
  for (size_t i = 0; i < n; i++) {
    if (keep[i] != want[i])
      fail_msg("point %zu (%g, %g): keep %d, expected %d", i, f1[i], f2[i], keep[i], want[i]);
  }
}

static void nondominated_hand(void **state) {
  (void)state;
  /* min/min: (2,3) dominates (3,4); (2,3) twice: the first; (1,5) and (4,1) ends */
  {
    double f1[] = {1, 2, 3, 4, 2, 5, 1};
    double f2[] = {5, 3, 4, 1, 3, 5, 6};
    int want[] = {1, 1, 0, 1, 0, 0, 0}; /* (1,6): same f1 as (1,5), worse f2: weakly dominated */
    expect_keep(7, f1, f2, MINMIN, want);
  }
  /* min/max: lower f1 and higher f2 are better */
  {
    double f1[] = {1, 2, 3, 3, 0.5};
    double f2[] = {1, 3, 2, 3, 0.5};
    int want[] = {1, 1, 0, 0, 1};
    expect_keep(5, f1, f2, MINMAX, want);
  }
  /* max/min and max/max on the same points */
  {
    double f1[] = {1, 2, 3, 3, 0.5};
    double f2[] = {1, 3, 2, 3, 0.5};
    int want_maxmin[] = {1, 0, 1, 0, 1}; /* (1,1): nothing with f1 >= 1 has f2 <= 1 */
    int want_maxmax[] = {0, 0, 0, 1, 0};
    expect_keep(5, f1, f2, MAXMIN, want_maxmin);
    expect_keep(5, f1, f2, MAXMAX, want_maxmax);
  }
  /* duplicates kept once, the lowest index, also when the duplicate comes first */
  {
    double f1[] = {3, 1, 3, 1, 2};
    double f2[] = {1, 3, 1, 3, 2};
    int want[] = {1, 1, 0, 0, 1};
    expect_keep(5, f1, f2, MINMIN, want);
  }
  /* all equal: one point, the first */
  {
    double f1[] = {7, 7, 7, 7};
    double f2[] = {-2, -2, -2, -2};
    int want[] = {1, 0, 0, 0};
    for (int s = 0; s < 4; s++) {
      const sidetrack_sense *sense = s == 0 ? MINMIN : s == 1 ? MINMAX : s == 2 ? MAXMIN : MAXMAX;
      expect_keep(4, f1, f2, sense, want);
    }
  }
  /* a single point, and none */
  {
    double f1[] = {0.25}, f2[] = {-4};
    int want[] = {1};
    expect_keep(1, f1, f2, MINMAX, want);
    int keep[1] = {7};
    assert_int_equal(sidetrack_nondominated(0, f1, f2, MINMIN, keep), 0);
  }
  /* points on a line: a falling line is all front for min/min and max/max,
   * a rising one keeps only its lower (min/min) or upper (max/max) end */
  {
    double f1[9], down[9], up[9];
    for (int i = 0; i < 9; i++) f1[i] = 0.125 * i, down[i] = 10 - 0.5 * i, up[i] = 3 + 0.25 * i;
    int all[9] = {1, 1, 1, 1, 1, 1, 1, 1, 1}, first[9] = {1, 0, 0, 0, 0, 0, 0, 0, 0},
        last[9] = {0, 0, 0, 0, 0, 0, 0, 0, 1};
    expect_keep(9, f1, down, MINMIN, all);
    expect_keep(9, f1, down, MAXMAX, all);
    expect_keep(9, f1, down, MINMAX, first);
    expect_keep(9, f1, down, MAXMIN, last);
    expect_keep(9, f1, up, MINMIN, first);
    expect_keep(9, f1, up, MAXMAX, last);
    expect_keep(9, f1, up, MINMAX, all);
    expect_keep(9, f1, up, MAXMIN, all);
    /* a vertical and a horizontal line: only the best end */
    double c[9];
    for (int i = 0; i < 9; i++) c[i] = 1.5;
    expect_keep(9, c, up, MINMIN, first);
    expect_keep(9, up, c, MINMAX, first);
    expect_keep(9, up, c, MAXMAX, last);
  }
}

/* Reference: i is kept iff no j dominates it and no j < i equals it. */
static size_t brute_force(size_t n, const double *f1, const double *f2, const sidetrack_sense *sense,
                          int *keep) {
  size_t count = 0;
  for (size_t i = 0; i < n; i++) {
    int k = 1;
    for (size_t j = 0; j < n && k; j++) {
      if (j == i) continue;
      int better1 = sense[0] == SIDETRACK_MINIMIZE ? f1[j] < f1[i] : f1[j] > f1[i];
      int better2 = sense[1] == SIDETRACK_MINIMIZE ? f2[j] < f2[i] : f2[j] > f2[i];
      int eq1 = f1[j] == f1[i], eq2 = f2[j] == f2[i];
      if ((better1 || eq1) && (better2 || eq2) && (better1 || better2)) k = 0;
      if (eq1 && eq2 && j < i) k = 0;
    }
    keep[i] = k;
    count += (size_t)k;
  }
  return count;
}

static void nondominated_random(void **state) {
  (void)state;
  enum { N = 200 };
  double f1[N], f2[N];
  int keep[N], ref[N];
  uint64_t s = 0x5eedu;
  for (int round = 0; round < 3; round++) {
    for (int i = 0; i < N; i++) {
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      double x = (double)(s >> 11) * 0x1.0p-53;
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      double y = (double)(s >> 11) * 0x1.0p-53;
      if (round == 1) x = floor(8 * x) / 8, y = floor(8 * y) / 8; /* a grid: ties and duplicates */
      if (round == 2) y = 1 - x + 0.05 * y;                       /* a noisy falling line */
      f1[i] = x, f2[i] = y;
    }
    for (int sc = 0; sc < 4; sc++) {
      const sidetrack_sense *sense = sc == 0 ? MINMIN : sc == 1 ? MINMAX : sc == 2 ? MAXMIN : MAXMAX;
      size_t n = sidetrack_nondominated(N, f1, f2, sense, keep);
      size_t m = brute_force(N, f1, f2, sense, ref);
      print_message("round %d senses %d: %zu of %d non-dominated\n", round, sc, n, N);
      assert_int_equal(n, m);
      assert_true(n >= 1);
      assert_memory_equal(keep, ref, sizeof keep);
    }
  }
}

/* ------------------------------------------------------- analytic fronts */

static void print_front(const char *what, const sidetrack_pareto_result *r, int negate) {
  print_message(
      "%s: %zu front points of %zu feasible, %ld evaluations, knee %ld, %d sub-problems "
      "(%d failed)\n",
      what, r->npoints, r->nall, r->evaluations, r->knee, r->subproblems, r->subproblems_failed);
  for (size_t i = 0; i < r->npoints; i++) {
    const sidetrack_pareto_point *p = &r->front[i];
    double a = f1_of(p), b = f2_of(p, negate);
    print_message("  %3zu  u %.9f v %.9f  f1 %12.8f f2 %12.8f  excess %.3e  off %.3e\n", i, p->design[0],
                  p->design[1], a, b, sqrt(a) + sqrt(b) - SQRT80, off_segment(p->design));
  }
}

/* The analytic front: anchors, knee, points near the segment, and the
 * optimum of every interior sub-problem j = 1..N-2 (w = j/(N-1)):
 *   epsilon: f2 <= eps_j = f2(A2) + (f2(A1) - f2(A2)) w ~ 80 w, so the
 *            optimum has f2 = 80 w, f1 = (sqrt(80) - sqrt(80 w))^2;
 *   weighted: min w f1/80 + (1 - w) f2/80 on the segment: t = 1 - w,
 *            f2 = 80 w^2, f1 = 80 (1 - w)^2. */
static void check_analytic_method(const sidetrack_pareto_result *r, sidetrack_pareto_method method,
                                  int points, int negate);
static void check_analytic(const sidetrack_pareto_result *r, int points, int negate) {
  double worst = check_front_shape(r, negate);
  (void)worst;
  assert_true(r->npoints >= (size_t)points);
  /* the sub-problem optima converge to xtol: design error ~ XTOL * RANGE per
   * variable; allow 20 times that (COBYLA's xtol is a step size, not an error
   * bound), which bounds the excess at 2 sqrt(1000) * 20 XTOL RANGE sqrt(2) */
  double dtol = 20 * XTOL * RANGE * sqrt(2.0);
  double etol = 2 * sqrt(1000.0) * dtol;
  /* anchors: f1 ~ 0 at the first point, f2 ~ 0 at the last */
  const sidetrack_pareto_point *first = &r->front[0], *last = &r->front[r->npoints - 1];
  assert_true(f1_of(first) <= 1000 * dtol * dtol);
  assert_true(f2_of(last, negate) <= 1000 * dtol * dtol);
  assert_true(fabs(f2_of(first, negate) - 80) <= etol * SQRT80 * 2 + 1e-6);
  assert_true(fabs(f1_of(last) - 80) <= etol * SQRT80 * 2 + 1e-6);
  /* at least `points` of the front lie on the true front within etol */
  size_t on = 0;
  for (size_t i = 0; i < r->npoints; i++) {
    double excess = sqrt(f1_of(&r->front[i])) + sqrt(f2_of(&r->front[i], negate)) - SQRT80;
    if (excess <= etol) on++;
  }
  print_message("  %zu of %zu front points within %.2e of sqrt(f1) + sqrt(f2) = sqrt(80)\n", on, r->npoints,
                etol);
  assert_true(on >= (size_t)points);
  /* knee: by symmetry the point nearest t = 1/2 (f1 = f2 = 20) */
  assert_true(r->knee > 0 && (size_t)r->knee + 1 < r->npoints);
  const sidetrack_pareto_point *k = &r->front[r->knee];
  double t = sqrt(f1_of(k)) / (sqrt(f1_of(k)) + sqrt(f2_of(k, negate)));
  print_message("  knee %ld at t = %.4f (f1 %.4f, f2 %.4f)\n", r->knee, t, f1_of(k), f2_of(k, negate));
  assert_true(fabs(t - 0.5) <= 0.1);
  /* every feasible evaluation is listed, the front among them */
  assert_true(r->nall >= r->npoints && r->all_f1 && r->all_f2);
  assert_int_equal((long)r->nall, r->feasible_evaluations);
  assert_int_equal(r->nrecords, r->nall); /* no failures, no constraints */
  assert_int_equal(r->reclen, 1 + 2 + sidetrack_metric_count());
}

static void check_analytic_method(const sidetrack_pareto_result *r, sidetrack_pareto_method method,
                                  int points, int negate) {
  check_analytic(r, points, negate);
  double dtol = 20 * XTOL * RANGE * sqrt(2.0), etol = 2 * sqrt(1000.0) * dtol;
  for (int j = 1; j <= points - 2; j++) {
    double w = (double)j / (double)(points - 1);
    double want2 = method == SIDETRACK_PARETO_EPSILON ? 80 * w : 80 * w * w;
    double want1 = method == SIDETRACK_PARETO_EPSILON ? pow(SQRT80 - sqrt(want2), 2) : 80 * (1 - w) * (1 - w);
    /* f2 within what the design tolerance moves it: |grad f2| = 2 sqrt(1000 f2) */
    double tol2 = 2 * sqrt(1000 * 80.0) * dtol + 1e-6;
    int found = 0;
    for (size_t i = 0; i < r->npoints && !found; i++) {
      double a = f1_of(&r->front[i]), b = f2_of(&r->front[i], negate);
      found = fabs(b - want2) <= tol2 && fabs(a - want1) <= tol2 && sqrt(a) + sqrt(b) - SQRT80 <= etol;
    }
    if (!found)
      fail_msg("sub-problem %d (w = %.4f): no front point at f1 = %.6f, f2 = %.6f (+- %.2e)", j + 1, w, want1,
               want2, tol2);
  }
}

static sidetrack_status run_front(const char *path, const sidetrack_pareto_options *po, analytic *a,
                                  const char *journal, int resume, sidetrack_pareto_result *r, char *msg,
                                  size_t msglen) {
  sidetrack_problem pb = load(path);
  memset(r, 0, sizeof *r);
  msg[0] = '\0';
  sidetrack_status st = sidetrack_pareto_run(pb, po, journal, resume, closed_form, a, r, msg, msglen);
  sidetrack_problem_destroy(pb);
  return st;
}

static void analytic_epsilon(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("eps.ini", &s);
  sidetrack_pareto_options po = options(SIDETRACK_PARETO_EPSILON, 9, 1);
  analytic a = {0, 0, 0, 0};
  sidetrack_pareto_result r;
  char msg[512];
  sidetrack_status st = run_front(path, &po, &a, NULL, 0, &r, msg, sizeof msg);
  if (st != SIDETRACK_OK) fail_msg("%s", msg);
  print_front("epsilon", &r, 0);
  check_analytic_method(&r, po.method, po.points, 0);
  assert_int_equal(r.subproblems, 9);
  assert_int_equal(r.subproblems_failed, 0);
  assert_int_equal(r.failed_evaluations, 0);
  assert_int_equal(r.evaluations, a.calls);

  /* the plot of it: both files, no temporary left */
  sidetrack_problem pb = load(path);
  char base[400], png[420], svg[420];
  snprintf(base, sizeof base, "%s/front.png", dir);
  snprintf(png, sizeof png, "%s/front.png", dir);
  snprintf(svg, sizeof svg, "%s/front.svg", dir);
  assert_int_equal(sidetrack_write_pareto_plot(base, pb, &r, msg, sizeof msg), SIDETRACK_OK);
  struct stat sb;
  assert_int_equal(stat(png, &sb), 0);
  assert_true(sb.st_size > 1000);
  assert_int_equal(stat(svg, &sb), 0);
  assert_true(sb.st_size > 1000);
  if (getenv("SIDETRACK_KEEP_PLOT")) {
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "cp '%s' '%s' '%s'", png, svg, getenv("SIDETRACK_KEEP_PLOT"));
    if (system(cmd) != 0) print_message("could not keep the plot\n");
  }
  sidetrack_problem_destroy(pb);
  sidetrack_pareto_result_free(&r);
  sidetrack_pareto_result_free(&r); /* idempotent */
}

static void analytic_weighted(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("weighted.ini", &s);
  sidetrack_pareto_options po = options(SIDETRACK_PARETO_WEIGHTED, 9, 2);
  analytic a = {0, 0, 0, 0};
  sidetrack_pareto_result r;
  char msg[512];
  sidetrack_status st = run_front(path, &po, &a, NULL, 0, &r, msg, sizeof msg);
  if (st != SIDETRACK_OK) fail_msg("%s", msg);
  print_front("weighted", &r, 0);
  check_analytic_method(&r, po.method, po.points, 0);
  sidetrack_pareto_result_free(&r);
}

/* Maximising -f2 traces the mirrored front: the same designs, f2 negated. */
static void analytic_maximise(void **state) {
  (void)state;
  for (int m = 0; m < 2; m++) {
    sidetrack_pareto_method method = m ? SIDETRACK_PARETO_WEIGHTED : SIDETRACK_PARETO_EPSILON;
    spec smin = {"minimize", 0, 0, NULL, NULL}, smax = {"maximize", 0, 0, NULL, NULL};
    sidetrack_pareto_options po = options(method, 7, 1);
    analytic a = {0, 0, 0, 0}, b = {0, 1, 0, 0};
    sidetrack_pareto_result rmin, rmax;
    char msg[512];
    const char *path = write_problem("mirror-min.ini", &smin);
    assert_int_equal(run_front(path, &po, &a, NULL, 0, &rmin, msg, sizeof msg), SIDETRACK_OK);
    path = write_problem("mirror-max.ini", &smax);
    sidetrack_status st = run_front(path, &po, &b, NULL, 0, &rmax, msg, sizeof msg);
    if (st != SIDETRACK_OK) fail_msg("%s", msg);
    print_front(m ? "weighted, clearance maximised" : "epsilon, clearance maximised", &rmax, 1);
    check_analytic_method(&rmax, method, po.points, 1);
    /* clearance_mm = -f2 <= 0 rises along the front (f1 ascending) */
    for (size_t i = 1; i < rmax.npoints; i++)
      assert_true(rmax.front[i].metrics[I2] > rmax.front[i - 1].metrics[I2]);
    /* and the negation is exact all the way through (scaling, epsilon
     * bounds, weights): the very same designs */
    assert_int_equal(rmax.npoints, rmin.npoints);
    assert_int_equal(rmax.nall, rmin.nall);
    assert_int_equal(a.calls, b.calls);
    for (size_t i = 0; i < rmin.npoints; i++) {
      assert_memory_equal(rmax.front[i].design, rmin.front[i].design, 2 * sizeof(double));
      assert_true(rmax.front[i].metrics[I1] == rmin.front[i].metrics[I1]);
      assert_true(rmax.front[i].metrics[I2] == -rmin.front[i].metrics[I2]);
    }
    assert_true(labs(rmax.knee - rmin.knee) <= 1);
    sidetrack_pareto_result_free(&rmin);
    sidetrack_pareto_result_free(&rmax);
  }
}

/* ------------------------------------------------------- reproducibility */

static void expect_same_front(const sidetrack_pareto_result *x, const sidetrack_pareto_result *y) {
  size_t nm = sidetrack_metric_count();
  assert_int_equal(x->npoints, y->npoints);
  for (size_t i = 0; i < x->npoints; i++) {
    assert_int_equal(x->front[i].ndesign, y->front[i].ndesign);
    assert_memory_equal(x->front[i].design, y->front[i].design, x->front[i].ndesign * sizeof(double));
    assert_memory_equal(x->front[i].metrics, y->front[i].metrics, nm * sizeof(double));
  }
  assert_int_equal(x->knee, y->knee);
  assert_int_equal(x->nall, y->nall);
  assert_memory_equal(x->all_f1, y->all_f1, x->nall * sizeof(double));
  assert_memory_equal(x->all_f2, y->all_f2, x->nall * sizeof(double));
  assert_int_equal(x->nrecords, y->nrecords);
  assert_memory_equal(x->records, y->records, x->nrecords * x->reclen * sizeof(double));
}

static void serial_threads(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("threads.ini", &s);
  for (int m = 0; m < 2; m++) {
    sidetrack_pareto_method method = m ? SIDETRACK_PARETO_WEIGHTED : SIDETRACK_PARETO_EPSILON;
    sidetrack_pareto_options p1 = options(method, 8, 1), p2 = options(method, 8, 2),
                             p4 = options(method, 8, 4);
    analytic a = {0, 0, 0, 0}, b = {0, 0, 0, 0}, c = {0, 0, 0, 0};
    sidetrack_pareto_result r1, r2, r4;
    char msg[512];
    assert_int_equal(run_front(path, &p1, &a, NULL, 0, &r1, msg, sizeof msg), SIDETRACK_OK);
    assert_int_equal(run_front(path, &p2, &b, NULL, 0, &r2, msg, sizeof msg), SIDETRACK_OK);
    assert_int_equal(run_front(path, &p4, &c, NULL, 0, &r4, msg, sizeof msg), SIDETRACK_OK);
    expect_same_front(&r1, &r2);
    expect_same_front(&r1, &r4);
    assert_int_equal(r1.evaluations, r2.evaluations);
    assert_int_equal(a.calls, b.calls);
    /* with a shared journal too: the threads answer each other's designs
     * from it, the front does not change */
    char jpath[400];
    snprintf(jpath, sizeof jpath, "%s/threads-%d.sqlite", dir, m);
    sidetrack_pareto_result rj;
    analytic d = {0, 0, 0, 0};
    assert_int_equal(run_front(path, &p2, &d, jpath, 0, &rj, msg, sizeof msg), SIDETRACK_OK);
    expect_same_front(&r1, &rj);
    sidetrack_pareto_result_free(&r1);
    sidetrack_pareto_result_free(&r2);
    sidetrack_pareto_result_free(&r4);
    sidetrack_pareto_result_free(&rj);
  }
}

/* Rank split: each rank runs the anchors and its share of the sub-problems;
 * the union of their records rebuilds the serial front exactly, and the
 * ranks' journals merge into one holding every distinct design. */
static void rank_split(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("ranks.ini", &s);
  for (int m = 0; m < 2; m++) {
    sidetrack_pareto_method method = m ? SIDETRACK_PARETO_WEIGHTED : SIDETRACK_PARETO_EPSILON;
    sidetrack_pareto_options po = options(method, 9, 1);
    analytic a = {0, 0, 0, 0};
    sidetrack_pareto_result serial, part[3];
    char msg[512];
    assert_int_equal(run_front(path, &po, &a, NULL, 0, &serial, msg, sizeof msg), SIDETRACK_OK);
    for (int nranks = 2; nranks <= 3; nranks++) {
      char jpath[400];
      snprintf(jpath, sizeof jpath, "%s/ranks-%d-%d.sqlite", dir, m, nranks);
      size_t total = 0, reclen = 0;
      int subproblems = 0;
      for (int rank = 0; rank < nranks; rank++) {
        sidetrack_pareto_options pr = po;
        pr.rank = rank, pr.nranks = nranks;
        pr.jobs = nranks == 2 ? 1 : 2; /* ranks with threads too */
        analytic b = {0, 0, 0, 0};
        sidetrack_status st = run_front(path, &pr, &b, jpath, 0, &part[rank], msg, sizeof msg);
        if (st != SIDETRACK_OK) fail_msg("rank %d/%d: %s", rank, nranks, msg);
        total += part[rank].nrecords;
        reclen = part[rank].reclen;
        subproblems += part[rank].subproblems - 2;
      }
      assert_int_equal(subproblems, po.points - 2); /* the interior ones, each once */
      double *buf = malloc((total + 1) * reclen * sizeof *buf), *p = buf;
      assert_non_null(buf);
      for (int rank = 0; rank < nranks; rank++) {
        memcpy(p, part[rank].records, part[rank].nrecords * reclen * sizeof *buf);
        p += part[rank].nrecords * reclen;
      }
      sidetrack_problem pb = load(path);
      sidetrack_pareto_result merged;
      memset(&merged, 0, sizeof merged);
      assert_int_equal(sidetrack_pareto_from_records(pb, buf, total, reclen, &merged), SIDETRACK_OK);
      expect_same_front(&serial, &merged);
      /* the same through the journals: rank 0 imports FILE.rankN */
      const char *keys[2] = {"tool.L2", "tool.L3"};
      sidetrack_journal j;
      assert_int_equal(
          sidetrack_journal_open(&j, jpath, sidetrack_problem_digest(pb), 2, keys, 0, 1, msg, sizeof msg),
          SIDETRACK_OK);
      for (int rank = 1; rank < nranks; rank++) {
        char other[420];
        long n = -1;
        snprintf(other, sizeof other, "%s.rank%d", jpath, rank);
        if (sidetrack_journal_import(j, other, &n) != SIDETRACK_OK)
          fail_msg("%s", sidetrack_journal_errmsg(j));
        assert_true(n > 0);
      }
      /* one row per distinct design; with threads, two sub-problems may
       * evaluate one design at the same moment and both append it */
      if (nranks == 2) assert_int_equal(sidetrack_journal_count(j), (long)serial.nrecords);
      assert_true(sidetrack_journal_count(j) >= (long)serial.nrecords);
      for (size_t i = 0; i < serial.nrecords; i++) {
        const double *rec = serial.records + i * serial.reclen;
        double mv[32];
        assert_int_equal(sidetrack_journal_lookup(j, rec + 1, mv, NULL, NULL, NULL, 0, NULL, NULL, NULL), 1);
        assert_memory_equal(mv, rec + 3, sidetrack_metric_count() * sizeof(double));
      }
      sidetrack_journal_close(j);
      sidetrack_pareto_result_free(&merged);
      sidetrack_problem_destroy(pb);
      free(buf);
      for (int rank = 0; rank < nranks; rank++) sidetrack_pareto_result_free(&part[rank]);
    }
    sidetrack_pareto_result_free(&serial);
  }
}

/* ------------------------------------------------------------- failures */

static void failures(void **state) {
  (void)state;
  char msg[512];
  sidetrack_pareto_result r;
  sidetrack_pareto_options po = options(SIDETRACK_PARETO_EPSILON, 7, 1);

  /* every simulation fails: no anchor, a clear error */
  spec s = {"minimize", 0, 0, NULL, "max_consecutive_failures = 5\n"};
  const char *path = write_problem("fail-all.ini", &s);
  analytic a = {0, 0, 0, 1};
  assert_int_equal(run_front(path, &po, &a, NULL, 0, &r, msg, sizeof msg), SIDETRACK_ESOLVER);
  print_message("all failing: %s\n", msg);
  assert_non_null(strstr(msg, "has no feasible design"));
  assert_null(strchr(msg, '\n'));
  assert_int_equal(r.npoints, 0);
  sidetrack_pareto_result_free(&r);

  /* infeasible everywhere (a constraint no design meets): the same */
  spec si = {"minimize", 0, 0, "stick_slip >= 1\n", NULL};
  path = write_problem("infeasible.ini", &si);
  analytic b = {0, 0, 0, 0};
  assert_int_equal(run_front(path, &po, &b, NULL, 0, &r, msg, sizeof msg), SIDETRACK_ESOLVER);
  print_message("infeasible: %s\n", msg);
  assert_non_null(strstr(msg, "the single-objective optimum of overcut_mm has no feasible design"));
  assert_non_null(strstr(msg, "infeasible.ini"));
  sidetrack_pareto_result_free(&r);

  /* sub-problems whose starts lie in a failing disk around the middle of
   * the segment: counted, the front is still built from the rest */
  spec sd = {"minimize", 0.45, 0.2, NULL, "max_consecutive_failures = 3\n"};
  path = write_problem("fail-middle.ini", &sd);
  analytic c = {0, 0, 0.1, 0};
  po.points = 9;
  sidetrack_status st = run_front(path, &po, &c, NULL, 0, &r, msg, sizeof msg);
  if (st != SIDETRACK_OK) fail_msg("%s", msg);
  print_front("failing middle", &r, 0);
  assert_true(r.subproblems_failed >= 1);
  assert_true(r.failed_evaluations > 0);
  assert_true(r.nrecords > r.nall); /* failed designs are records, not feasible points */
  check_front_shape(&r, 0);
  for (size_t i = 0; i < r.npoints; i++)
    assert_true(hypot(r.front[i].design[0] - 0.35, r.front[i].design[1] - 0.35) >= 0.1);
  sidetrack_pareto_result_free(&r);

  /* bad requests */
  spec sok = {"minimize", 0, 0, NULL, NULL};
  path = write_problem("ok.ini", &sok);
  analytic d = {0, 0, 0, 0};
  sidetrack_pareto_options bad = options(SIDETRACK_PARETO_EPSILON, 1, 1);
  assert_int_equal(run_front(path, &bad, &d, NULL, 0, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "--points: 1 is outside 2..1000"));
  bad = options(SIDETRACK_PARETO_EPSILON, 5, 1);
  bad.rank = 2, bad.nranks = 2;
  assert_int_equal(run_front(path, &bad, &d, NULL, 0, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  print_message("rank 2 of 2: %s\n", msg);
  assert_non_null(strstr(msg, "rank"));
  assert_int_equal(d.calls, 0);
  /* a single objective is no Pareto problem */
  char one[400];
  snprintf(one, sizeof one, "%s/one.ini", dir);
  FILE *f = fopen(one, "w");
  assert_non_null(f);
  char cwd[256];
  assert_non_null(getcwd(cwd, sizeof cwd));
  fprintf(f,
          "[problem]\nbase = %s/problems/paper.ini\n[design]\ntool.L2 = 0.2, 0.5\n"
          "[objective]\novercut_mm = minimize\n",
          cwd);
  fclose(f);
  assert_int_equal(run_front(one, &po, &d, NULL, 0, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "two [objective] lines"));
  /* a journal of another problem is refused before anything runs */
  char jpath[400];
  snprintf(jpath, sizeof jpath, "%s/other-problem.sqlite", dir);
  {
    sidetrack_journal j;
    const char *keys[2] = {"tool.L2", "tool.L3"};
    assert_int_equal(sidetrack_journal_open(&j, jpath, "0123456789abcdef", 2, keys, 0, 0, msg, sizeof msg),
                     SIDETRACK_OK);
    sidetrack_journal_close(j);
  }
  assert_int_equal(run_front(path, &po, &d, jpath, 1, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "another problem"));
  assert_int_equal(d.calls, 0);
}

/* The most constraints a problem may have: the epsilon method adds one to
 * every interior sub-problem; that must not be dropped silently. */
static void constraint_limit(void **state) {
  (void)state;
  static const char *const metrics[] = {"w1_mm",          "w2_mm",       "w3_mm",           "ideal_width_mm",
                                        "final_width_mm", "rop_m_per_h", "window_length_m", "stick_slip"};
  char lines[2048] = "";
  for (size_t i = 0; i < 8; i++) {
    char l[128];
    snprintf(l, sizeof l, "%s >= -1\n%s <= 1\n", metrics[i], metrics[i]);
    strcat(lines, l);
  }
  spec s = {"minimize", 0, 0, lines, NULL};
  const char *path = write_problem("sixteen.ini", &s);
  sidetrack_problem pb = load(path);
  assert_int_equal(sidetrack_problem_nconstraints(pb), 16);
  sidetrack_problem_destroy(pb);
  sidetrack_pareto_options po = options(SIDETRACK_PARETO_EPSILON, 7, 1);
  analytic a = {0, 0, 0, 0};
  sidetrack_pareto_result r;
  char msg[512];
  sidetrack_status st = run_front(path, &po, &a, NULL, 0, &r, msg, sizeof msg);
  print_message("16 constraints, epsilon: %s\n", msg);
  /* refused up front, before any evaluation (it used to run with the bound
   * dropped: every interior sub-problem then minimised overcut_mm alone) */
  assert_int_equal(st, SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "one more constraint than the problem's 16"));
  assert_non_null(strstr(msg, "weighted"));
  assert_null(strchr(msg, '\n'));
  assert_int_equal(a.calls, 0);
  sidetrack_pareto_result_free(&r);
  /* the weighted method adds none: it runs */
  po.method = SIDETRACK_PARETO_WEIGHTED;
  analytic b = {0, 0, 0, 0};
  st = run_front(path, &po, &b, NULL, 0, &r, msg, sizeof msg);
  if (st != SIDETRACK_OK) fail_msg("%s", msg);
  check_analytic_method(&r, po.method, po.points, 0);
  sidetrack_pareto_result_free(&r);
}

/* ------------------------------------------------------------------ plot */

static void plot_files(void **state) {
  (void)state;
  /* a small hand-made result: the plot takes what it is given */
  size_t nm = sidetrack_metric_count();
  spec s = {"maximize", 0, 0, NULL, NULL};
  const char *path = write_problem("plot.ini", &s);
  sidetrack_problem pb = load(path);
  sidetrack_pareto_result r;
  memset(&r, 0, sizeof r);
  enum { NF = 5, NA = 40 };
  sidetrack_pareto_point pts[NF];
  double store[NF][2 + 32], all1[NA], all2[NA];
  for (size_t i = 0; i < NF; i++) {
    double t = (double)i / (NF - 1);
    memset(store[i], 0, sizeof store[i]);
    store[i][0] = 0.25 + 0.2 * t, store[i][1] = 0.25 + 0.2 * t;
    store[i][2 + I1] = 80 * t * t;
    store[i][2 + I2] = -80 * (1 - t) * (1 - t);
    pts[i] = (sidetrack_pareto_point){2, store[i], store[i] + 2, 1};
  }
  for (size_t i = 0; i < NA; i++) {
    double t = (double)(i % 10) / 9, d = 0.01 * (double)(i / 10);
    all1[i] = 1000 * (pow(0.2 * t + d, 2) + pow(0.2 * t, 2));
    all2[i] = -1000 * (pow(0.2 * (1 - t) + d, 2) + pow(0.2 * (1 - t), 2)); /* behind the front */
  }
  (void)nm;
  r.npoints = NF, r.front = pts, r.nall = NA, r.all_f1 = all1, r.all_f2 = all2, r.knee = 2;
  char msg[512], p[400], q[420];
  /* no extension: PATH.png and PATH.svg */
  snprintf(p, sizeof p, "%s/plain", dir);
  assert_int_equal(sidetrack_write_pareto_plot(p, pb, &r, msg, sizeof msg), SIDETRACK_OK);
  struct stat sb;
  snprintf(q, sizeof q, "%s/plain.png", dir);
  assert_int_equal(stat(q, &sb), 0);
  snprintf(q, sizeof q, "%s/plain.svg", dir);
  assert_int_equal(stat(q, &sb), 0);
  /* .svg given: the same pair, no plain.svg.png */
  snprintf(p, sizeof p, "%s/given.svg", dir);
  assert_int_equal(sidetrack_write_pareto_plot(p, pb, &r, msg, sizeof msg), SIDETRACK_OK);
  snprintf(q, sizeof q, "%s/given.png", dir);
  assert_int_equal(stat(q, &sb), 0);
  snprintf(q, sizeof q, "%s/given.svg.png", dir);
  assert_int_not_equal(stat(q, &sb), 0);
  /* an SVG document (the cairo driver draws text as glyph paths) */
  snprintf(q, sizeof q, "%s/given.svg", dir);
  FILE *f = fopen(q, "r");
  assert_non_null(f);
  char head[256] = "";
  size_t got = fread(head, 1, sizeof head - 1, f);
  head[got] = '\0';
  fclose(f);
  assert_true(strncmp(head, "<?xml", 5) == 0 && strstr(head, "<svg") != NULL);
  /* no temporary file left beside the figures */
  DIR *dp = opendir(dir);
  assert_non_null(dp);
  int ntmp = 0;
  for (struct dirent *e; (e = readdir(dp));) ntmp += strstr(e->d_name, ".tmp.") != NULL;
  closedir(dp);
  assert_int_equal(ntmp, 0);
  /* one front point, no knee, no cloud */
  r.npoints = 1, r.nall = 0, r.knee = -1;
  snprintf(p, sizeof p, "%s/single", dir);
  assert_int_equal(sidetrack_write_pareto_plot(p, pb, &r, msg, sizeof msg), SIDETRACK_OK);
  if (getenv("SIDETRACK_KEEP_PLOT")) {
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "cp '%s/given.png' '%s/mirror.png'", dir, getenv("SIDETRACK_KEEP_PLOT"));
    if (system(cmd) != 0) print_message("could not keep the plot\n");
    snprintf(cmd, sizeof cmd, "cp '%s/single.png' '%s/single.png'", dir, getenv("SIDETRACK_KEEP_PLOT"));
    if (system(cmd) != 0) print_message("could not keep the plot\n");
  }
  /* nothing at all: refused */
  r.npoints = 0;
  assert_int_equal(sidetrack_write_pareto_plot(p, pb, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "nothing to plot"));
  /* a directory that does not exist: EIO naming the file, nothing left */
  r.npoints = NF;
  snprintf(p, sizeof p, "%s/no/such/dir/front", dir);
  assert_int_equal(sidetrack_write_pareto_plot(p, pb, &r, msg, sizeof msg), SIDETRACK_EIO);
  assert_non_null(strstr(msg, "front.png"));
  assert_int_equal(sidetrack_write_pareto_plot(NULL, pb, &r, msg, sizeof msg), SIDETRACK_EINVAL);
  sidetrack_problem_destroy(pb);
}

static int setup(void **state) {
  (void)state;
  I1 = sidetrack_metric_index("overcut_mm");
  I2 = sidetrack_metric_index("clearance_mm");
  snprintf(dir, sizeof dir, "/tmp/st_pareto_XXXXXX");
  return mkdtemp(dir) ? 0 : -1;
}

/* ------------------------------------------------------- epsilon thinning */

/* Every dropped point lies within one box (eps = resolution * range, each
 * objective) of a kept point that is at least as good up to eps; no two kept
 * points other than the fixed ones share a box or box-dominate each other. */
static void check_thin(size_t n, const double *f1, const double *f2, const sidetrack_sense sense[2],
                       const int *always, double res, const int *keep) {
  double s1 = sense[0] == SIDETRACK_MAXIMIZE ? -1 : 1, s2 = sense[1] == SIDETRACK_MAXIMIZE ? -1 : 1;
  double lo1 = INFINITY, hi1 = -INFINITY, lo2 = INFINITY, hi2 = -INFINITY;
  for (size_t i = 0; i < n; i++) {
    lo1 = fmin(lo1, s1 * f1[i]), hi1 = fmax(hi1, s1 * f1[i]);
    lo2 = fmin(lo2, s2 * f2[i]), hi2 = fmax(hi2, s2 * f2[i]);
  }
  double e1 = res * (hi1 - lo1), e2 = res * (hi2 - lo2);
  for (size_t i = 0; i < n; i++) {
    if (always && always[i]) assert_int_equal(keep[i], 1);
    if (s1 * f1[i] == lo1 || s2 * f2[i] == lo2) assert_int_equal(keep[i], 1); /* the ends */
    if (keep[i]) continue;
    int covered = 0;
    for (size_t j = 0; j < n && !covered; j++)
      covered = keep[j] && s1 * f1[j] < s1 * f1[i] + e1 && s2 * f2[j] < s2 * f2[i] + e2;
    if (!covered)
      fail_msg("dropped point %zu (%g, %g) has no kept point within (%g, %g)", i, f1[i], f2[i], e1, e2);
  }
}

/* A hand-worked set on f2 = 1 - f1, both minimised, resolution 1/8 (exact in
 * binary, range 1 in both: 8 boxes of 0.125 each way, the range's worst end
 * in the last box):
 *   f1      0      0.0625  0.09375  0.5    0.53125  1
 *   box     (0,7)  (0,7)   (0,7)    (4,4)  (4,3)    (7,0)
 * 0 is the end of objective 1 (always kept) and wins its box over 0.0625 and
 * 0.09375; (4,3) box-dominates (4,4), so 0.5 goes unless it is a
 * sub-problem optimum. */
static void epsilon_thin_hand(void **state) {
  (void)state;
  const double x[6] = {0, 0.0625, 0.09375, 0.5, 0.53125, 1};
  double f1[6], f2[6], g1[6], g2[6];
  for (int i = 0; i < 6; i++) f1[i] = x[i], f2[i] = 1 - x[i], g1[i] = -f1[i], g2[i] = -f2[i];
  int keep[6];
  const sidetrack_sense mm[2] = {SIDETRACK_MINIMIZE, SIDETRACK_MINIMIZE};
  assert_int_equal(sidetrack_epsilon_thin(6, f1, f2, mm, NULL, 0.125, keep), 3);
  const int want[6] = {1, 0, 0, 0, 1, 1};
  for (int i = 0; i < 6; i++) assert_int_equal(keep[i], want[i]);
  check_thin(6, f1, f2, mm, NULL, 0.125, keep);
  /* the optimum at 0.5 stays */
  const int always[6] = {0, 0, 0, 1, 0, 0};
  assert_int_equal(sidetrack_epsilon_thin(6, f1, f2, mm, always, 0.125, keep), 4);
  assert_int_equal(keep[3], 1);
  assert_int_equal(keep[2], 0);
  /* an optimum is kept in the end's box; the plain points there go */
  const int always2[6] = {0, 0, 1, 0, 0, 0};
  assert_int_equal(sidetrack_epsilon_thin(6, f1, f2, mm, always2, 0.125, keep), 4);
  assert_int_equal(keep[1], 0);
  assert_int_equal(keep[2], 1);
  /* without an end in the box, the point nearer its best corner wins:
   * 0.3125 (box (2,5), offsets (0.5, 0.5), 0.707) over 0.34375 ((2,5),
   * (0.75, 0.25), 0.791) */
  double c1[4] = {0, 0.3125, 0.34375, 1}, c2[4] = {1, 0.6875, 0.65625, 0};
  int kc[4];
  assert_int_equal(sidetrack_epsilon_thin(4, c1, c2, mm, NULL, 0.125, kc), 3);
  assert_true(kc[1] && !kc[2]);
  /* maximising the negated values is the same problem */
  const sidetrack_sense xx[2] = {SIDETRACK_MAXIMIZE, SIDETRACK_MAXIMIZE};
  assert_int_equal(sidetrack_epsilon_thin(6, g1, g2, xx, NULL, 0.125, keep), 3);
  for (int i = 0; i < 6; i++) assert_int_equal(keep[i], want[i]);
  /* resolution 0 keeps all; a resolution of the whole range (one box) keeps
   * the ends only */
  assert_int_equal(sidetrack_epsilon_thin(6, f1, f2, mm, NULL, 0, keep), 6);
  assert_int_equal(sidetrack_epsilon_thin(6, f1, f2, mm, NULL, 1, keep), 2);
  assert_true(keep[0] && keep[5]);
  /* runs of near-duplicates (the shipped front's trouble): ten points within
   * 1e-9 of each anchor collapse onto the anchor */
  double h1[22], h2[22];
  for (int i = 0; i < 11; i++) {
    h1[i] = 1e-10 * i, h2[i] = 1 - 1e-10 * i;
    h1[11 + i] = 1 - 1e-10 * (10 - i), h2[11 + i] = 1e-10 * (10 - i);
  }
  int k22[22];
  assert_int_equal(sidetrack_epsilon_thin(22, h1, h2, mm, NULL, 1e-3, k22), 2);
  check_thin(22, h1, h2, mm, NULL, 1e-3, k22);
}

/* Random non-dominated sets: the epsilon guarantee at several resolutions,
 * and fewer points for coarser boxes. */
static void epsilon_thin_random(void **state) {
  (void)state;
  enum { N = 400 };
  double a[N], b[N], f1[N], f2[N];
  int keep[N], always[N];
  unsigned seed = 12345;
  for (int rep = 0; rep < 20; rep++) {
    for (int i = 0; i < N; i++) {
      seed = seed * 1103515245u + 12345u;
      a[i] = (double)(seed >> 8) / 16777216.0;
      seed = seed * 1103515245u + 12345u;
      b[i] = (double)(seed >> 8) / 16777216.0;
    }
    const sidetrack_sense sense[2] = {SIDETRACK_MINIMIZE, rep % 2 ? SIDETRACK_MAXIMIZE : SIDETRACK_MINIMIZE};
    int nd[N];
    sidetrack_nondominated(N, a, b, sense, nd);
    size_t n = 0;
    for (int i = 0; i < N; i++)
      if (nd[i]) f1[n] = a[i], f2[n] = b[i], always[n] = (i % 7) == 0, n++;
    size_t last = n + 1;
    const double res[4] = {0.3, 0.05, 0.01, 0};
    for (int r = 0; r < 4; r++) {
      size_t k = sidetrack_epsilon_thin(n, f1, f2, sense, rep % 3 ? always : NULL, res[r], keep);
      check_thin(n, f1, f2, sense, rep % 3 ? always : NULL, res[r], keep);
      if (r) assert_true(k >= last); /* finer boxes keep at least as many */
      last = k;
    }
    assert_int_equal(last, n);
  }
}

/* sidetrack_pareto_thin on a hand-made result: the full set moves to
 * nondominated, the optima stay, the knee is re-chosen in the thinned
 * front, and thinning again starts from the full set. */
static void pareto_thin_result(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  sidetrack_problem pb = load(write_problem("thin.ini", &s));
  size_t nm = sidetrack_metric_count();
  enum { NF = 41 };
  sidetrack_pareto_result r;
  memset(&r, 0, sizeof r);
  r.front = calloc(NF, sizeof *r.front);
  assert_non_null(r.front);
  for (size_t i = 0; i < NF; i++) {
    /* the analytic front f1 = 80 t^2, f2 = 80 (1 - t)^2; every tenth point
     * an optimum, the others clustered 1e-7 in t after one */
    double t = (double)(i / 10) / 4 + 1e-7 * (double)(i % 10);
    if (t > 1) t = 1;
    double *d = calloc(2 + nm, sizeof *d);
    assert_non_null(d);
    d[0] = d[1] = 0.25 + 0.2 * t;
    d[2 + I1] = 80 * t * t;
    d[2 + I2] = 80 * (1 - t) * (1 - t);
    r.front[i] = (sidetrack_pareto_point){2, d, d + 2, i % 10 == 0};
  }
  r.npoints = NF;
  assert_int_equal(sidetrack_pareto_thin(pb, &r, 2), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_pareto_thin(pb, &r, 3e-3), SIDETRACK_OK);
  assert_int_equal(r.nnondominated, NF);
  assert_non_null(r.nondominated);
  /* the 5 optima (t = 0, 1/4, 1/2, 3/4, 1), nothing else: the clusters are
   * 1e-6 wide in t, far inside a box of 3e-3 of the range (0.24; 3e-3
   * puts no optimum on a box edge: 5, 20, 45 / 0.24 are not whole) */
  assert_int_equal(r.npoints, 5);
  for (size_t i = 0; i < r.npoints; i++) assert_true(r.front[i].optimum);
  assert_int_equal(r.knee, 2); /* t = 1/2 by symmetry */
  assert_true(fabs(r.front[2].metrics[I1] - 20) < 1e-12);
  assert_true(r.resolution == 3e-3);
  /* again with 0: the whole set is back */
  assert_int_equal(sidetrack_pareto_thin(pb, &r, 0), SIDETRACK_OK);
  assert_int_equal(r.npoints, NF);
  for (size_t i = 0; i < NF; i++) assert_true(r.front[i].metrics[I1] == r.nondominated[i].metrics[I1]);
  sidetrack_pareto_result_free(&r);
  assert_null(r.front);
  assert_null(r.nondominated);
  sidetrack_problem_destroy(pb);
}

/* ------------------------------------------------------------- the handle */

typedef struct {
  long calls, last_done, limit;
  int monotone;
  long stop_at; /* stop the tracer at this evaluation (0: never) */
  sidetrack_pareto pt;
} progress_log;

static void on_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                        int best_feasible) {
  progress_log *l = ud;
  (void)best_feasible;
  assert_non_null(ev);
  assert_true(isnan(best));
  l->calls++;
  if (done != l->last_done + 1) l->monotone = 0;
  l->last_done = done;
  l->limit = limit;
  if (l->stop_at && done == l->stop_at) sidetrack_pareto_stop(l->pt);
}

/* The handle traces what sidetrack_pareto_run traces, bit for bit; the
 * progress sees every evaluation once. */
static void handle_equals_function(void **state) {
  (void)state;
  spec s = {"maximize", 0, 0, NULL, NULL};
  const char *path = write_problem("handle.ini", &s);
  for (int m = 0; m < 2; m++) {
    sidetrack_pareto_method method = m ? SIDETRACK_PARETO_WEIGHTED : SIDETRACK_PARETO_EPSILON;
    sidetrack_pareto_options po = options(method, 7, 2);
    po.resolution = 1e-3;
    analytic a = {0, 1, 0, 0}, b = {0, 1, 0, 0};
    sidetrack_pareto_result old;
    char msg[512];
    assert_int_equal(run_front(path, &po, &a, NULL, 0, &old, msg, sizeof msg), SIDETRACK_OK);
    sidetrack_problem pb = load(path);
    sidetrack_pareto pt = sidetrack_pareto_create(pb);
    assert_non_null(pt);
    assert_int_equal(sidetrack_pareto_set_options(pt, &po), SIDETRACK_OK);
    assert_int_equal(sidetrack_pareto_options_of(pt)->points, 7);
    assert_int_equal(sidetrack_pareto_options_of(pt)->method, method);
    assert_int_equal(sidetrack_pareto_set_evaluator(pt, closed_form, &b), SIDETRACK_OK);
    progress_log log = {0, 0, 0, 1, 0, pt};
    assert_int_equal(sidetrack_pareto_set_progress(pt, on_progress, &log), SIDETRACK_OK);
    assert_int_equal(sidetrack_pareto_trace(pt), SIDETRACK_OK);
    const sidetrack_pareto_result *r = sidetrack_pareto_result_of(pt);
    expect_same_front(&old, r);
    assert_int_equal(r->evaluations, old.evaluations);
    assert_int_equal(r->subproblems, 7);
    assert_true(r->resolution == 1e-3);
    assert_int_equal(r->nnondominated, old.nnondominated);
    assert_false(r->stopped);
    assert_int_equal(a.calls, b.calls);
    assert_int_equal(log.calls, r->evaluations);
    assert_true(log.monotone);
    assert_int_equal(log.limit, 7 * 600);
    /* a second trace on the same handle: the same again */
    assert_int_equal(sidetrack_pareto_trace(pt), SIDETRACK_OK);
    expect_same_front(&old, sidetrack_pareto_result_of(pt));
    sidetrack_pareto_destroy(pt);
    sidetrack_problem_destroy(pb);
    sidetrack_pareto_result_free(&old);
  }
}

static void handle_checks(void **state) {
  (void)state;
  assert_null(sidetrack_pareto_create(NULL));
  sidetrack_pareto_destroy(NULL);
  assert_null(sidetrack_pareto_result_of(NULL));
  assert_int_equal(sidetrack_pareto_trace(NULL), SIDETRACK_EINVAL);
  sidetrack_pareto_stop(NULL);
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("checks.ini", &s);
  sidetrack_problem pb = load(path);
  sidetrack_pareto pt = sidetrack_pareto_create(pb);
  assert_non_null(pt);
  /* the defaults: epsilon, 8 points, no thinning */
  const sidetrack_pareto_options *o = sidetrack_pareto_options_of(pt);
  assert_int_equal(o->method, SIDETRACK_PARETO_EPSILON);
  assert_int_equal(o->points, 8);
  assert_true(o->resolution == 0);
  sidetrack_pareto_options bad = options(SIDETRACK_PARETO_EPSILON, 1, 1);
  assert_int_equal(sidetrack_pareto_set_options(pt, &bad), SIDETRACK_EINVAL);
  assert_non_null(strstr(sidetrack_pareto_errmsg(pt), "--points: 1 is outside 2..1000"));
  bad = options(SIDETRACK_PARETO_EPSILON, 5, 1);
  bad.resolution = 2;
  assert_int_equal(sidetrack_pareto_set_options(pt, &bad), SIDETRACK_EINVAL);
  assert_non_null(strstr(sidetrack_pareto_errmsg(pt), "--resolution"));
  assert_int_equal(sidetrack_pareto_options_of(pt)->points, 8); /* refused options change nothing */
  assert_int_equal(sidetrack_pareto_set_jobs(pt, -1), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_pareto_set_ranks(pt, 2, 2, NULL, NULL), SIDETRACK_EINVAL);
  assert_non_null(strstr(sidetrack_pareto_errmsg(pt), "rank 2 is outside 0..1"));
  assert_int_equal(sidetrack_pareto_set_ranks(pt, -1, 2, NULL, NULL), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_pareto_set_ranks(pt, 0, 0, NULL, NULL), SIDETRACK_EINVAL);
  /* a stop from the progress: the sub-problem under way ends, no other
   * starts, EINTERRUPTED and no front */
  analytic a = {0, 0, 0, 0};
  sidetrack_pareto_set_evaluator(pt, closed_form, &a);
  sidetrack_pareto_set_jobs(pt, 1);
  progress_log log = {0, 0, 0, 1, 5, pt};
  sidetrack_pareto_set_progress(pt, on_progress, &log);
  assert_int_equal(sidetrack_pareto_trace(pt), SIDETRACK_EINTERRUPTED);
  const sidetrack_pareto_result *r = sidetrack_pareto_result_of(pt);
  assert_true(r->stopped);
  assert_int_equal(r->npoints, 0);
  print_message("stopped after %ld evaluations: %s\n", a.calls, sidetrack_pareto_errmsg(pt));
  assert_true(a.calls >= 5 && a.calls <= 6); /* the stop is seen after the 5th */
  /* the next trace starts afresh */
  log.stop_at = 0;
  assert_int_equal(sidetrack_pareto_trace(pt), SIDETRACK_OK);
  assert_false(sidetrack_pareto_result_of(pt)->stopped);
  assert_true(sidetrack_pareto_result_of(pt)->npoints >= 2);
  sidetrack_pareto_destroy(pt);
  sidetrack_problem_destroy(pb);
}

/* ---- ranks simulated by threads in one process (test_ranks.h) */

typedef struct {
  const char *path, *journal;
  sidetrack_pareto_options po;
  rank_ref ref;
  int nranks;
  analytic a;
  sidetrack_status st;
  sidetrack_pareto_result res; /* a copy of the front, records and counters */
  char err[1024];
} rank_run;

static void *run_rank(void *arg) {
  rank_run *r = arg;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_problem_load(pb, r->path);
  sidetrack_problem_validate(pb);
  sidetrack_pareto pt = sidetrack_pareto_create(pb);
  sidetrack_pareto_set_options(pt, &r->po);
  sidetrack_pareto_set_evaluator(pt, closed_form, &r->a);
  if (r->journal) sidetrack_pareto_set_journal(pt, r->journal, 0);
  sidetrack_pareto_set_ranks(pt, r->ref.rank, r->nranks, fake_allgather, &r->ref);
  r->st = sidetrack_pareto_trace(pt);
  snprintf(r->err, sizeof r->err, "%s", sidetrack_pareto_errmsg(pt));
  /* keep the result beyond the handle: rebuilt from its records, counters copied */
  const sidetrack_pareto_result *res = sidetrack_pareto_result_of(pt);
  memset(&r->res, 0, sizeof r->res);
  if (r->st == SIDETRACK_OK) {
    r->res.evaluations = res->evaluations;
    r->res.subproblems = res->subproblems;
    sidetrack_pareto_from_records(pb, res->records, res->nrecords, res->reclen, &r->res);
    sidetrack_pareto_thin(pb, &r->res, r->po.resolution);
    r->res.evaluations = res->evaluations;
  }
  sidetrack_pareto_destroy(pt);
  sidetrack_problem_destroy(pb);
  return NULL;
}

static void run_world(const char *path, const char *journal, const sidetrack_pareto_options *po, int nranks,
                      rank_run *out) {
  world w;
  memset(&w, 0, sizeof w);
  pthread_mutex_init(&w.mu, NULL);
  pthread_cond_init(&w.cv, NULL);
  w.nranks = nranks;
  pthread_t th[4];
  for (int r = 0; r < nranks; r++) {
    memset(&out[r], 0, sizeof out[r]);
    out[r].path = path, out[r].journal = journal, out[r].po = *po, out[r].nranks = nranks;
    out[r].ref.w = &w, out[r].ref.rank = r;
    assert_int_equal(pthread_create(&th[r], NULL, run_rank, &out[r]), 0);
  }
  for (int r = 0; r < nranks; r++) pthread_join(th[r], NULL);
  free(w.buf);
  pthread_cond_destroy(&w.cv);
  pthread_mutex_destroy(&w.mu);
  assert_false(w.timeout);  /* no rank was left waiting */
  assert_false(w.mismatch); /* every gather was the same call on every rank */
}

/* Two (three) handles as ranks: the anchors shared, the interior
 * sub-problems dealt, the records joined by the allgather; every rank
 * holds the serial front, with the evaluations summed. */
static void handle_ranks(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("handle-ranks.ini", &s);
  for (int m = 0; m < 2; m++) {
    sidetrack_pareto_method method = m ? SIDETRACK_PARETO_WEIGHTED : SIDETRACK_PARETO_EPSILON;
    sidetrack_pareto_options po = options(method, 8, 1);
    po.resolution = m ? 0 : 1e-3;
    analytic a = {0, 0, 0, 0};
    sidetrack_pareto_result serial;
    char msg[512];
    assert_int_equal(run_front(path, &po, &a, NULL, 0, &serial, msg, sizeof msg), SIDETRACK_OK);
    for (int nranks = 1; nranks <= 3; nranks++) {
      char jpath[400];
      snprintf(jpath, sizeof jpath, "%s/handle-ranks-%d-%d.sqlite", dir, m, nranks);
      rank_run runs[3];
      run_world(path, jpath, &po, nranks, runs);
      int subproblems = 0;
      long calls = 0;
      for (int r = 0; r < nranks; r++) {
        if (runs[r].st != SIDETRACK_OK) fail_msg("rank %d/%d: %s", r, nranks, runs[r].err);
        expect_same_front(&serial, &runs[r].res);
        assert_int_equal(runs[r].res.evaluations, serial.evaluations);
        subproblems += runs[r].res.subproblems;
        calls += runs[r].a.calls;
        /* each rank its own journal, named by sidetrack_rank_journal_path */
        char mine[420];
        assert_int_equal(sidetrack_rank_journal_path(jpath, r, nranks, mine, sizeof mine), SIDETRACK_OK);
        assert_int_equal(access(mine, F_OK), 0);
      }
      /* every sub-problem once: the anchors are computed once, not per rank */
      assert_int_equal(subproblems, po.points);
      /* the journal of a rank answers that rank's repeated designs */
      assert_true(calls > 0 && calls <= a.calls);
      for (int r = 0; r < nranks; r++) sidetrack_pareto_result_free(&runs[r].res);
    }
    sidetrack_pareto_result_free(&serial);
  }
}

/* A rank that cannot open its journal fails the trace on every rank, and
 * none waits for it. */
static void handle_ranks_journal_fails(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("handle-fail.ini", &s);
  for (int nranks = 2; nranks <= 3; nranks++) {
    char jpath[400], other[420];
    snprintf(jpath, sizeof jpath, "%s/handle-fail-%d.sqlite", dir, nranks);
    /* the last rank's file belongs to another problem */
    assert_int_equal(sidetrack_rank_journal_path(jpath, nranks - 1, nranks, other, sizeof other),
                     SIDETRACK_OK);
    sidetrack_journal j;
    const char *keys[2] = {"tool.L2", "tool.L3"};
    char msg[512];
    assert_int_equal(sidetrack_journal_open(&j, other, "0123456789abcdef", 2, keys, 0, 0, msg, sizeof msg),
                     SIDETRACK_OK);
    sidetrack_journal_close(j);
    sidetrack_pareto_options po = options(SIDETRACK_PARETO_EPSILON, 6, 1);
    rank_run runs[3];
    run_world(path, jpath, &po, nranks, runs);
    for (int r = 0; r < nranks; r++) {
      print_message("%d ranks, rank %d: %s: %s\n", nranks, r, sidetrack_strerror(runs[r].st), runs[r].err);
      assert_int_not_equal(runs[r].st, SIDETRACK_OK);
    }
    assert_non_null(strstr(runs[nranks - 1].err, "another problem"));
    for (int r = 0; r < nranks - 1; r++) assert_non_null(strstr(runs[r].err, "rank"));
  }
}

/* sidetrack_pareto_run with the share hook (a broadcast): the anchors are
 * computed once and shared, each rank keeps its own records, and their
 * union is the serial front. */
static int fake_share(void *ud, double *buf, size_t n, int root) {
  rank_ref *rr = ud;
  world *w = rr->w;
  pthread_mutex_lock(&w->mu);
  if (w->arrived == 0) {
    w->bytes = n * sizeof *buf;
    free(w->buf);
    w->buf = malloc(w->bytes + 1);
  } else if (n * sizeof *buf != w->bytes) {
    w->mismatch = 1;
  }
  int rc = -1;
  if (w->buf && !w->mismatch) {
    if (rr->rank == root) memcpy(w->buf, buf, w->bytes);
    rc = barrier(w);
    if (rc == 0) {
      memcpy(buf, w->buf, w->bytes);
      rc = barrier(w);
    }
  }
  pthread_mutex_unlock(&w->mu);
  return rc;
}

typedef struct {
  const char *path;
  sidetrack_pareto_options po;
  rank_ref ref;
  analytic a;
  sidetrack_status st;
  sidetrack_pareto_result res;
  char err[512];
} share_run;

static void *run_share_rank(void *arg) {
  share_run *r = arg;
  r->po.share = fake_share;
  r->po.share_ud = &r->ref;
  r->po.rank = r->ref.rank;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_problem_load(pb, r->path);
  sidetrack_problem_validate(pb);
  r->st = sidetrack_pareto_run(pb, &r->po, NULL, 0, closed_form, &r->a, &r->res, r->err, sizeof r->err);
  sidetrack_problem_destroy(pb);
  return NULL;
}

static void run_with_share(void **state) {
  (void)state;
  spec s = {"minimize", 0, 0, NULL, NULL};
  const char *path = write_problem("share.ini", &s);
  sidetrack_pareto_options po = options(SIDETRACK_PARETO_EPSILON, 7, 1);
  analytic a = {0, 0, 0, 0};
  sidetrack_pareto_result serial;
  char msg[512];
  assert_int_equal(run_front(path, &po, &a, NULL, 0, &serial, msg, sizeof msg), SIDETRACK_OK);
  world w;
  memset(&w, 0, sizeof w);
  pthread_mutex_init(&w.mu, NULL);
  pthread_cond_init(&w.cv, NULL);
  w.nranks = 2;
  share_run runs[2];
  pthread_t th[2];
  for (int r = 0; r < 2; r++) {
    memset(&runs[r], 0, sizeof runs[r]);
    runs[r].path = path, runs[r].po = po, runs[r].po.nranks = 2;
    runs[r].ref.w = &w, runs[r].ref.rank = r;
    assert_int_equal(pthread_create(&th[r], NULL, run_share_rank, &runs[r]), 0);
  }
  for (int r = 0; r < 2; r++) pthread_join(th[r], NULL);
  free(w.buf);
  pthread_cond_destroy(&w.cv);
  pthread_mutex_destroy(&w.mu);
  assert_false(w.timeout);
  assert_false(w.mismatch);
  size_t total = 0, reclen = serial.reclen;
  int subproblems = 0;
  for (int r = 0; r < 2; r++) {
    if (runs[r].st != SIDETRACK_OK) fail_msg("rank %d: %s", r, runs[r].err);
    total += runs[r].res.nrecords;
    subproblems += runs[r].res.subproblems;
  }
  assert_int_equal(subproblems, po.points); /* each anchor on one rank only */
  double *buf = malloc((total + 1) * reclen * sizeof *buf), *p = buf;
  assert_non_null(buf);
  for (int r = 0; r < 2; r++) {
    memcpy(p, runs[r].res.records, runs[r].res.nrecords * reclen * sizeof *buf);
    p += runs[r].res.nrecords * reclen;
  }
  sidetrack_problem pb = load(path);
  sidetrack_pareto_result merged;
  memset(&merged, 0, sizeof merged);
  assert_int_equal(sidetrack_pareto_from_records(pb, buf, total, reclen, &merged), SIDETRACK_OK);
  expect_same_front(&serial, &merged);
  sidetrack_pareto_result_free(&merged);
  sidetrack_problem_destroy(pb);
  free(buf);
  for (int r = 0; r < 2; r++) sidetrack_pareto_result_free(&runs[r].res);
  sidetrack_pareto_result_free(&serial);
}

static void rank_journal_path(void **state) {
  (void)state;
  char buf[64];
  assert_int_equal(sidetrack_rank_journal_path("runs/j.sqlite", 0, 1, buf, sizeof buf), SIDETRACK_OK);
  assert_string_equal(buf, "runs/j.sqlite");
  assert_int_equal(sidetrack_rank_journal_path("runs/j.sqlite", 0, 4, buf, sizeof buf), SIDETRACK_OK);
  assert_string_equal(buf, "runs/j.sqlite");
  assert_int_equal(sidetrack_rank_journal_path("runs/j.sqlite", 3, 4, buf, sizeof buf), SIDETRACK_OK);
  assert_string_equal(buf, "runs/j.sqlite.rank3");
  assert_int_equal(sidetrack_rank_journal_path("j", 12, 13, buf, sizeof buf), SIDETRACK_OK);
  assert_string_equal(buf, "j.rank12");
  assert_int_equal(sidetrack_rank_journal_path("j", 4, 4, buf, sizeof buf), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_rank_journal_path("j", -1, 4, buf, sizeof buf), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_rank_journal_path("j", 0, 0, buf, sizeof buf), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_rank_journal_path(NULL, 0, 1, buf, sizeof buf), SIDETRACK_EINVAL);
  /* too long: refused and empty, never a truncated name of another file */
  char small[8];
  assert_int_equal(sidetrack_rank_journal_path("j.sqlite", 1, 2, small, sizeof small), SIDETRACK_EINVAL);
  assert_string_equal(small, "");
  assert_int_equal(sidetrack_rank_journal_path("j.sqli", 0, 2, small, sizeof small), SIDETRACK_OK);
  assert_string_equal(small, "j.sqli");
}

static int teardown(void **state) {
  (void)state;
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  return system(cmd) == 0 ? 0 : -1;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(nondominated_hand),
      cmocka_unit_test(nondominated_random),
      cmocka_unit_test(analytic_epsilon),
      cmocka_unit_test(analytic_weighted),
      cmocka_unit_test(analytic_maximise),
      cmocka_unit_test(serial_threads),
      cmocka_unit_test(rank_split),
      cmocka_unit_test(failures),
      cmocka_unit_test(constraint_limit),
      cmocka_unit_test(plot_files),
      cmocka_unit_test(epsilon_thin_hand),
      cmocka_unit_test(epsilon_thin_random),
      cmocka_unit_test(pareto_thin_result),
      cmocka_unit_test(handle_equals_function),
      cmocka_unit_test(handle_checks),
      cmocka_unit_test(handle_ranks),
      cmocka_unit_test(handle_ranks_journal_fails),
      cmocka_unit_test(rank_journal_path),
      cmocka_unit_test(run_with_share),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
