/*
 * test_problem.c -- problem files, --set overrides and their error messages.
 *
 * Run from the project root (CTest does): the shipped problems are read as
 * "problems/paper.ini". Bad files are written into a mkdtemp() directory.
 * Every error test asserts the status and the exact message prefix
 * "FILE:LINE: KEY: " (or "FILE: " for whole-file errors) plus a phrase of
 * the reason.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sidetrack.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

static char tmpdir[PATH_MAX];
static char root[PATH_MAX];  /* the project root (working directory) */
static char paper_abs[PATH_MAX + 32];

/* ---------------------------------------------------------------- helpers */

static int setup_dir(void **state) {
  (void)state;
  if (!getcwd(root, sizeof root)) return -1;
  snprintf(paper_abs, sizeof paper_abs, "%s/problems/paper.ini", root);
  snprintf(tmpdir, sizeof tmpdir, "/tmp/test_problem.XXXXXX");
  return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown_dir(void **state) {
  (void)state;
  DIR *d = opendir(tmpdir);
  if (d) {
    struct dirent *e;
    char p[PATH_MAX + 300];
    while ((e = readdir(d)) != NULL) {
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      snprintf(p, sizeof p, "%s/%s", tmpdir, e->d_name);
      remove(p);
    }
    closedir(d);
  }
  rmdir(tmpdir);
  return 0;
}

/* Path of a file in the temp dir (static buffer per call site: copy it). */
static void tpath(char *buf, size_t n, const char *name) { snprintf(buf, n, "%s/%s", tmpdir, name); }

static void write_bytes(const char *name, const char *data, size_t len) {
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, name);
  FILE *f = fopen(p, "wb");
  assert_non_null(f);
  assert_int_equal(fwrite(data, 1, len, f), len);
  assert_int_equal(fclose(f), 0);
}

static void write_text(const char *name, const char *fmt, ...) {
  char buf[16384];
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  assert_true(n >= 0 && (size_t)n < sizeof buf);
  write_bytes(name, buf, (size_t)n);
}

/* A file whose first two lines inherit the paper case (absolute base), so
 * that the bad line under test is line 3 or later. */
#define BASE_HDR "[problem]\nbase = %s\n"

/* The message must start with prefix, contain needle, and be one line. */
static void expect_msg(sidetrack_problem pb, const char *prefix, const char *needle) {
  const char *m = sidetrack_problem_errmsg(pb);
  assert_non_null(m);
  if (strncmp(m, prefix, strlen(prefix)) != 0)
    fail_msg("message\n  '%s'\ndoes not start with\n  '%s'", m, prefix);
  if (needle && !strstr(m, needle)) fail_msg("message\n  '%s'\ndoes not contain\n  '%s'", m, needle);
  if (strchr(m, '\n')) fail_msg("message '%s' is not one line", m);
}

/* Load tmp file `name`, expect status; message "TMP/name:LINE: KEY: " (no
 * ":LINE" for line 0, no "KEY: " for key NULL) and the needle. */
static void load_expect(const char *name, sidetrack_status want, int line, const char *key,
                        const char *needle) {
  char p[PATH_MAX + 64], prefix[PATH_MAX + 256];
  tpath(p, sizeof p, name);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != want)
    fail_msg("%s: status %d (%s), want %d (%s); message '%s'", name, st, sidetrack_strerror(st),
             want, sidetrack_strerror(want), sidetrack_problem_errmsg(pb));
  int w = line > 0 ? snprintf(prefix, sizeof prefix, "%s:%d: ", p, line)
                   : snprintf(prefix, sizeof prefix, "%s: ", p);
  if (key) snprintf(prefix + w, sizeof prefix - (size_t)w, "%s: ", key);
  expect_msg(pb, prefix, needle);
  sidetrack_problem_destroy(pb);
}

/* Load, expect success, validate, expect status and message. */
static void validate_expect(const char *name, sidetrack_status want, const char *prefix_file,
                            int line, const char *key, const char *needle) {
  char p[PATH_MAX + 64], pf[PATH_MAX + 64], prefix[PATH_MAX + 256];
  tpath(p, sizeof p, name);
  if (prefix_file[0] == '/') snprintf(pf, sizeof pf, "%s", prefix_file);
  else tpath(pf, sizeof pf, prefix_file);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s: load failed: %s", name, sidetrack_problem_errmsg(pb));
  st = sidetrack_problem_validate(pb);
  if (st != want)
    fail_msg("%s: validate status %d, want %d; message '%s'", name, st, want,
             sidetrack_problem_errmsg(pb));
  int w = line > 0 ? snprintf(prefix, sizeof prefix, "%s:%d: ", pf, line)
                   : snprintf(prefix, sizeof prefix, "%s: ", pf);
  snprintf(prefix + w, sizeof prefix - (size_t)w, "%s: ", key);
  expect_msg(pb, prefix, needle);
  sidetrack_problem_destroy(pb);
}

static void set_expect(sidetrack_problem pb, const char *assignment, sidetrack_status want,
                       const char *key, const char *needle) {
  char prefix[1024];
  sidetrack_status st = sidetrack_problem_set(pb, assignment);
  if (st != want)
    fail_msg("--set %s: status %d, want %d; message '%s'", assignment, st, want,
             sidetrack_problem_errmsg(pb));
  if (key) snprintf(prefix, sizeof prefix, "--set %s: %s: ", assignment, key);
  else snprintf(prefix, sizeof prefix, "--set %s: ", assignment);
  expect_msg(pb, prefix, needle);
}

