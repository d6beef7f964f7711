/*
 * test_cli -- the CLI's study driver and option tables (src/cli/study.c,
 * options.c): the one rule from a run's status to the exit status (stopped
 * wins, then cli_status_code: 1 the simulation failed, 2 bad input or
 * output), the verdict of a serial run, and option values bound by the
 * option table (the field, the range, the message's option, the defaults
 * of options not given).
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <string.h>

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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_exit_code_rule), cmocka_unit_test(test_study_ran_serial),
      cmocka_unit_test(test_bound_values),   cmocka_unit_test(test_bound_refusals),
      cmocka_unit_test(test_unbound_option),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
