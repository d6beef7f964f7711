/*
 * test_cli -- the CLI's study driver and option tables (src/cli/study.c,
 * options.c): the one rule from a run's status to the exit status (stopped
 * wins, then cli_status_code: 1 the simulation failed, 2 bad input or
 * output), the verdict of a serial run, and option values bound by the
 * option table (the field, the range, the message's option, the defaults
 * of options not given); the driver's journal files of the ranks (the
 * run's own for a handle that names its rank files, the batch's open
 * journal taking the ranks' files before it is closed), a result read as
 * the input of verify, the messages of a stopped row study.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"

/* ---- status -> exit status */

static void test_exit_code_rule(void **state) {
  (void)state;
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_OK), 0);
  /* the simulation failed: 1 */
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_ESOLVER), EXIT_FAIL);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_ESTEPS), EXIT_FAIL);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_ENONFINITE), EXIT_FAIL);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_ENOMEM), EXIT_FAIL);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EDOMAIN), EXIT_FAIL);
  /* bad input, a journal or output that cannot be written: 2 */
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EIO), EXIT_USAGE);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EINVAL), EXIT_USAGE);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_ESYNTAX), EXIT_USAGE);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EKEY), EXIT_USAGE);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EUNIT), EXIT_USAGE);
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EGEOMETRY), EXIT_USAGE);
  /* interrupted (no signal in this process: 128 + SIGINT) */
  assert_int_equal(cli_study_exit_code(0, SIDETRACK_EINTERRUPTED), 130);
  /* a stop is no failure: it wins over the status of the run it cut short */
  assert_int_equal(cli_study_exit_code(1, SIDETRACK_OK), 130);
  assert_int_equal(cli_study_exit_code(1, SIDETRACK_ESOLVER), 130);
  assert_int_equal(cli_study_exit_code(1, SIDETRACK_EIO), 130);
  /* the same rule as every other command's */
  for (int st = SIDETRACK_OK; st <= SIDETRACK_EINTERRUPTED; st++)
    assert_int_equal(cli_study_exit_code(0, (sidetrack_status)st), cli_status_code((sidetrack_status)st));
}

/* A serial run's verdict: the status of cli_study_ran is the rule's, its
 * flags say what cli_study_verdict reports. */
static void test_study_ran_serial(void **state) {
  (void)state;
  cli_study s;
  memset(&s, 0, sizeof s);
  s.nranks = 1;
  s.problem = "p.ini";
  assert_int_equal(cli_study_ran(&s, SIDETRACK_OK, 0), 0);
  assert_int_equal(s.ran, 1);
  assert_int_equal(cli_study_verdict(&s, "unused", "unused"), 0);

  assert_int_equal(cli_study_ran(&s, SIDETRACK_EIO, 0), EXIT_USAGE);
  assert_int_equal(s.own, 1);
  assert_int_equal(s.failed, EXIT_USAGE);
  assert_int_equal(s.stopped, 0);
  assert_int_equal(cli_study_verdict(&s, "journal: disk full", "unused"), EXIT_USAGE);

  assert_int_equal(cli_study_ran(&s, SIDETRACK_ENOMEM, 0), EXIT_FAIL);
  assert_int_equal(cli_study_verdict(&s, "out of memory", "unused"), EXIT_FAIL);

  assert_int_equal(cli_study_ran(&s, SIDETRACK_ESOLVER, 1), 130);
  assert_int_equal(s.stopped, 1);
  assert_int_equal(cli_study_verdict(&s, "unused", "interrupted"), 130);
}

/* ---- option values bound by the table */

typedef struct {
  long n;
  double x;
  int flag;
  const char *path, *name, *algorithm;
} bound;

static int upper_only(const char *opt, const char *text, void *field) {
  if (!text[0] || text[0] < 'A' || text[0] > 'Z') return cli_fail(EXIT_USAGE, opt);
  *(const char **)field = text;
  return 0;
}

