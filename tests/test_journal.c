/*
 * test_journal.c -- the SQLite journal: exact round trip of designs and
 * metrics (the cache key is the exact bit pattern), NaN metrics of failed
 * evaluations, resume, refusals (other problem, other design keys, resume
 * off on a non-empty journal, a file that is not a journal), CSV export,
 * merging another journal (import),
 * concurrent appends from several threads, and SIGKILL at random moments
 * (no completed evaluation lost, integrity_check ok).
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "sidetrack.h"

#define NMAX 32 /* >= sidetrack_metric_count() */

static char tmpdir[256];
static const char *const KEYS[] = {"tool.L1", "operation.speed", "operation.wob"};
static const char *const DIGEST = "0123456789abcdef";
#define ND 3
#define NC 2

static int setup(void **state) {
  (void)state;
  snprintf(tmpdir, sizeof tmpdir, "/tmp/sidetrack_test_journal.XXXXXX");
  return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  DIR *d = opendir(tmpdir);
  if (d) {
    struct dirent *e;
    char p[512];
    while ((e = readdir(d))) {
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      snprintf(p, sizeof p, "%s/%s", tmpdir, e->d_name);
      remove(p);
    }
    closedir(d);
  }
  rmdir(tmpdir);
  return 0;
}

static void path_of(char *buf, size_t len, const char *name) { snprintf(buf, len, "%s/%s", tmpdir, name); }

static int same_bits(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* A deterministic evaluation number k of start s. */
typedef struct {
  double design[ND], metrics[NMAX], cons[NC];
  char reason[64];
  sidetrack_evaluation ev;
} test_eval;

static void make_eval(test_eval *t, int s, long k, int failed) {
  size_t nm = sidetrack_metric_count();
  memset(t, 0, sizeof *t);
  t->design[0] = 0.64 + 1e-3 * (double)k;
  t->design[1] = (double)s;
  t->design[2] = 1.0 / (double)(k + 3);
  for (size_t i = 0; i < nm; i++) t->metrics[i] = failed ? NAN : (double)k / 7.0 + (double)i;
  t->cons[0] = failed ? NAN : -(double)k / 3.0;
  t->cons[1] = (double)k * 1e-7;
  snprintf(t->reason, sizeof t->reason, failed ? "stage %ld: step budget, \"quoted\", ok" : "", k);
  t->ev.start = s;
  t->ev.ndesign = ND;
  t->ev.design = t->design;
  t->ev.metrics = t->metrics;
  t->ev.constraints = t->cons;
  t->ev.objective = failed ? NAN : t->metrics[0];
  t->ev.feasible = !failed && (k % 2 == 0);
  t->ev.status = failed ? SIDETRACK_EVAL_FAILED : SIDETRACK_EVAL_OK;
  t->ev.reason = t->reason;
  t->ev.steps = 1000 + k;
  t->ev.rhs_evals = 7000 + 3 * k;
  t->ev.wall_s = 0.25 * (double)k;
}

static sidetrack_journal open_j(const char *path, int resume) {
  sidetrack_journal j = NULL;
  char msg[512] = "";
  sidetrack_status s = sidetrack_journal_open(&j, path, DIGEST, ND, KEYS, NC, resume, msg, sizeof msg);
  if (s != SIDETRACK_OK) fprintf(stderr, "open: %s\n", msg);
  assert_int_equal(s, SIDETRACK_OK);
  assert_non_null(j);
  return j;
}

/* Check that the journal answers t exactly. */
static void expect_found(sidetrack_journal j, const test_eval *t) {
  size_t nm = sidetrack_metric_count();
  double m[NMAX], c[NC], wall;
  long steps, rhs;
  char reason[128];
  sidetrack_eval_status st;
  int r = sidetrack_journal_lookup(j, t->design, m, c, &st, reason, sizeof reason, &steps, &rhs, &wall);
  assert_int_equal(r, 1);
  for (size_t i = 0; i < nm; i++) {
    if (isnan(t->metrics[i]))
      assert_true(isnan(m[i]));
    else
      assert_true(same_bits(m[i], t->metrics[i]));
  }
  for (size_t i = 0; i < NC; i++) {
    if (isnan(t->cons[i]))
      assert_true(isnan(c[i]));
    else
      assert_true(same_bits(c[i], t->cons[i]));
  }
  assert_int_equal(st, t->ev.status);
  assert_string_equal(reason, t->reason);
  assert_int_equal(steps, t->ev.steps);
  assert_int_equal(rhs, t->ev.rhs_evals);
  assert_true(same_bits(wall, t->ev.wall_s));
}

static long sql_long(const char *path, const char *sql) {
  sqlite3 *db;
  assert_int_equal(sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE, NULL), SQLITE_OK);
  sqlite3_stmt *st;
  assert_int_equal(sqlite3_prepare_v2(db, sql, -1, &st, NULL), SQLITE_OK);
  assert_int_equal(sqlite3_step(st), SQLITE_ROW);
  long v = (long)sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return v;
}