/* Every key's SI text equals the preset's, except the keys listed (NULL-
 * terminated key/value pairs, value as sidetrack_params_format prints it). */
static void expect_preset_except(const sidetrack_params *p, ...) {
  sidetrack_params ref;
  assert_int_equal(sidetrack_params_preset(&ref, "paper"), SIDETRACK_OK);
  const char *ekeys[16], *evals[16];
  size_t ne = 0;
  va_list ap;
  va_start(ap, p);
  for (const char *k; (k = va_arg(ap, const char *)) != NULL && ne < 16; ne++) {
    ekeys[ne] = k;
    evals[ne] = va_arg(ap, const char *);
  }
  va_end(ap);
  size_t n = sidetrack_param_count();
  assert_true(n > 40);
  for (size_t i = 0; i < n; i++) {
    const char *key = sidetrack_param_at(i)->key;
    char got[64], want[64];
    assert_int_equal(sidetrack_params_format(p, key, got, sizeof got), SIDETRACK_OK);
    assert_int_equal(sidetrack_params_format(&ref, key, want, sizeof want), SIDETRACK_OK);
    const char *w = want;
    for (size_t j = 0; j < ne; j++)
      if (strcmp(ekeys[j], key) == 0) w = evals[j];
    if (strcmp(got, w) != 0) fail_msg("%s: got %s, want %s", key, got, w);
  }
  assert_int_equal(p->flags, 0);
}

/* |a - b| within 4 ulps of the larger: the expected values below use the
 * published conversion factors (0.3048 m/ft, 6894.757293168361 Pa/psi, ...),
 * which units.c may form differently (12 * 0.0254, lbf/in^2), so the last
 * bit or two may differ. */
static void assert_ulps(double got, double want) {
  double tol = 4 * DBL_EPSILON * fmax(fabs(got), fabs(want));
  if (!(fabs(got - want) <= tol)) fail_msg("got %.17g, want %.17g", got, want);
}

/* Line number of the first line of file that starts with text. */
static int line_of(const char *file, const char *text) {
  FILE *f = fopen(file, "r");
  assert_non_null(f);
  char line[512];
  int n = 0, found = 0;
  while (fgets(line, sizeof line, f)) {
    n++;
    if (strncmp(line, text, strlen(text)) == 0) {
      found = n;
      break;
    }
  }
  fclose(f);
  assert_true(found > 0);
  return found;
}

/* ------------------------------------------------------- positive cases */

static void test_handles(void **state) {
  (void)state;
  sidetrack_problem_destroy(NULL);
  assert_null(sidetrack_problem_params(NULL));
  assert_null(sidetrack_problem_path(NULL));
  assert_non_null(sidetrack_problem_errmsg(NULL));
  assert_int_equal(sidetrack_problem_load(NULL, "problems/paper.ini"), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_problem_set(NULL, "tool.L1=1 m"), SIDETRACK_EINVAL);
  assert_int_equal(sidetrack_problem_validate(NULL), SIDETRACK_EINVAL);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  assert_null(sidetrack_problem_path(pb));
  assert_string_equal(sidetrack_problem_errmsg(pb), "");
  expect_preset_except(sidetrack_problem_params(pb), NULL); /* a new handle holds the preset */
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_load(pb, NULL), SIDETRACK_EINVAL);
  sidetrack_problem_destroy(pb);
}

/* The ten sections of the file format are the key prefixes of the table. */
static void test_sections_are_key_prefixes(void **state) {
  (void)state;
  static const char *const secs[] = {"tool",      "material", "casing",  "whipstock",
                                     "operation", "contact",  "bit",     "damping",
                                     "stage3",    "simulation"};
  int used[10] = {0};
  for (size_t i = 0; i < sidetrack_param_count(); i++) {
    const char *k = sidetrack_param_at(i)->key, *dot = strchr(k, '.');
    assert_non_null(dot);
    size_t j;
    for (j = 0; j < 10; j++)
      if (strlen(secs[j]) == (size_t)(dot - k) && strncmp(secs[j], k, (size_t)(dot - k)) == 0) break;
    if (j == 10) fail_msg("key %s has no section of the format", k);
    used[j] = 1;
  }
  for (size_t j = 0; j < 10; j++) assert_true(used[j]);
}

static void test_paper_equals_preset(void **state) {
  (void)state;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, "problems/paper.ini");
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  assert_string_equal(sidetrack_problem_path(pb), "problems/paper.ini");
  assert_string_equal(sidetrack_problem_errmsg(pb), "");
  /* bit-exact: every readable value of paper.ini ("640 mm", "210 GPa",
   * "0.01 ms", ...) converts to the very double the preset computes */
  expect_preset_except(sidetrack_problem_params(pb), NULL);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  assert_string_equal(sidetrack_problem_errmsg(pb), "");
  sidetrack_problem_destroy(pb);
}

/* paper.ini names every key of the table, not only the ones that differ
 * from the preset. */
static void test_paper_lists_every_key(void **state) {
  (void)state;
  FILE *f = fopen("problems/paper.ini", "r");
  assert_non_null(f);
  char line[512], sec[64] = "";
  int seen[128] = {0};
  size_t n = sidetrack_param_count();
  assert_true(n <= 128);
  while (fgets(line, sizeof line, f)) {
    char *s = line;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '[') {
      char *e = strchr(s, ']');
      assert_non_null(e);
      snprintf(sec, sizeof sec, "%.*s", (int)(e - s - 1), s + 1);
      continue;
    }
    char *eq = strchr(s, '=');
    if (*s == '#' || *s == ';' || !eq) continue;
    char *ke = eq;
    while (ke > s && (ke[-1] == ' ' || ke[-1] == '\t')) ke--;
    char key[160];
    snprintf(key, sizeof key, "%s.%.*s", sec, (int)(ke - s), s);
    for (size_t i = 0; i < n; i++)
      if (strcmp(sidetrack_param_at(i)->key, key) == 0) seen[i] = 1;
  }
  fclose(f);
  for (size_t i = 0; i < n; i++)
    if (!seen[i]) fail_msg("problems/paper.ini does not list %s", sidetrack_param_at(i)->key);
}