static const cli_option test_options[] = {
    {"n", 0, 300, "N", "a count", CLI_LONG(bound, n, 2, 10)},
    {"x", 0, 301, "X", "a fraction", CLI_DOUBLE(bound, x, 0, 1)},
    {"flag", 0, 302, NULL, "a flag", CLI_FLAG(bound, flag)},
    {"path", 0, 303, "PATH|-", "a path", CLI_PATH(bound, path, 1)},
    {"name", 0, 304, "NAME", "a name", CLI_STRING(bound, name)},
    {"upper", 0, 305, "U", "a callback", CLI_CALLBACK(bound, algorithm, upper_only)},
    {"free", 0, 306, "V", "not bound", CLI_UNBOUND},
    CLI_OPTION_JOBS,
    CLI_OPTION_HELP,
    {0},
};

static int noop(int argc, char **argv) {
  (void)argc, (void)argv;
  return 0;
}

static const cli_command test_command = {"test",       NULL, "ARG", "a test", "A test.",
                                         test_options, "",   "",    noop};

/* Parse ARGS (after the command name) into *b, defaults first; returns
 * cli_end's status, npos the positional count. */
static int parse(bound *b, size_t *npos, const char *const *args) {
  char *argv[16];
  int argc = 0;
  argv[argc++] = (char *)"test";
  for (; args[argc - 1] && argc < 15; argc++) argv[argc] = (char *)args[argc - 1];
  argv[argc] = NULL;
  b->n = 7, b->x = -1, b->flag = 0, b->path = b->name = b->algorithm = "default";
  cli_parser cp;
  cli_begin(&cp, &test_command, argc - 1, argv + 1);
  cli_parse(&cp, b, 1, 1);
  *npos = cp.npos;
  return cli_end(&cp);
}

static void test_bound_values(void **state) {
  (void)state;
  bound b;
  size_t npos = 0;
  const char *all[] = {"--n", "3",       "--x=0.25", "--flag", "--path", "-",       "--name",
                       "nm",  "--upper", "COBYLA",   "-j",     "4",      "pos.ini", NULL};
  assert_int_equal(parse(&b, &npos, all), 0);
  assert_int_equal(b.n, 3);
  assert_true(b.x == 0.25);
  assert_int_equal(b.flag, 1);
  assert_string_equal(b.path, "-");
  assert_string_equal(b.name, "nm");
  assert_string_equal(b.algorithm, "COBYLA");
  assert_int_equal(npos, 1);

  /* options not given keep the command's defaults */
  const char *none[] = {"pos.ini", NULL};
  assert_int_equal(parse(&b, &npos, none), 0);
  assert_int_equal(b.n, 7);
  assert_true(b.x == -1);
  assert_int_equal(b.flag, 0);
  assert_string_equal(b.path, "default");
  assert_string_equal(b.name, "default");
}

static void test_bound_refusals(void **state) {
  (void)state;
  bound b;
  size_t npos = 0;
  /* the range of a number, both ends */
  const char *low[] = {"--n", "1", "p", NULL}, *high[] = {"--n", "11", "p", NULL},
             *frac[] = {"--x", "1.5", "p", NULL}, *word[] = {"--n", "3x", "p", NULL};
  assert_int_equal(parse(&b, &npos, low), EXIT_USAGE);
  assert_int_equal(b.n, 7); /* a refused value leaves the field alone */
  assert_int_equal(parse(&b, &npos, high), EXIT_USAGE);
  assert_int_equal(parse(&b, &npos, frac), EXIT_USAGE);
  assert_int_equal(parse(&b, &npos, word), EXIT_USAGE);
  const char *ten[] = {"--n", "10", "p", NULL}, *two[] = {"--n", "2", "p", NULL};
  assert_int_equal(parse(&b, &npos, ten), 0);
  assert_int_equal(b.n, 10);
  assert_int_equal(parse(&b, &npos, two), 0);
  assert_int_equal(b.n, 2);
  /* a path: not empty, not an option forgotten its value */
  const char *empty[] = {"--path", "", "p", NULL}, *opt[] = {"--path", "--flag", "p", NULL};
  assert_int_equal(parse(&b, &npos, empty), EXIT_USAGE);
  assert_int_equal(parse(&b, &npos, opt), EXIT_USAGE);
  /* a callback's verdict */
  const char *lower[] = {"--upper", "cobyla", "p", NULL};
  assert_int_equal(parse(&b, &npos, lower), EXIT_USAGE);
  assert_string_equal(b.algorithm, "default");
  /* a refused option stops the parse: the positional count is not checked */
  const char *stop[] = {"--n", "0", NULL};
  assert_int_equal(parse(&b, &npos, stop), EXIT_USAGE);
  /* the positional count after a clean parse */
  const char *missing[] = {"--n", "3", NULL};
  assert_int_equal(parse(&b, &npos, missing), EXIT_USAGE);
}