static void expect_integrity(const char *path) {
  sqlite3 *db;
  assert_int_equal(sqlite3_open_v2(path, &db, SQLITE_OPEN_READWRITE, NULL), SQLITE_OK);
  sqlite3_stmt *st;
  assert_int_equal(sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &st, NULL), SQLITE_OK);
  assert_int_equal(sqlite3_step(st), SQLITE_ROW);
  assert_string_equal((const char *)sqlite3_column_text(st, 0), "ok");
  sqlite3_finalize(st);
  sqlite3_close(db);
}

/* Exact doubles, -0.0 vs 0.0, NaN metrics as null, nothing found for a near miss. */
static void round_trip(void **state) {
  (void)state;
  char path[512];
  path_of(path, sizeof path, "rt.sqlite");
  sidetrack_journal j = open_j(path, 0);
  assert_int_equal(sidetrack_journal_count(j), 0);

  size_t nm = sidetrack_metric_count();
  assert_true(nm <= NMAX);
  test_eval a, b, c, f;
  make_eval(&a, 0, 1, 0);
  a.design[0] = 0.1 + 0.2;
  a.design[1] = -0.0;
  a.design[2] = 1e-300;
  a.metrics[0] = 4.9406564584124654e-324; /* subnormal */
  a.metrics[1] = -0.0;
  a.metrics[2] = 1.0 / 3.0;
  a.metrics[3] = INFINITY;
  a.ev.objective = a.metrics[0];
  b = a;
  b.design[1] = 0.0; /* +0: another design */
  b.metrics[2] = 2.0 / 3.0;
  b.ev.design = b.design;
  b.ev.metrics = b.metrics;
  b.ev.constraints = b.cons;
  b.ev.reason = b.reason;
  make_eval(&f, 1, 2, 1);
  assert_int_equal(sidetrack_journal_append(j, &a.ev), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_append(j, &b.ev), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_append(j, &f.ev), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_count(j), 3);
  expect_found(j, &a);
  expect_found(j, &b);
  expect_found(j, &f);
  /* one ulp away is another design */
  make_eval(&c, 0, 1, 0);
  c.design[0] = nextafter(0.1 + 0.2, 1.0);
  c.design[1] = -0.0;
  c.design[2] = 1e-300;
  double m[NMAX];
  assert_int_equal(sidetrack_journal_lookup(j, c.design, m, NULL, NULL, NULL, 0, NULL, NULL, NULL), 0);
  sidetrack_journal_close(j);

  /* stored form: design as %.17g JSON, NaN as null, objective NULL for failed */
  sqlite3 *db;
  assert_int_equal(sqlite3_open_v2(path, &db, SQLITE_OPEN_READONLY, NULL), SQLITE_OK);
  sqlite3_stmt *st;
  assert_int_equal(sqlite3_prepare_v2(db,
                                      "SELECT design, metrics, objective, status, design_key FROM "
                                      "evaluations ORDER BY id",
                                      -1, &st, NULL),
                   SQLITE_OK);
  assert_int_equal(sqlite3_step(st), SQLITE_ROW);
  assert_string_equal((const char *)sqlite3_column_text(st, 0), "[0.30000000000000004,-0,1e-300]");
  assert_string_equal((const char *)sqlite3_column_text(st, 4),
                      "3fd3333333333334:8000000000000000:01a56e1fc2f8f359");
  assert_string_equal((const char *)sqlite3_column_text(st, 3), "ok");
  assert_int_equal(sqlite3_step(st), SQLITE_ROW);
  assert_int_equal(sqlite3_step(st), SQLITE_ROW);
  const char *mj = (const char *)sqlite3_column_text(st, 1);
  assert_true(strncmp(mj, "[null,null", 10) == 0);
  assert_null(strstr(mj, "nan"));
  assert_int_equal(sqlite3_column_type(st, 2), SQLITE_NULL);
  assert_string_equal((const char *)sqlite3_column_text(st, 3), "failed");
  sqlite3_finalize(st);
  sqlite3_close(db);

  /* meta */
  assert_int_equal(sql_long(path,
                            "SELECT count(*) FROM meta WHERE key IN ('format_version', 'digest',"
                            " 'design_keys', 'nconstraints', 'metric_names', 'created')"),
                   6);
  assert_int_equal(sql_long(path,
                            "SELECT value = 'tool.L1,operation.speed,operation.wob' FROM meta"
                            " WHERE key = 'design_keys'"),
                   1);

  /* reopen with resume: everything answers exactly, ids continue */
  j = open_j(path, 1);
  assert_int_equal(sidetrack_journal_count(j), 3);
  expect_found(j, &a);
  expect_found(j, &b);
  expect_found(j, &f);
  test_eval d;
  make_eval(&d, 2, 9, 0);
  assert_int_equal(sidetrack_journal_append(j, &d.ev), SIDETRACK_OK);
  expect_found(j, &d);
  assert_int_equal(sidetrack_journal_count(j), 4);
  sidetrack_journal_close(j);
  assert_int_equal(sql_long(path, "SELECT max(id) FROM evaluations"), 4);
  assert_int_equal(sql_long(path, "SELECT start FROM evaluations WHERE id = 4"), 2);
  expect_integrity(path);
  sidetrack_journal_close(NULL);
}