static void test_paper_variants(void **state) {
  (void)state;
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, "problems/paper-printed-loads.ini");
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  const sidetrack_params *p = sidetrack_problem_params(pb);
  assert_int_equal(p->P3_auto, 0);
  assert_int_equal(p->T3_auto, 0);
  assert_true(p->P3 == 5 * 9806.65); /* 5 t, exact: 5 * 9806.65 = 49033.25 */
  assert_true(p->T3 == 130e3);
  expect_preset_except(p, "stage3.wob", "49033.25", "stage3.torque", "130000", NULL);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);

  st = sidetrack_problem_load(pb, "problems/paper-stiffness.ini");
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  p = sidetrack_problem_params(pb);
  assert_int_equal(p->lateral, SIDETRACK_LATERAL_PAPER);
  expect_preset_except(p, "simulation.lateral_stiffness", "paper", NULL);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  sidetrack_problem_destroy(pb);
}

static void test_units(void **state) {
  (void)state;
  write_text("units.ini",
             BASE_HDR
             "[tool]\n"
             "L1 = 25.2 in\n"
             "L2 = 1.5 ft\n"
             "L3 = 32 cm\n"
             "eccentricity = 0.004 m\n"
             "[whipstock]\n"
             "support_force = 10000 lbf\n"
             "angle = 0.05 rad\n"
             "[operation]\n"
             "wob = 3 t\n"
             "speed = 60 rpm\n"
             "initial_twist = 45 deg\n"
             "[material]\n"
             "youngs_modulus = 30e6 psi\n"
             "shear_modulus = 80000 MPa\n"
             "[bit]\n"
             "stiffness = 30 kN/mm\n"
             "[contact]\n"
             "stiffness = 5e4 N/mm\n"
             "axial_slip_velocity = 0.36 m/h\n"
             "[stage3]\n"
             "torque = 100 kN*m\n"
             "wob = 2 MN\n"
             "lateral_force = 5 kN\n"
             "[simulation]\n"
             "duration = 150 ms\n"
             "output_step = 20 us\n"
             "gravity = 9.80665\n",
             paper_abs);
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "units.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  const sidetrack_params *q = sidetrack_problem_params(pb);
  assert_ulps(q->L1, 25.2 * 0.0254);
  assert_ulps(q->L2, 1.5 * 0.3048);
  assert_ulps(q->L3, 0.32);
  assert_true(q->e == 0.004);
  assert_ulps(q->F_ob, 10000 * 4.4482216152605);
  assert_true(q->alpha == 0.05);
  assert_ulps(q->W0, 3 * 9806.65);           /* t = tonne-force = 9806.65 N */
  assert_ulps(q->theta, 2 * M_PI);           /* 60 rpm = 1 rev/s */
  assert_ulps(q->phi_t0, M_PI / 4);
  assert_ulps(q->E, 30e6 * 6894.757293168361); /* psi = lbf/in^2 */
  assert_true(q->G == 8e10);
  assert_true(q->k_c == 3e7);
  assert_true(q->k_p == 5e7);
  assert_ulps(q->v_s, 1e-4);                 /* 0.36 m/h */
  assert_true(q->T3 == 1e5);
  assert_int_equal(q->T3_auto, 0);
  assert_true(q->P3 == 2e6);
  assert_int_equal(q->P3_auto, 0);
  assert_true(q->F_lat == 5e3);
  assert_ulps(q->duration, 0.15);
  assert_ulps(q->output_step, 2e-5);
  assert_true(q->g == 9.80665);
  /* the rest comes from the base */
  assert_true(q->Do == 215.9e-3);
  assert_true(q->W0 != 30e3);
  sidetrack_problem_destroy(pb);
}

/* Comments, blanks, indentation, CRLF, BOM, blanks inside the header. */
static void test_syntax_features(void **state) {
  (void)state;
  char buf[4096];
  int n = snprintf(buf, sizeof buf,
                   "\xef\xbb\xbf# a comment\r\n"
                   "; another comment\r\n"
                   "[problem]\r\n"
                   "  base = %s   ; inline comment\r\n"
                   "name = ratio 1:2 = fine;kept\r\n"
                   "\r\n"
                   "[ tool ]   ; comment after a header\r\n"
                   "\t# indented comment\r\n"
                   "    L1 = 700 mm   ; indented key, inline comment\r\n"
                   "L2=0.3\r\n"
                   "[tool]\r\n"
                   "L3 = 300 mm",                   /* no final newline */
                   paper_abs);
  write_bytes("features.ini", buf, (size_t)n);
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "features.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  char l1[32], l3[32];
  snprintf(l1, sizeof l1, "%.17g", 700 * 1e-3);
  snprintf(l3, sizeof l3, "%.17g", 300 * 1e-3);
  expect_preset_except(sidetrack_problem_params(pb), "tool.L1", l1, "tool.L2",
                       "0.29999999999999999", "tool.L3", l3, NULL);
  sidetrack_problem_destroy(pb);
}

/* A line of exactly 197 characters (inih's 200-byte buffer minus "\r\n\0")
 * is accepted, 198 are not. */