/* An unbound option of a bound table: cli_next hands it to the command. */
static void test_unbound_option(void **state) {
  (void)state;
  char *argv[] = {(char *)"test", (char *)"--free", (char *)"v", (char *)"--n",
                  (char *)"4",    (char *)"p",      NULL};
  bound b = {7, 0, 0, NULL, NULL, NULL};
  cli_parser cp;
  cli_begin(&cp, &test_command, 5, argv + 1);
  cp.values = &b;
  const char *arg = NULL;
  assert_int_equal(cli_next(&cp, &arg), 306);
  assert_string_equal(arg, "v");
  assert_int_equal(cli_next(&cp, &arg), CLI_END); /* --n bound, p positional */
  assert_int_equal(b.n, 4);
  assert_int_equal(cli_finish(&cp, 1, 1), 0);
  assert_int_equal(cli_end(&cp), 0);
}

/* ---- the driver: journals, result inputs, messages */

/* Standard error of what runs between capture_begin and capture_end. */
static char captured[4096];
static int saved_stderr = -1;
static char capture_path[64];

static void capture_begin(void) {
  snprintf(capture_path, sizeof capture_path, "/tmp/test_cli_errXXXXXX");
  int fd = mkstemp(capture_path);
  assert_true(fd >= 0);
  fflush(stderr);
  saved_stderr = dup(2);
  dup2(fd, 2);
  close(fd);
}

static const char *capture_end(void) {
  fflush(stderr);
  dup2(saved_stderr, 2);
  close(saved_stderr);
  FILE *f = fopen(capture_path, "r");
  size_t n = f ? fread(captured, 1, sizeof captured - 1, f) : 0;
  captured[n] = '\0';
  if (f) fclose(f);
  remove(capture_path);
  return captured;
}

static void test_rank_journal(void **state) {
  (void)state;
  char out[64] = "x";
  cli_rank_journal("run.sqlite", 0, 2, out, sizeof out);
  assert_string_equal(out, "run.sqlite");
  cli_rank_journal("run.sqlite", 1, 2, out, sizeof out);
  assert_string_equal(out, "run.sqlite.rank1");
  /* a name that does not fit is no name, not a cut one (another file) */
  cli_rank_journal("run.sqlite", 1, 2, out, 12);
  assert_string_equal(out, "");
}

/* A study handle that records what the driver gives it. */
typedef struct {
  char journal[64];
  int resume, jobs, progress, merged, destroyed, order, merge_rc;
  int merge_nranks;
  char merge_path[64];
} fake;

static sidetrack_status fake_jobs(void *h, int jobs) {
  ((fake *)h)->jobs = jobs;
  return SIDETRACK_OK;
}
static sidetrack_status fake_journal(void *h, const char *path, int resume) {
  fake *f = h;
  snprintf(f->journal, sizeof f->journal, "%s", path);
  f->resume = resume;
  return SIDETRACK_OK;
}
static sidetrack_status fake_ranks(void *h, int rank, int nranks, sidetrack_allgather_fn fn, void *ud) {
  (void)h, (void)rank, (void)nranks, (void)fn, (void)ud;
  return SIDETRACK_OK;
}
static sidetrack_status fake_progress(void *h, sidetrack_progress_fn fn, void *ud) {
  (void)fn, (void)ud;
  ((fake *)h)->progress = 1;
  return SIDETRACK_OK;
}
static int fake_merge(void *h, const char *path, int nranks, char *msg, size_t n) {
  fake *f = h;
  f->merged = ++f->order;
  f->merge_nranks = nranks;
  snprintf(f->merge_path, sizeof f->merge_path, "%s", path);
  if (f->merge_rc) snprintf(msg, n, "cannot import");
  return f->merge_rc;
}
static void fake_destroy(void *h) {
  fake *f = h;
  f->destroyed = ++f->order;
}