static void refusals(void **state) {
  (void)state;
  char path[512], msg[512];
  path_of(path, sizeof path, "ref.sqlite");
  sidetrack_journal j = open_j(path, 0);
  test_eval a;
  make_eval(&a, 0, 1, 0);
  assert_int_equal(sidetrack_journal_append(j, &a.ev), SIDETRACK_OK);
  sidetrack_journal_close(j);

  /* another digest */
  j = (sidetrack_journal)1;
  assert_int_equal(sidetrack_journal_open(&j, path, "fedcba9876543210", ND, KEYS, NC, 1, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_null(j);
  assert_non_null(strstr(msg, path));
  assert_non_null(strstr(msg,
                         "journal belongs to another problem (digest 0123456789abcdef, this "
                         "problem fedcba9876543210)"));
  /* other design keys */
  const char *const other[] = {"tool.L1", "operation.wob", "operation.speed"};
  assert_int_equal(sidetrack_journal_open(&j, path, DIGEST, ND, other, NC, 1, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "another problem"));
  assert_int_equal(sidetrack_journal_open(&j, path, DIGEST, 2, KEYS, NC, 1, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  /* resume off on a non-empty journal */
  assert_int_equal(sidetrack_journal_open(&j, path, DIGEST, ND, KEYS, NC, 0, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_non_null(strstr(msg,
                         "journal already holds 1 evaluation; use --resume to continue it or "
                         "choose another --journal"));
  /* an empty journal may be reopened without resume; another constraint count is accepted */
  char empty[512];
  path_of(empty, sizeof empty, "empty.sqlite");
  j = open_j(empty, 0);
  sidetrack_journal_close(j);
  assert_int_equal(sidetrack_journal_open(&j, empty, DIGEST, ND, KEYS, NC + 1, 0, msg, sizeof msg),
                   SIDETRACK_OK);
  sidetrack_journal_close(j);

  /* garbage bytes: not SQLite */
  char junk[512];
  path_of(junk, sizeof junk, "junk.sqlite");
  FILE *fp = fopen(junk, "wb");
  assert_non_null(fp);
  for (int i = 0; i < 4096; i++) fputc((i * 7919 + 13) & 0xff, fp);
  fclose(fp);
  assert_int_equal(sidetrack_journal_open(&j, junk, DIGEST, ND, KEYS, NC, 1, msg, sizeof msg), SIDETRACK_EIO);
  assert_non_null(strstr(msg, "not a sidetrack journal"));
  assert_null(strchr(msg, '\n'));
  assert_int_equal(sidetrack_journal_open_read(&j, junk, msg, sizeof msg), SIDETRACK_EIO);
  assert_non_null(strstr(msg, "not a sidetrack journal"));
  /* another SQLite database: refused and left alone */
  char foreign[512];
  path_of(foreign, sizeof foreign, "foreign.sqlite");
  sqlite3 *db;
  assert_int_equal(sqlite3_open(foreign, &db), SQLITE_OK);
  assert_int_equal(sqlite3_exec(db, "CREATE TABLE t(x)", NULL, NULL, NULL), SQLITE_OK);
  sqlite3_close(db);
  assert_int_equal(sidetrack_journal_open(&j, foreign, DIGEST, ND, KEYS, NC, 1, msg, sizeof msg),
                   SIDETRACK_EINVAL);
  assert_non_null(strstr(msg, "not a sidetrack journal"));
  assert_int_equal(sql_long(foreign, "SELECT count(*) FROM sqlite_master"), 1);
  /* read-only: missing file; any digest is fine */
  char missing[512];
  path_of(missing, sizeof missing, "missing.sqlite");
  assert_int_equal(sidetrack_journal_open_read(&j, missing, msg, sizeof msg), SIDETRACK_EIO);
  assert_non_null(strstr(msg, missing));
  struct stat sb;
  assert_int_not_equal(stat(missing, &sb), 0); /* not created */
  assert_int_equal(sidetrack_journal_open_read(&j, path, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_count(j), 1);
  assert_int_not_equal(sidetrack_journal_append(j, &a.ev), SIDETRACK_OK);
  sidetrack_journal_close(j);
  /* a directory that does not exist */
  char nodir[512];
  path_of(nodir, sizeof nodir, "no/such/dir/j.sqlite");
  assert_int_equal(sidetrack_journal_open(&j, nodir, DIGEST, ND, KEYS, NC, 0, msg, sizeof msg),
                   SIDETRACK_EIO);
  assert_non_null(strstr(msg, nodir));
}

/* Count CSV fields of a line (quoted fields may hold commas and "" escapes). */
static size_t csv_fields(const char *line) {
  size_t n = 1;
  int q = 0;
  for (const char *p = line; *p && *p != '\n'; p++) {
    if (*p == '"')
      q = !q;
    else if (*p == ',' && !q)
      n++;
  }
  return n;
}

static void export_csv(void **state) {
  (void)state;
  char path[512], out[512], msg[256];
  path_of(path, sizeof path, "csv.sqlite");
  path_of(out, sizeof out, "out.csv");
  sidetrack_journal j = open_j(path, 0);
  const int N = 7;
  for (int k = 0; k < N; k++) {
    test_eval t;
    make_eval(&t, k % 2, k, k == 3);
    assert_int_equal(sidetrack_journal_append(j, &t.ev), SIDETRACK_OK);
  }
  FILE *fp = fopen(out, "w");
  assert_non_null(fp);
  assert_int_equal(sidetrack_journal_export(j, fp, 1), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  fclose(fp);
  sidetrack_journal_close(j);

  size_t cols = 5 + ND + sidetrack_metric_count() + NC + 4;
  fp = fopen(out, "r");
  assert_non_null(fp);
  char line[8192];
  int rows = 0;
  assert_non_null(fgets(line, sizeof line, fp));
  const char *head =
      "id,start,status,feasible,objective,tool.L1,operation.speed,"
      "operation.wob,overcut_mm,";
  assert_true(strncmp(line, head, strlen(head)) == 0);
  assert_non_null(strstr(line, ",c1,c2,steps,rhs_evals,wall_s,reason\n"));
  assert_int_equal(csv_fields(line), cols);
  while (fgets(line, sizeof line, fp)) {
    rows++;
    assert_int_equal(csv_fields(line), cols);
    long id = strtol(line, NULL, 10);
    assert_int_equal(id, rows);
    if (rows == 4) {
      assert_non_null(strstr(line, ",failed,0,,"));
      assert_non_null(strstr(line, "\"stage 3: step budget, \"\"quoted\"\", ok\""));
    }
  }
  fclose(fp);
  assert_int_equal(rows, N);

  /* the listing: header with digest and count, one line per evaluation */
  assert_int_equal(sidetrack_journal_open_read(&j, path, msg, sizeof msg), SIDETRACK_OK);
  fp = fopen(out, "w+");
  assert_non_null(fp);
  assert_int_equal(sidetrack_journal_export(j, fp, 0), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  sidetrack_journal_close(j);
  rewind(fp);
  int lines = 0;
  while (fgets(line, sizeof line, fp)) {
    if (lines == 0) {
      assert_non_null(strstr(line, DIGEST));
      assert_non_null(strstr(line, "7 evaluations"));
    }
    lines++;
  }
  fclose(fp);
  assert_int_equal(lines, 2 + N);
}

/* ----------------------------------------------------------- iteration */

typedef struct {
  int rows, stop_at;
  long ids[16];
  int bad; /* a row that does not match what was appended */
} each_state;

static int each_row(void *ud, const sidetrack_evaluation *ev) {
  each_state *es = ud;
  test_eval t;
  make_eval(&t, (int)(es->rows % 2), es->rows, es->rows == 3);
  int ok = ev->id == es->rows + 1 && ev->start == t.ev.start && ev->ndesign == ND && ev->cached == 1 &&
           ev->status == t.ev.status && ev->feasible == t.ev.feasible && strcmp(ev->reason, t.reason) == 0 &&
           ev->steps == t.ev.steps && ev->rhs_evals == t.ev.rhs_evals && same_bits(ev->wall_s, t.ev.wall_s);
  for (size_t i = 0; ok && i < ND; i++) ok = same_bits(ev->design[i], t.design[i]);
  for (size_t i = 0; ok && i < sidetrack_metric_count(); i++)
    ok = t.ev.status == SIDETRACK_EVAL_FAILED ? isnan(ev->metrics[i])
                                              : same_bits(ev->metrics[i], t.metrics[i]);
  for (size_t i = 0; ok && i < NC; i++)
    ok = isnan(t.cons[i]) ? isnan(ev->constraints[i]) : same_bits(ev->constraints[i], t.cons[i]);
  ok = ok && (t.ev.status == SIDETRACK_EVAL_FAILED ? isnan(ev->objective)
                                                   : same_bits(ev->objective, t.ev.objective));
  if (!ok) es->bad++;
  es->ids[es->rows++] = ev->id;
  return es->rows == es->stop_at;
}

/* sidetrack_journal_each gives back every appended evaluation bit for bit,
 * in id order, on a read-only handle too, and stops when asked. */
static void iterate(void **state) {
  (void)state;
  char path[512], msg[256];
  path_of(path, sizeof path, "each.sqlite");
  sidetrack_journal j = open_j(path, 0);
  const int N = 7;
  for (int k = 0; k < N; k++) {
    test_eval t;
    make_eval(&t, k % 2, k, k == 3);
    assert_int_equal(sidetrack_journal_append(j, &t.ev), SIDETRACK_OK);
  }
  each_state es = {0, 0, {0}, 0};
  assert_int_equal(sidetrack_journal_each(j, each_row, &es), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(es.rows, N);
  assert_int_equal(es.bad, 0);
  sidetrack_journal_close(j);
  assert_int_equal(sidetrack_journal_open_read(&j, path, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_ndesign(j), ND);
  for (size_t i = 0; i < ND; i++) assert_string_equal(sidetrack_journal_design_key(j, i), KEYS[i]);
  assert_null(sidetrack_journal_design_key(j, ND));
  each_state stop = {0, 3, {0}, 0};
  assert_int_equal(sidetrack_journal_each(j, each_row, &stop), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(stop.rows, 3);
  assert_int_equal(stop.bad, 0);
  assert_int_equal(sidetrack_journal_each(j, NULL, NULL), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  sidetrack_journal_close(j);
}

/* ----------------------------------------------------------------- import */

static long journal_rows(const char *path) { return sql_long(path, "SELECT count(*) FROM evaluations"); }

/* Merging a rank's journal: only the design keys not held are copied (the
 * first row of each), in one transaction, and the cache answers them at
 * once; other problems, other design keys and broken rows change nothing. */
static void import_rank(void **state) {
  (void)state;
  char main_path[512], other[512], msg[512];
  path_of(main_path, sizeof main_path, "merge.sqlite");
  path_of(other, sizeof other, "merge.sqlite.rank1");
  sidetrack_journal j = open_j(main_path, 0);
  for (long k = 0; k < 10; k++) {
    test_eval t;
    make_eval(&t, 0, k, k == 4);
    assert_int_equal(sidetrack_journal_append(j, &t.ev), SIDETRACK_OK);
  }
  /* the rank's journal: 5 designs j holds (start 0, k = 5..9), 5 new ones
   * (start 1), one of them twice with other metrics (the first row counts) */
  sidetrack_journal o = open_j(other, 0);
  for (long k = 5; k < 10; k++) {
    test_eval t;
    make_eval(&t, 0, k, 0);
    t.metrics[0] = -1.0; /* must not replace j's own row */
    assert_int_equal(sidetrack_journal_append(o, &t.ev), SIDETRACK_OK);
  }
  for (long k = 0; k < 5; k++) {
    test_eval t;
    make_eval(&t, 1, k, k == 3);
    assert_int_equal(sidetrack_journal_append(o, &t.ev), SIDETRACK_OK);
  }
  test_eval dup;
  make_eval(&dup, 1, 2, 0);
  dup.metrics[0] = 99.0;
  assert_int_equal(sidetrack_journal_append(o, &dup.ev), SIDETRACK_OK);
  sidetrack_journal_close(o);
  assert_int_equal(journal_rows(other), 11);

  long n = -1;
  assert_int_equal(sidetrack_journal_import(j, other, &n), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 5);
  assert_int_equal(sidetrack_journal_count(j), 15);
  for (long k = 0; k < 10; k++) {
    test_eval t;
    make_eval(&t, 0, k, k == 4);
    expect_found(j, &t); /* j's own rows, untouched */
  }
  for (long k = 0; k < 5; k++) {
    test_eval t;
    make_eval(&t, 1, k, k == 3);
    expect_found(j, &t); /* answered from the cache without reopening */
  }
  /* again: nothing left to copy */
  assert_int_equal(sidetrack_journal_import(j, other, &n), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 0);
  assert_int_equal(sidetrack_journal_count(j), 15);
  /* importing itself copies nothing either */
  assert_int_equal(sidetrack_journal_import(j, main_path, &n), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 0);

  /* the copies keep start, status, reason and creation time; ids are j's */
  assert_int_equal(journal_rows(main_path), 15);
  assert_int_equal(sql_long(main_path, "SELECT count(*) FROM evaluations WHERE id > 10 AND start = 1"), 5);
  assert_int_equal(sql_long(main_path, "SELECT max(id) FROM evaluations"), 15);
  assert_int_equal(sql_long(main_path, "SELECT count(*) FROM evaluations WHERE status = 'failed'"), 2);
  {
    sqlite3 *db;
    assert_int_equal(sqlite3_open_v2(main_path, &db, SQLITE_OPEN_READWRITE, NULL), SQLITE_OK);
    char attach[1100];
    snprintf(attach, sizeof attach, "ATTACH '%s' AS o", other);
    assert_int_equal(sqlite3_exec(db, attach, NULL, NULL, NULL), SQLITE_OK);
    sqlite3_stmt *st;
    assert_int_equal(sqlite3_prepare_v2(db,
                                        "SELECT count(*) FROM evaluations m JOIN o.evaluations r"
                                        " ON m.design_key = r.design_key AND m.created = r.created"
                                        " AND m.reason = r.reason AND m.metrics = r.metrics"
                                        " AND m.steps = r.steps WHERE m.id > 10 AND r.start = 1",
                                        -1, &st, NULL),
                     SQLITE_OK);
    assert_int_equal(sqlite3_step(st), SQLITE_ROW);
    assert_int_equal(sqlite3_column_int(st, 0), 5); /* the duplicate's second row is not there */
    sqlite3_finalize(st);
    sqlite3_close(db);
  }

  /* refusals: one line, nothing copied */
  char bad[512];
  path_of(bad, sizeof bad, "merge-other-digest.sqlite");
  sidetrack_journal b = NULL;
  assert_int_equal(sidetrack_journal_open(&b, bad, "fedcba9876543210", ND, KEYS, NC, 0, msg, sizeof msg),
                   SIDETRACK_OK);
  test_eval x;
  make_eval(&x, 7, 77, 0);
  assert_int_equal(sidetrack_journal_append(b, &x.ev), SIDETRACK_OK);
  sidetrack_journal_close(b);
  n = -1;
  assert_int_equal(sidetrack_journal_import(j, bad, &n), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 0);
  assert_non_null(strstr(msg, bad));
  assert_non_null(strstr(msg, "another problem (digest fedcba9876543210"));
  assert_null(strchr(msg, '\n'));
  const char *const other_keys[] = {"tool.L1", "operation.wob", "operation.speed"};
  path_of(bad, sizeof bad, "merge-other-keys.sqlite");
  assert_int_equal(sidetrack_journal_open(&b, bad, DIGEST, ND, other_keys, NC, 0, msg, sizeof msg),
                   SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_append(b, &x.ev), SIDETRACK_OK);
  sidetrack_journal_close(b);
  assert_int_equal(sidetrack_journal_import(j, bad, &n), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_non_null(strstr(msg, "design variables tool.L1,operation.wob,operation.speed"));
  assert_null(strchr(msg, '\n'));
  path_of(bad, sizeof bad, "merge-missing.sqlite");
  assert_int_equal(sidetrack_journal_import(j, bad, &n), SIDETRACK_EIO);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_non_null(strstr(msg, bad));
  assert_int_equal(sidetrack_journal_count(j), 15);
  assert_int_equal(sidetrack_journal_lookup(j, x.design, NULL, NULL, NULL, NULL, 0, NULL, NULL, NULL), 0);

  /* a broken row after good ones: rolled back, the cache forgets the good ones too */
  path_of(bad, sizeof bad, "merge-broken.sqlite");
  b = open_j(bad, 0);
  for (long k = 0; k < 4; k++) {
    test_eval t;
    make_eval(&t, 3, k, 0);
    assert_int_equal(sidetrack_journal_append(b, &t.ev), SIDETRACK_OK);
  }
  sidetrack_journal_close(b);
  {
    sqlite3 *db;
    assert_int_equal(sqlite3_open_v2(bad, &db, SQLITE_OPEN_READWRITE, NULL), SQLITE_OK);
    assert_int_equal(
        sqlite3_exec(db, "UPDATE evaluations SET metrics = '[1,2' WHERE id = 3", NULL, NULL, NULL),
        SQLITE_OK);
    sqlite3_close(db);
  }
  assert_int_equal(sidetrack_journal_import(j, bad, &n), SIDETRACK_EIO);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 0);
  assert_non_null(strstr(msg, "evaluation 3: malformed"));
  assert_int_equal(sidetrack_journal_count(j), 15);
  assert_int_equal(journal_rows(main_path), 15);
  for (long k = 0; k < 4; k++) {
    test_eval t;
    make_eval(&t, 3, k, 0);
    assert_int_equal(sidetrack_journal_lookup(j, t.design, NULL, NULL, NULL, NULL, 0, NULL, NULL, NULL), 0);
  }
  for (long k = 0; k < 5; k++) {
    test_eval t;
    make_eval(&t, 1, k, k == 3);
    expect_found(j, &t); /* the cache was rebuilt, with the earlier import */
  }
  /* still appendable after the rollback */
  test_eval after;
  make_eval(&after, 4, 40, 0);
  assert_int_equal(sidetrack_journal_append(j, &after.ev), SIDETRACK_OK);
  expect_found(j, &after);
  sidetrack_journal_close(j);

  /* a read-only handle cannot import */
  assert_int_equal(sidetrack_journal_open_read(&j, main_path, msg, sizeof msg), SIDETRACK_OK);
  assert_int_equal(sidetrack_journal_import(j, other, &n), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_non_null(strstr(msg, "read-only"));
  sidetrack_journal_close(j);

  /* reopened: every row answers, 16 in all */
  j = open_j(main_path, 1);
  assert_int_equal(sidetrack_journal_count(j), 16);
  for (long k = 0; k < 5; k++) {
    test_eval t;
    make_eval(&t, 1, k, k == 3);
    expect_found(j, &t);
  }
  sidetrack_journal_close(j);
  expect_integrity(main_path);
  assert_int_equal(sidetrack_journal_import(NULL, other, &n), SIDETRACK_EINVAL);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(NULL));

  /* into a fresh, empty journal: every distinct design of the other */
  char fresh[512];
  path_of(fresh, sizeof fresh, "merge-fresh.sqlite");
  j = open_j(fresh, 0);
  assert_int_equal(sidetrack_journal_import(j, other, &n), SIDETRACK_OK);
  snprintf(msg, sizeof msg, "%s", sidetrack_journal_errmsg(j));
  assert_int_equal(n, 10);
  assert_int_equal(sidetrack_journal_count(j), 10);
  for (long k = 0; k < 5; k++) {
    test_eval t;
    make_eval(&t, 1, k, k == 3);
    expect_found(j, &t);
  }
  sidetrack_journal_close(j);
  assert_int_equal(journal_rows(fresh), 10);
}

/* ----------------------------------------------------------- concurrency */

typedef struct {
  sidetrack_journal j;
  int thread;
  int errors;
} worker_arg;

#define NTHREADS 4
#define PER_THREAD 50

static void *worker(void *p) {
  worker_arg *w = p;
  for (long k = 0; k < PER_THREAD; k++) {
    test_eval t;
    make_eval(&t, w->thread, k, k % 10 == 9);
    if (sidetrack_journal_append(w->j, &t.ev) != SIDETRACK_OK) w->errors++;
    double m[NMAX];
    if (sidetrack_journal_lookup(w->j, t.design, m, NULL, NULL, NULL, 0, NULL, NULL, NULL) != 1) w->errors++;
    (void)sidetrack_journal_count(w->j);
  }
  return NULL;
}

static void threads(void **state) {
  (void)state;
  char path[512];
  path_of(path, sizeof path, "threads.sqlite");
  sidetrack_journal j = open_j(path, 0);
  pthread_t th[NTHREADS];
  worker_arg args[NTHREADS];
  for (int i = 0; i < NTHREADS; i++) {
    args[i] = (worker_arg){j, i, 0};
    assert_int_equal(pthread_create(&th[i], NULL, worker, &args[i]), 0);
  }
  for (int i = 0; i < NTHREADS; i++) {
    pthread_join(th[i], NULL);
    assert_int_equal(args[i].errors, 0);
  }
  assert_int_equal(sidetrack_journal_count(j), NTHREADS * PER_THREAD);
  sidetrack_journal_close(j);

  expect_integrity(path);
  assert_int_equal(sql_long(path, "SELECT count(*) FROM evaluations"), NTHREADS * PER_THREAD);
  assert_int_equal(sql_long(path, "SELECT count(DISTINCT design_key) FROM evaluations"),
                   NTHREADS * PER_THREAD);
  j = open_j(path, 1);
  assert_int_equal(sidetrack_journal_count(j), NTHREADS * PER_THREAD);
  for (int i = 0; i < NTHREADS; i++)
    for (long k = 0; k < PER_THREAD; k++) {
      test_eval t;
      make_eval(&t, i, k, k % 10 == 9);
      expect_found(j, &t);
    }
  sidetrack_journal_close(j);
}

/* ------------------------------------------------------------------ crash */

/* The child appends until killed; after each completed append it reports
 * the evaluation number through the pipe. */
static void child_loop(const char *path, int round, int fd) {
  sidetrack_journal j = NULL;
  char msg[256];
  if (sidetrack_journal_open(&j, path, DIGEST, ND, KEYS, NC, 1, msg, sizeof msg) != SIDETRACK_OK) _exit(2);
  for (long k = 0; k < 1000000; k++) {
    test_eval t;
    make_eval(&t, round, k, k % 5 == 4);
    if (sidetrack_journal_append(j, &t.ev) != SIDETRACK_OK) _exit(3);
    if (write(fd, &k, sizeof k) != (ssize_t)sizeof k) _exit(4);
  }
  _exit(0);
}

static void crash(void **state) {
  (void)state;
  char path[512];
  path_of(path, sizeof path, "crash.sqlite");
  sidetrack_journal j = open_j(path, 0);
  sidetrack_journal_close(j);
  srand((unsigned)time(NULL) ^ (unsigned)getpid());
  long acked[5];
  for (int round = 0; round < 5; round++) {
    int fds[2];
    assert_int_equal(pipe(fds), 0);
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
      close(fds[0]);
      child_loop(path, round, fds[1]);
    }
    close(fds[1]);
    struct timespec ts = {0, (long)(20 + rand() % 180) * 1000000L};
    nanosleep(&ts, NULL);
    assert_int_equal(kill(pid, SIGKILL), 0);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    long k, n = 0;
    while (read(fds[0], &k, sizeof k) == (ssize_t)sizeof k) n++;
    close(fds[0]);
    acked[round] = n;
  }

  expect_integrity(path);
  j = open_j(path, 1);
  long count = sidetrack_journal_count(j);
  long rows = sql_long(path, "SELECT count(*) FROM evaluations");
  assert_int_equal(count, rows);
  assert_int_equal(sql_long(path,
                            "SELECT count(*) FROM evaluations WHERE design_key IS NULL OR"
                            " design IS NULL OR metrics IS NULL OR constraints IS NULL OR"
                            " status IS NULL OR reason IS NULL OR steps IS NULL OR"
                            " rhs_evals IS NULL OR wall_s IS NULL OR created IS NULL OR"
                            " feasible IS NULL OR start IS NULL"),
                   0);
  assert_int_equal(sql_long(path,
                            "SELECT count(*) FROM evaluations WHERE status = 'ok' AND"
                            " objective IS NULL"),
                   0);
  long total_acked = 0;
  for (int round = 0; round < 5; round++) {
    /* every acknowledged append is there, at most one more per round */
    char sql[128];
    snprintf(sql, sizeof sql, "SELECT count(*) FROM evaluations WHERE start = %d", round);
    long n = sql_long(path, sql);
    assert_true(n >= acked[round] && n <= acked[round] + 1);
    for (long k = 0; k < n; k++) {
      test_eval t;
      make_eval(&t, round, k, k % 5 == 4);
      expect_found(j, &t);
    }
    total_acked += acked[round];
  }
  assert_true(total_acked > 0);
  print_message("crash: %ld rows after 5 kills, %ld acknowledged appends\n", rows, total_acked);
  sidetrack_journal_close(j);
  expect_integrity(path);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(round_trip),  cmocka_unit_test(refusals), cmocka_unit_test(export_csv),
      cmocka_unit_test(iterate),     cmocka_unit_test(threads),  cmocka_unit_test(crash),
      cmocka_unit_test(import_rank),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