static void test_line_length_limit(void **state) {
  (void)state;
  char line[300];
  const char *head = "description = ";
  size_t hl = strlen(head);
  memcpy(line, head, hl);
  memset(line + hl, 'x', 197 - hl);
  line[197] = '\0';
  assert_int_equal(strlen(line), 197);
  write_text("len197.ini", BASE_HDR "%s\n", paper_abs, line);
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "len197.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  sidetrack_problem_destroy(pb);
  write_text("len198.ini", BASE_HDR "%sy\n", paper_abs, line);
  load_expect("len198.ini", SIDETRACK_ESYNTAX, 3, "problem.description",
              "line is longer than 197 characters");
}

static void test_set_overrides(void **state) {
  (void)state;
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  const sidetrack_params *p = sidetrack_problem_params(pb);
  assert_int_equal(sidetrack_problem_set(pb, "operation.wob=40 kN"), SIDETRACK_OK);
  assert_true(p->W0 == 40e3);
  assert_int_equal(sidetrack_problem_set(pb, "  tool.L1 = 700 mm "), SIDETRACK_OK);
  assert_true(p->L1 == 700 * 1e-3);
  assert_int_equal(sidetrack_problem_set(pb, "simulation.method=cvode"), SIDETRACK_OK);
  assert_int_equal(p->method, SIDETRACK_CVODE);
  assert_int_equal(sidetrack_problem_set(pb, "stage3.torque=130 kN*m"), SIDETRACK_OK);
  assert_int_equal(p->T3_auto, 0);
  assert_true(p->T3 == 130e3);
  assert_int_equal(sidetrack_problem_set(pb, "stage3.torque=auto"), SIDETRACK_OK);
  assert_int_equal(p->T3_auto, 1);
  assert_int_equal(sidetrack_problem_set(pb, "operation.speed=120 rpm"), SIDETRACK_OK);
  assert_ulps(p->theta, 4 * M_PI);
  assert_int_equal(sidetrack_problem_set(pb, "operation.wob=40 kN"), SIDETRACK_OK); /* again: fine */
  assert_string_equal(sidetrack_problem_errmsg(pb), "");
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  char l1[32], speed[32];
  snprintf(l1, sizeof l1, "%.17g", 700 * 1e-3);
  snprintf(speed, sizeof speed, "%.17g", p->theta);
  expect_preset_except(p, "operation.wob", "40000", "tool.L1", l1,
                       "simulation.method", "cvode", "operation.speed", speed,
                       NULL);
  sidetrack_problem_destroy(pb);
}

static void test_base_inheritance(void **state) {
  (void)state;
  /* grandparent: the paper (absolute path); parent overrides two keys;
   * child names its base relatively and puts [problem] last */
  write_text("parent.ini", BASE_HDR "[tool]\nL1 = 500 mm\nL2 = 400 mm\n", paper_abs);
  write_text("child.ini",
             "# child\n"
             "[tool]\n"
             "L2 = 450 mm\n"
             "[operation]\n"
             "wob = 5 t\n"
             "[problem]\n"
             "base = parent.ini\n"
             "name = child\n");
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "child.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  const sidetrack_params *q = sidetrack_problem_params(pb);
  assert_true(q->L1 == 500 * 1e-3); /* from the parent */
  assert_true(q->L2 == 450 * 1e-3); /* the child wins although [problem] comes last */
  assert_true(q->W0 == 5 * 9806.65);
  char l2[32];
  snprintf(l2, sizeof l2, "%.17g", 450 * 1e-3);
  expect_preset_except(q, "tool.L1", "0.5", "tool.L2", l2, "operation.wob",
                       "49033.25", NULL);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_OK);
  sidetrack_problem_destroy(pb);

  /* a geometry error names the line of the file (in the chain) that set the key */
  write_text("gparent.ini", BASE_HDR "[tool]\nouter_diameter = 250 mm\n", paper_abs);
  write_text("gchild.ini", "[problem]\nbase = gparent.ini\n[tool]\nL1 = 600 mm\n");
  validate_expect("gchild.ini", SIDETRACK_EGEOMETRY, "gparent.ini", 4, "tool.outer_diameter",
                  "tool (250 mm) is not narrower than casing.inner_diameter (244.5 mm)");
}

/* ------------------------------------------------------ file errors */

static void test_err_unknown_key(void **state) {
  (void)state;
  write_text("ukey.ini", BASE_HDR "[tool]\nL11 = 640 mm\n", paper_abs);
  load_expect("ukey.ini", SIDETRACK_EKEY, 4, "tool.L11",
              "unknown key 'L11' in [tool] (did you mean 'L1'?)");
  write_text("ukey2.ini", BASE_HDR "[tool]\nL1 = 640 mm\nwob = 3 kN\n", paper_abs);
  load_expect("ukey2.ini", SIDETRACK_EKEY, 5, "tool.wob", "(did you mean 'operation.wob'?)");
  write_text("ukey3.ini", BASE_HDR "[tool]\nfrobnicate = 1\n", paper_abs);
  load_expect("ukey3.ini", SIDETRACK_EKEY, 4, "tool.frobnicate", "unknown key 'frobnicate' in [tool]");
  write_text("ukey4.ini", "[problem]\nbse = x.ini\n");
  load_expect("ukey4.ini", SIDETRACK_EKEY, 2, "problem.bse", "(did you mean 'base'?)");
  write_text("ukey5.ini", "L1 = 640 mm\n[tool]\n");
  load_expect("ukey5.ini", SIDETRACK_EKEY, 1, "L1", "before the first [section]");
}