static void test_attach_journal_of_handle(void **state) {
  (void)state;
  cli_parser cp;
  memset(&cp, 0, sizeof cp);
  cp.common.jobs = 3, cp.common.resume = 1, cp.common.quiet = 1;
  cli_study_ops ops = {.set_jobs = fake_jobs,
                       .set_journal = fake_journal,
                       .set_ranks = fake_ranks,
                       .set_progress = fake_progress,
                       .destroy = fake_destroy};
  for (int names = 0; names < 2; names++) {
    cli_study s;
    memset(&s, 0, sizeof s);
    s.cp = &cp, s.nranks = 1, s.rank = 0;
    snprintf(s.jpath, sizeof s.jpath, "run.sqlite");
    snprintf(s.myjournal, sizeof s.myjournal, "run.sqlite.rank1");
    ops.names_rank_files = names;
    fake f;
    memset(&f, 0, sizeof f);
    assert_int_equal(cli_study_attach(&s, &f, &ops, NULL, NULL), 0);
    /* a handle that names its rank files gets the run's journal */
    assert_string_equal(f.journal, names ? "run.sqlite" : "run.sqlite.rank1");
    assert_int_equal(f.resume, 1);
    assert_int_equal(f.jobs, 3);
    assert_int_equal(f.progress, 1); /* rank 0 */
  }
}

/* The end of a run on two ranks with a handle that holds its journal open:
 * rank 0 merges the ranks' files into it before destroying it. */
static void test_end_merge_into(void **state) {
  (void)state;
  cli_study_ops ops = {.set_journal = fake_journal,
                       .set_ranks = fake_ranks,
                       .set_progress = fake_progress,
                       .destroy = fake_destroy,
                       .merge_into = fake_merge};
  struct {
    int rank, failed, merge_rc, code, want_code, want_merged;
  } cases[] = {
      {0, 0, 0, 0, 0, 1},                         /* merged, then destroyed */
      {0, 0, -1, 0, EXIT_USAGE, 1},               /* a merge that fails: exit 2 */
      {0, 0, -1, 130, 130, 1},                    /* ... not over another status */
      {0, EXIT_FAIL, 0, EXIT_FAIL, EXIT_FAIL, 0}, /* failed: the files are kept */
      {1, 0, 0, 0, 0, 0},                         /* only rank 0 merges */
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    cli_study s;
    memset(&s, 0, sizeof s);
    fake f;
    memset(&f, 0, sizeof f);
    f.merge_rc = cases[i].merge_rc;
    s.rank = cases[i].rank, s.nranks = 2, s.ran = 1, s.failed = cases[i].failed;
    s.handle = &f, s.ops = &ops;
    snprintf(s.jpath, sizeof s.jpath, "run.sqlite");
    capture_begin();
    int code = cli_study_end(&s, cases[i].code);
    const char *err = capture_end();
    assert_int_equal(code, cases[i].want_code);
    assert_int_equal(f.merged != 0, cases[i].want_merged);
    assert_true(f.destroyed > f.merged); /* the journal still open while merging */
    assert_null(s.handle);
    if (cases[i].want_merged) {
      assert_string_equal(f.merge_path, "run.sqlite");
      assert_int_equal(f.merge_nranks, 2);
    }
    if (cases[i].merge_rc)
      assert_non_null(strstr(err, "merging the ranks' journals: cannot import"));
    else
      assert_string_equal(err, "");
  }
}

/* verify's driver: the result file is the input, no problem is loaded and
 * --json may not overwrite it. */
