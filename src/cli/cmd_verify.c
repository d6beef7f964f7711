/*
 * cmd_verify.c -- `sidetrack verify`: re-simulation checks of an optimum or a front point.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

extern const cli_command cli_cmd_verify;

enum { OPT_POINT = CLI_OPT_COMMAND };

static const cli_option options[] = {
    {"point", 0, OPT_POINT, "I", "verify front point I of a pareto JSON (0, 1, ...; required for one)"},
    CLI_OPTION_JOBS,
    CLI_OPTION_JSON,
    CLI_OPTION_HELP,
    {0},
};

static int run_verify(const char *path, long point, const char *json, int jobs, char *msg, size_t msglen);

static int cmd_verify(int argc, char **argv) {
  long point = -1;
  char msg[1024];
  cli_parser cp;
  cli_begin(&cp, &cli_cmd_verify, argc, argv);
  const char *arg;
  for (int o; (o = cli_next(&cp, &arg)) != CLI_END;) {
    char *end = NULL;
    errno = 0;
    point = o == OPT_POINT && isdigit((unsigned char)arg[0]) ? strtol(arg, &end, 10) : -1;
    if (!end || *end || errno) {
      snprintf(msg, sizeof msg, "--point %.200s: expected a front index 0, 1, ...", arg);
      cp.stop = cli_fail(EXIT_USAGE, msg);
    }
  }
  if (cli_finish(&cp, 1, 1)) return cli_end(&cp);
  const char *path = cp.pos[0], *json = cp.common.json;
  int code = run_verify(path, point, json, (int)cp.common.jobs, msg, sizeof msg);
  cli_end(&cp);
  return code;
}

static int run_verify(const char *path, long point, const char *json, int jobs, char *msg, size_t msglen) {
  if (json && (probe_file(json, msg, msglen) != 0 || probe_distinct(json, path, msg, msglen) != 0))
    return cli_fail(EXIT_USAGE, msg);
  sidetrack_verify_report rep;
  memset(&rep, 0, sizeof rep);
  sidetrack_verify_options vo;
  sidetrack_verify_options_preset(&vo);
  vo.jobs = jobs; /* 0 (not given): one per core */
  sidetrack_verify_subject what = {path, point, NULL, NULL, NULL, 0};
  sidetrack_status st = sidetrack_verify(&what, &vo, &rep, msg, msglen);
  if (st == SIDETRACK_OK && cli_interrupted()) /* the checks cut short say nothing */
    st = SIDETRACK_EINTERRUPTED, snprintf(msg, msglen, "%s: interrupted", path);
  if (st != SIDETRACK_OK) {
    sidetrack_verify_report_free(&rep);
    return cli_fail(cli_status_code(st), msg);
  }
  int code = rep.verified ? 0 : EXIT_FAIL;
  if (json && sidetrack_write_verify_json(json, &rep, msg, msglen) != SIDETRACK_OK)
    code = cli_fail(EXIT_USAGE, msg);
  if (!json || strcmp(json, "-") != 0) {
    if (point >= 0)
      printf("sidetrack verify %s --point %ld\n", path, point);
    else
      printf("sidetrack verify %s\n", path);
    print_verify(stdout, &rep);
  }
  if (code == EXIT_FAIL) {
    size_t nfail = 0;
    for (size_t i = 0; i < rep.nchecks; i++) nfail += !rep.checks[i].pass;
    snprintf(msg, msglen, "%s: not verified: %zu of %zu checks failed", path, nfail, rep.nchecks);
    cli_fail(EXIT_FAIL, msg);
  }
  sidetrack_verify_report_free(&rep);
  return code;
}

const cli_command cli_cmd_verify = {
    "verify",
    NULL,
    "RESULT.json",
    "re-simulate an optimum or a front point and check that it holds",
    "Re-simulates the best design of an optimise JSON, or front point --point I of a\n"
    "pareto JSON: the same settings (exactly reproduced), tighter tolerances, the\n"
    "other integrator, twice the duration, and +-1 % of each design range (no\n"
    "feasible neighbour better beyond the tolerance); prints the checks. On a\n"
    "robust optimum (a problem with [uncertain]) every check evaluates the design\n"
    "on the problem's samples (--jobs threads) and compares the statistics;\n"
    "twice the samples is then stated.",
    options,
    "sidetrack verify results/min-overcut.json\n"
    "sidetrack verify results/pareto-overcut-vs-clearance.json --point 3\n"
    "sidetrack verify results/robust-min-overcut.json --jobs 2",
    "0 verified (every check passed)\n"
    "1 not verified, or a re-simulation failed\n"
    "2 bad input (unreadable or malformed RESULT.json, --point out of range)",
    cmd_verify,
};