static void test_err_unknown_section(void **state) {
  (void)state;
  write_text("usec.ini", BASE_HDR "[tol]\nL1 = 640 mm\n", paper_abs);
  load_expect("usec.ini", SIDETRACK_EKEY, 3, NULL, "unknown section [tol] (did you mean [tool]?)");
  /* reserved for later issues, unknown for now */
  write_text("usec2.ini", BASE_HDR "[design]\nx = 1\n", paper_abs);
  load_expect("usec2.ini", SIDETRACK_EKEY, 3, NULL, "unknown section [design]");
}

static void test_err_missing_section(void **state) {
  (void)state;
  /* all but [damping], headers only */
  write_text("msec.ini",
             "[tool]\n[material]\n[casing]\n[whipstock]\n[operation]\n"
             "[contact]\n[bit]\n[stage3]\n[simulation]\n");
  load_expect("msec.ini", SIDETRACK_EKEY, 0, NULL, "missing section [damping]");
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "msec.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, p), SIDETRACK_EKEY);
  char want[PATH_MAX + 128];
  snprintf(want, sizeof want, "%s: missing section [damping]", p);
  assert_string_equal(sidetrack_problem_errmsg(pb), want);
  sidetrack_problem_destroy(pb);

  write_text("msec2.ini", "[tool]\nL1 = 1 m\n");
  load_expect("msec2.ini", SIDETRACK_EKEY, 0, NULL,
              "missing section [material] (also missing [casing], [whipstock]");
  /* the ten headers, empty: every key keeps the preset */
  write_text("allsec.ini",
             "[tool]\n[material]\n[casing]\n[whipstock]\n[operation]\n"
             "[contact]\n[bit]\n[damping]\n[stage3]\n[simulation]\n");
  tpath(p, sizeof p, "allsec.ini");
  pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, p), SIDETRACK_OK);
  expect_preset_except(sidetrack_problem_params(pb), NULL);
  sidetrack_problem_destroy(pb);
}

static void test_err_duplicate_key(void **state) {
  (void)state;
  write_text("dup.ini", BASE_HDR "[tool]\nL1 = 640 mm\nL2 = 320 mm\nL1 = 700 mm\n", paper_abs);
  load_expect("dup.ini", SIDETRACK_ESYNTAX, 6, "tool.L1", "duplicate key, first set on line 4");
  /* also across two headers of the same section */
  write_text("dup2.ini", BASE_HDR "[tool]\nL1 = 640 mm\n[bit]\nlobes = 3\n[tool]\nL1 = 1 m\n",
             paper_abs);
  load_expect("dup2.ini", SIDETRACK_ESYNTAX, 8, "tool.L1", "duplicate key, first set on line 4");
}

static void test_err_malformed_lines(void **state) {
  (void)state;
  write_text("noeq.ini", BASE_HDR "[tool]\nL1 640 mm\n", paper_abs);
  load_expect("noeq.ini", SIDETRACK_ESYNTAX, 4, "tool.L1", "missing '='");
  write_text("colon.ini", BASE_HDR "[tool]\nL1: 640 mm\n", paper_abs);
  load_expect("colon.ini", SIDETRACK_ESYNTAX, 4, "tool.L1", "use '='");
  write_text("hdr.ini", BASE_HDR "[tool\nL1 = 640 mm\n", paper_abs);
  load_expect("hdr.ini", SIDETRACK_ESYNTAX, 3, NULL, "unterminated section header '[tool'");
  write_text("hdr2.ini", BASE_HDR "[tool] junk\n", paper_abs);
  load_expect("hdr2.ini", SIDETRACK_ESYNTAX, 3, NULL, "unexpected text 'junk'");
  write_text("noname.ini", BASE_HDR "[tool]\n = 640 mm\n", paper_abs);
  load_expect("noname.ini", SIDETRACK_ESYNTAX, 4, NULL, "missing key name");
}

static void test_err_long_line(void **state) {
  (void)state;
  char v[260];
  memset(v, '9', 240);
  v[240] = '\0';
  /* inih would split this line into pieces; it must be an error instead */
  write_text("long.ini", BASE_HDR "[tool]\n\nL1 = 0.%s\n", paper_abs, v);
  load_expect("long.ini", SIDETRACK_ESYNTAX, 5, "tool.L1", "line is longer than 197 characters");
}

static void test_err_binary(void **state) {
  (void)state;
  static const char junk[] = "\x7f" "ELF\x02\x01\x01\x00\x00\x00\xff\xfe\n\x01\x02";
  write_bytes("junk.ini", junk, sizeof junk - 1);
  load_expect("junk.ini", SIDETRACK_ESYNTAX, 1, NULL, "binary data");
  /* a NUL inside an otherwise good line */
  char buf[1024];
  int n = snprintf(buf, sizeof buf, BASE_HDR "[tool]\nL1 = 640 mm\nL2 = 320", paper_abs);
  memcpy(buf + n, "\0 mm\n", 5);
  write_bytes("nul.ini", buf, (size_t)n + 5);
  load_expect("nul.ini", SIDETRACK_ESYNTAX, 5, NULL, "binary data, not a text problem file (byte 0x00");
  /* a lone carriage return (old Mac line ends) */
  write_text("cr.ini", "[tool]\rL1 = 640 mm\r");
  load_expect("cr.ini", SIDETRACK_ESYNTAX, 1, NULL, "carriage return inside a line at column 7");
  /* bytes that are not UTF-8 */
  write_text("latin1.ini", "[tool]\nL1 = 640 mm\n[problem]\nname = caf\xe9\n");
  load_expect("latin1.ini", SIDETRACK_ESYNTAX, 4, NULL, "byte 0xe9 at column 11");
}