static void test_begin_reads_result(void **state) {
  (void)state;
  char in[64];
  snprintf(in, sizeof in, "/tmp/test_cli_inXXXXXX");
  int fd = mkstemp(in);
  assert_true(fd >= 0);
  close(fd);
  char out[80];
  snprintf(out, sizeof out, "%s.out.json", in);
  const char *pos[1] = {in};
  cli_parser cp;
  memset(&cp, 0, sizeof cp);
  cp.pos = pos, cp.npos = 1;

  cli_study s = {.reads_result = 1};
  cp.common.json = in;
  capture_begin();
  int code = cli_study_begin(&s, &cp, NULL, NULL);
  const char *err = capture_end();
  assert_int_equal(code, EXIT_USAGE);
  assert_non_null(strstr(err, "it is the same file as the input"));
  assert_int_equal(cli_study_end(&s, code), EXIT_USAGE);

  cli_study t = {.reads_result = 1};
  cp.common.json = out;
  assert_int_equal(cli_study_begin(&t, &cp, NULL, NULL), 0);
  assert_null(t.pb); /* no problem file to load */
  assert_string_equal(t.problem, in);
  assert_int_equal(t.nranks, 1);
  assert_int_equal(cli_study_end(&t, 0), 0);
  remove(out);
  remove(in);
}

/* A handle whose messages name what failed: printed whole; another one's
 * after the problem. */
static void test_verdict_message(void **state) {
  (void)state;
  for (int whole = 0; whole < 2; whole++) {
    cli_study s;
    memset(&s, 0, sizeof s);
    s.nranks = 1, s.problem = "p.ini", s.errmsg_whole = whole;
    cli_study_ran(&s, SIDETRACK_EIO, 0);
    capture_begin();
    int code = cli_study_verdict(&s, "r.json: cannot read", "unused");
    const char *err = capture_end();
    assert_int_equal(code, EXIT_USAGE);
    assert_string_equal(
        err, whole ? "sidetrack: r.json: cannot read\n" : "sidetrack: p.ini: r.json: cannot read\n");
  }
}

/* The row studies' progress counts the failed rows; a stop counts the rows
 * that finished here. */
static void test_rows(void **state) {
  (void)state;
  progress_state ps;
  memset(&ps, 0, sizeof ps);
  ps.live = 1, ps.tty = 1, ps.unit = "";
  clock_gettime(CLOCK_MONOTONIC, &ps.t0);
  cli_row_progress rp = {&ps, 0};
  sidetrack_evaluation ok, bad;
  memset(&ok, 0, sizeof ok);
  memset(&bad, 0, sizeof bad);
  ok.status = SIDETRACK_EVAL_OK;
  bad.status = SIDETRACK_EVAL_FAILED;
  capture_begin();
  cli_on_row(&rp, &bad, 1, 4, 0, 0);
  cli_on_row(&rp, &ok, 2, 4, 0, 0);
  cli_on_row(&rp, &bad, 3, 4, 0, 0);
  const char *err = capture_end();
  assert_int_equal(rp.failed, 2);
  assert_non_null(strstr(err, "2 failed"));
  assert_null(strstr(err, "3 failed"));

  sidetrack_eval_status st[4] = {SIDETRACK_EVAL_OK, SIDETRACK_EVAL_FAILED, SIDETRACK_EVAL_SKIPPED,
                                 SIDETRACK_EVAL_OK};
  char msg[512];
  cli_rows_stopped(msg, sizeof msg, st, 4, 7);
  assert_string_equal(
      msg,
      "interrupted after 3 of 4 points (7 simulations): the journal keeps every finished one; "
      "rerun with --resume");
  cli_rows_stopped(msg, sizeof msg, NULL, 4, 0); /* no status yet: none finished */
  assert_non_null(strstr(msg, "after 0 of 4 points"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_exit_code_rule),
      cmocka_unit_test(test_study_ran_serial),
      cmocka_unit_test(test_bound_values),
      cmocka_unit_test(test_bound_refusals),
      cmocka_unit_test(test_unbound_option),
      cmocka_unit_test(test_rank_journal),
      cmocka_unit_test(test_attach_journal_of_handle),
      cmocka_unit_test(test_end_merge_into),
      cmocka_unit_test(test_begin_reads_result),
      cmocka_unit_test(test_verdict_message),
      cmocka_unit_test(test_rows),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
