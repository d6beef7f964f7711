/*
 * cmd_verify.c -- `sidetrack verify`: re-simulation checks of an optimum or a front point.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int cmd_verify(int argc, char **argv) {
  const char *path = NULL, *json = NULL;
  long point = -1;
  char msg[1024];
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--json") == 0 || strcmp(a, "--point") == 0) {
      if (i + 1 >= argc) {
        snprintf(msg, sizeof msg, "%s: missing argument (see sidetrack --help)", a);
        return cli_fail(EXIT_USAGE, msg);
      }
      const char *v = argv[++i];
      if (strcmp(a, "--json") == 0) {
        json = v;
      } else {
        char *end = NULL;
        errno = 0;
        point = strtol(v, &end, 10);
        if (!*v || *end || errno || point < 0) {
          snprintf(msg, sizeof msg, "--point %s: expected a front index 0, 1, ...", v);
          return cli_fail(EXIT_USAGE, msg);
        }
      }
    } else if (a[0] == '-' && a[1] != '\0') {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", a);
      return cli_fail(EXIT_USAGE, msg);
    } else if (!path) {
      path = a;
    } else {
      return cli_fail(EXIT_USAGE, "verify: one RESULT.json only");
    }
  }
  if (!path) return cli_fail(EXIT_USAGE, "verify: missing RESULT.json (see sidetrack --help)");
  if (json && (probe_file(json, msg, sizeof msg) != 0 || probe_distinct(json, path, msg, sizeof msg) != 0))
    return cli_fail(EXIT_USAGE, msg);
  sidetrack_verify_report rep;
  memset(&rep, 0, sizeof rep);
  sidetrack_status st = sidetrack_verify_file(path, point, &rep, msg, sizeof msg);
  if (st == SIDETRACK_OK && cli_interrupted()) /* the checks cut short say nothing */
    st = SIDETRACK_EINTERRUPTED, snprintf(msg, sizeof msg, "%s: interrupted", path);
  if (st != SIDETRACK_OK) {
    sidetrack_verify_report_free(&rep);
    return cli_fail(cli_status_code(st), msg);
  }
  int code = rep.verified ? 0 : EXIT_FAIL;
  if (json && sidetrack_write_verify_json(json, &rep, msg, sizeof msg) != SIDETRACK_OK)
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
    snprintf(msg, sizeof msg, "%s: not verified: %zu of %zu checks failed", path, nfail, rep.nchecks);
    cli_fail(EXIT_FAIL, msg);
  }
  sidetrack_verify_report_free(&rep);
  return code;
}