static void test_err_empty_file(void **state) {
  (void)state;
  write_bytes("empty.ini", "", 0);
  load_expect("empty.ini", SIDETRACK_ESYNTAX, 0, NULL, "empty file");
  write_text("comments.ini", "# only\n; comments\n\n   \n");
  load_expect("comments.ini", SIDETRACK_ESYNTAX, 0, NULL, "empty file");
}

static void test_err_no_file(void **state) {
  (void)state;
  load_expect("does-not-exist.ini", SIDETRACK_EIO, 0, NULL, "cannot open: No such file or directory");
  /* a directory */
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, tmpdir), SIDETRACK_EIO);
  char prefix[PATH_MAX + 8];
  snprintf(prefix, sizeof prefix, "%s: ", tmpdir);
  expect_msg(pb, prefix, "directory");
  sidetrack_problem_destroy(pb);
}

static void test_err_units(void **state) {
  (void)state;
  write_text("dim.ini", BASE_HDR "[tool]\nL1 = 30 kN\n", paper_abs);
  load_expect("dim.ini", SIDETRACK_EUNIT, 4, "tool.L1",
              "unit 'kN' measures force, this key takes length (m, mm, cm, in, ft)");
  write_text("dim2.ini", BASE_HDR "[operation]\nwob = 30 mm\n", paper_abs);
  load_expect("dim2.ini", SIDETRACK_EUNIT, 4, "operation.wob", "unit 'mm' measures length, this key takes force");
  write_text("dim3.ini", BASE_HDR "[bit]\nlobes = 3 mm\n", paper_abs);
  load_expect("dim3.ini", SIDETRACK_EUNIT, 4, "bit.lobes", "this key takes dimensionless");
  write_text("uunit.ini", BASE_HDR "[tool]\nL1 = 3 furlong\n", paper_abs);
  load_expect("uunit.ini", SIDETRACK_EUNIT, 4, "tool.L1", "unknown unit 'furlong' (use m, mm, cm, in, ft)");
  /* '#' is not an inline comment: the message says so */
  write_text("hash.ini", BASE_HDR "[tool]\nL1 = 640 mm  # Table 1\n", paper_abs);
  load_expect("hash.ini", SIDETRACK_EUNIT, 4, "tool.L1", "inline comments start with ';'");
}

static void test_err_values(void **state) {
  (void)state;
  write_text("nan.ini", BASE_HDR "[tool]\nL1 = 640 mm\nL2 = nan\n", paper_abs);
  load_expect("nan.ini", SIDETRACK_ENONFINITE, 5, "tool.L2", "'nan' is not a finite number");
  write_text("inf.ini", BASE_HDR "[operation]\nwob = inf kN\n", paper_abs);
  load_expect("inf.ini", SIDETRACK_ENONFINITE, 4, "operation.wob", "not a finite number");
  write_text("huge.ini", BASE_HDR "[operation]\nwob = 1e999 kN\n", paper_abs);
  load_expect("huge.ini", SIDETRACK_ENONFINITE, 4, "operation.wob", "not a finite number");
  write_text("nonnum.ini", BASE_HDR "[tool]\nL1 = long\n", paper_abs);
  load_expect("nonnum.ini", SIDETRACK_ESYNTAX, 4, "tool.L1", "'long' is not a number");
  write_text("emptyv.ini", BASE_HDR "[tool]\nL1 =\n", paper_abs);
  load_expect("emptyv.ini", SIDETRACK_ESYNTAX, 4, "tool.L1", "empty value");
  write_text("zero.ini", BASE_HDR "[tool]\nL1 = 0 mm\n", paper_abs);
  load_expect("zero.ini", SIDETRACK_EINVAL, 4, "tool.L1", "must be positive");
  write_text("negd.ini", BASE_HDR "[tool]\nouter_diameter = -215.9 mm\n", paper_abs);
  load_expect("negd.ini", SIDETRACK_EINVAL, 4, "tool.outer_diameter", "must be positive, got -0.2159 m");
  write_text("negi.ini", BASE_HDR "[tool]\ninner_diameter = -1 mm\n", paper_abs);
  load_expect("negi.ini", SIDETRACK_EINVAL, 4, "tool.inner_diameter", "must not be negative");
  write_text("choice.ini", BASE_HDR "[simulation]\nmethod = rk4\n", paper_abs);
  load_expect("choice.ini", SIDETRACK_ESYNTAX, 4, "simulation.method", "'rk4' is not one of erk, cvode");
  write_text("choice2.ini", BASE_HDR "[simulation]\nlateral_stiffness = auto\n", paper_abs);
  load_expect("choice2.ini", SIDETRACK_ESYNTAX, 4, "simulation.lateral_stiffness", "not one of beam, paper");

  /* a failed load leaves the preset, not half a file */
  char p[PATH_MAX + 64];
  write_text("half.ini", BASE_HDR "[tool]\nL1 = 5 m\nL2 = 3 kN\n", paper_abs);
  tpath(p, sizeof p, "half.ini");
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, p), SIDETRACK_EUNIT);
  expect_preset_except(sidetrack_problem_params(pb), NULL);
  assert_string_equal(sidetrack_problem_path(pb), p);
  sidetrack_problem_destroy(pb);
}

/* --------------------------------------------------- geometry (validate) */

static void test_err_geometry(void **state) {
  (void)state;
  write_text("wide.ini", BASE_HDR "[tool]\nouter_diameter = 250 mm\n", paper_abs);
  validate_expect("wide.ini", SIDETRACK_EGEOMETRY, "wide.ini", 4, "tool.outer_diameter",
                  "tool (250 mm) is not narrower than casing.inner_diameter (244.5 mm)");
  /* the casing was made narrower: the tool's default has no line, the
   * message names the file and where the casing was set */
  char want[2 * PATH_MAX], f[PATH_MAX + 64];
  write_text("narrow.ini", BASE_HDR "[casing]\ninner_diameter = 200 mm\n", paper_abs);
  tpath(f, sizeof f, "narrow.ini");
  snprintf(want, sizeof want, "(200 mm); casing.inner_diameter set at %s:4", f);
  validate_expect("narrow.ini", SIDETRACK_EGEOMETRY, paper_abs,
                  line_of("problems/paper.ini", "outer_diameter ="), "tool.outer_diameter", want);
  write_text("hollow.ini", BASE_HDR "[tool]\nL1 = 640 mm\ninner_diameter = 215.9 mm\n", paper_abs);
  validate_expect("hollow.ini", SIDETRACK_EGEOMETRY, "hollow.ini", 5, "tool.inner_diameter",
                  "is not smaller than tool.outer_diameter");
  write_text("mill.ini", BASE_HDR "[tool]\nwindow_mill_diameter = 250 mm\n", paper_abs);
  validate_expect("mill.ini", SIDETRACK_EGEOMETRY, "mill.ini", 4, "tool.window_mill_diameter",
                  "mill (250 mm) is not smaller than casing.diameter (244.48 mm)");
  write_text("long3.ini", BASE_HDR "[tool]\nL3 = 19.5 m\n", paper_abs);
  validate_expect("long3.ini", SIDETRACK_EGEOMETRY, "long3.ini", 4, "tool.L3",
                  "does not fit the 20 m model limit");
  /* L1 made the tool too long; the message blames tool.L3 (set in the
   * base, paper.ini) and notes where L1 was changed */
  write_text("long1.ini", BASE_HDR "[tool]\nL1 = 25 m\n", paper_abs);
  tpath(f, sizeof f, "long1.ini");
  snprintf(want, sizeof want, "L1+L2+L3 = 25.64 m does not fit the 20 m model limit; tool.L1 set at %s:4", f);
  validate_expect("long1.ini", SIDETRACK_EGEOMETRY, paper_abs, line_of("problems/paper.ini", "L3 ="),
                  "tool.L3", want);
  /* without a base, a key left at its default has no line: "FILE: KEY: " */
  write_text("nobase-long.ini",
             "[tool]\nL1 = 25 m\n[material]\n[casing]\n[whipstock]\n[operation]\n"
             "[contact]\n[bit]\n[damping]\n[stage3]\n[simulation]\n");
  tpath(f, sizeof f, "nobase-long.ini");
  snprintf(want, sizeof want, "does not fit the 20 m model limit; tool.L1 set at %s:2", f);
  validate_expect("nobase-long.ini", SIDETRACK_EGEOMETRY, "nobase-long.ini", 0, "tool.L3", want);

  /* a key set by --set: the message names the override */
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_set(pb, "tool.outer_diameter=10 in"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_EGEOMETRY);
  expect_msg(pb, "--set tool.outer_diameter=10 in: tool.outer_diameter: tool (254 mm)", NULL);
  /* and a default key (no line) is reported with the problem file */
  assert_int_equal(sidetrack_problem_set(pb, "tool.outer_diameter=215.9 mm"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_set(pb, "casing.diameter=150 mm"), SIDETRACK_OK);
  assert_int_equal(sidetrack_problem_validate(pb), SIDETRACK_EGEOMETRY);
  char prefix[128];
  snprintf(prefix, sizeof prefix, "problems/paper.ini:%d: tool.window_mill_diameter: mill (184.15 mm)",
           line_of("problems/paper.ini", "window_mill_diameter ="));
  expect_msg(pb, prefix, "; casing.diameter set by --set casing.diameter=150 mm");
  sidetrack_problem_destroy(pb);
}

/* ----------------------------------------------------------- --set errors */

static void test_err_set(void **state) {
  (void)state;
  sidetrack_problem pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, "problems/paper.ini"), SIDETRACK_OK);
  set_expect(pb, "operation.wob", SIDETRACK_ESYNTAX, NULL, "expected KEY=VALUE");
  set_expect(pb, "=3 kN", SIDETRACK_ESYNTAX, NULL, "missing KEY");
  set_expect(pb, "operation.wobb=3 kN", SIDETRACK_EKEY, "operation.wobb",
             "unknown key 'operation.wobb' (did you mean 'operation.wob'?)");
  set_expect(pb, "L1=3 m", SIDETRACK_EKEY, "L1", "(did you mean 'tool.L1'?)");
  set_expect(pb, "problem.name=x", SIDETRACK_EKEY, "problem.name", "unknown key");
  set_expect(pb, "tool.L1=3 kN", SIDETRACK_EUNIT, "tool.L1", "unit 'kN' measures force, this key takes length");
  set_expect(pb, "tool.L1=3 parsecs", SIDETRACK_EUNIT, "tool.L1", "unknown unit 'parsecs'");
  set_expect(pb, "tool.L1=nan", SIDETRACK_ENONFINITE, "tool.L1", "not a finite number");
  set_expect(pb, "tool.L1=-inf m", SIDETRACK_ENONFINITE, "tool.L1", "not a finite number");
  set_expect(pb, "tool.L1=-1 m", SIDETRACK_EINVAL, "tool.L1", "must be positive");
  set_expect(pb, "tool.L1=", SIDETRACK_ESYNTAX, "tool.L1", "empty value");
  set_expect(pb, "simulation.method=rk4", SIDETRACK_ESYNTAX, "simulation.method", "not one of erk, cvode");
  /* failed overrides changed nothing */
  expect_preset_except(sidetrack_problem_params(pb), NULL);
  sidetrack_problem_destroy(pb);
}

/* ------------------------------------------------------------ base errors */

static void test_err_base(void **state) {
  (void)state;
  char a[PATH_MAX + 64], b[PATH_MAX + 64], want[4 * PATH_MAX];
  tpath(a, sizeof a, "cyc-a.ini");
  tpath(b, sizeof b, "cyc-b.ini");
  write_text("cyc-a.ini", "[problem]\nbase = cyc-b.ini\n[tool]\nL1 = 1 m\n");
  write_text("cyc-b.ini", "# b\n[problem]\nbase = cyc-a.ini\n");
  snprintf(want, sizeof want, "base file cycle: %s -> %s -> %s", a, b, a);
  {
    /* the cycle is reported at the line of the file that closes it */
    sidetrack_problem pb = sidetrack_problem_create();
    assert_int_equal(sidetrack_problem_load(pb, a), SIDETRACK_ESYNTAX);
    char prefix[2 * PATH_MAX];
    snprintf(prefix, sizeof prefix, "%s:3: problem.base: ", b);
    expect_msg(pb, prefix, want);
    assert_int_equal(sidetrack_problem_load(pb, b), SIDETRACK_ESYNTAX);
    snprintf(prefix, sizeof prefix, "%s:2: problem.base: ", a);
    snprintf(want, sizeof want, "base file cycle: %s -> %s -> %s", b, a, b);
    expect_msg(pb, prefix, want);
    sidetrack_problem_destroy(pb);
  }
  write_text("self.ini", "[problem]\nbase = self.ini\n");
  load_expect("self.ini", SIDETRACK_ESYNTAX, 2, "problem.base", "base file cycle");

  /* depth: the top file and 8 nested bases load, 9 do not */
  for (int i = 0; i < 9; i++) {
    char name[32];
    snprintf(name, sizeof name, "deep%d.ini", i);
    if (i < 8) write_text(name, "[problem]\nbase = deep%d.ini\n", i + 1);
    else write_text(name, "[problem]\nbase = %s\n", paper_abs);
  }
  char p[PATH_MAX + 64];
  tpath(p, sizeof p, "deep1.ini"); /* deep1 .. deep8 + paper: 8 bases */
  sidetrack_problem pb = sidetrack_problem_create();
  sidetrack_status st = sidetrack_problem_load(pb, p);
  if (st != SIDETRACK_OK) fail_msg("%s", sidetrack_problem_errmsg(pb));
  sidetrack_problem_destroy(pb);
  char d8[PATH_MAX + 64], prefix[2 * PATH_MAX];
  tpath(d8, sizeof d8, "deep8.ini");
  tpath(p, sizeof p, "deep0.ini"); /* one more */
  pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, p), SIDETRACK_ESYNTAX);
  snprintf(prefix, sizeof prefix, "%s:2: problem.base: ", d8);
  expect_msg(pb, prefix, "nested deeper than 8 levels");
  sidetrack_problem_destroy(pb);

  write_text("nobase.ini", "[problem]\nbase = nope.ini\n");
  tpath(p, sizeof p, "nope.ini");
  snprintf(want, sizeof want, "cannot open '%s': No such file or directory", p);
  load_expect("nobase.ini", SIDETRACK_EIO, 2, "problem.base", want);
  write_text("emptybase.ini", "[problem]\nbase =\n");
  load_expect("emptybase.ini", SIDETRACK_ESYNTAX, 2, "problem.base", "empty file name");
  /* an error inside a base names the base file and its line */
  write_text("badparent.ini", "[tool]\nL1 = 3 kN\n");
  write_text("goodchild.ini", "[problem]\nbase = badparent.ini\n");
  tpath(p, sizeof p, "goodchild.ini");
  pb = sidetrack_problem_create();
  assert_int_equal(sidetrack_problem_load(pb, p), SIDETRACK_EUNIT);
  tpath(p, sizeof p, "badparent.ini");
  snprintf(prefix, sizeof prefix, "%s:2: tool.L1: ", p);
  expect_msg(pb, prefix, "unit 'kN' measures force");
  sidetrack_problem_destroy(pb);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_handles),
      cmocka_unit_test(test_sections_are_key_prefixes),
      cmocka_unit_test(test_paper_equals_preset),
      cmocka_unit_test(test_paper_lists_every_key),
      cmocka_unit_test(test_paper_variants),
      cmocka_unit_test(test_units),
      cmocka_unit_test(test_syntax_features),
      cmocka_unit_test(test_line_length_limit),
      cmocka_unit_test(test_set_overrides),
      cmocka_unit_test(test_base_inheritance),
      cmocka_unit_test(test_err_unknown_key),
      cmocka_unit_test(test_err_unknown_section),
      cmocka_unit_test(test_err_missing_section),
      cmocka_unit_test(test_err_duplicate_key),
      cmocka_unit_test(test_err_malformed_lines),
      cmocka_unit_test(test_err_long_line),
      cmocka_unit_test(test_err_binary),
      cmocka_unit_test(test_err_empty_file),
      cmocka_unit_test(test_err_no_file),
      cmocka_unit_test(test_err_units),
      cmocka_unit_test(test_err_values),
      cmocka_unit_test(test_err_geometry),
      cmocka_unit_test(test_err_set),
      cmocka_unit_test(test_err_base),
  };
  return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
