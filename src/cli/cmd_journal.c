/*
 * cmd_journal.c -- `sidetrack journal`: list or export a journal of evaluations.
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

int cmd_journal(int argc, char **argv) {
  const char *path = NULL, *csv = NULL;
  char msg[1024];
  for (int i = 0; i < argc; i++) {
    if (strcmp(argv[i], "--csv") == 0) {
      if (i + 1 >= argc) return cli_fail(EXIT_USAGE, "--csv: missing argument (PATH or -)");
      csv = argv[++i];
    } else if (argv[i][0] == '-' && argv[i][1]) {
      snprintf(msg, sizeof msg, "%s: unknown option (see sidetrack --help)", argv[i]);
      return cli_fail(EXIT_USAGE, msg);
    } else if (!path) {
      path = argv[i];
    } else {
      return cli_fail(EXIT_USAGE, "journal: one FILE only");
    }
  }
  if (!path) return cli_fail(EXIT_USAGE, "journal: missing FILE (see sidetrack --help)");
  sidetrack_journal j = NULL;
  if (sidetrack_journal_open_read(&j, path, msg, sizeof msg) != SIDETRACK_OK)
    return cli_fail(EXIT_USAGE, msg);
  int code = 0;
  sidetrack_status st = sidetrack_journal_export_path(j, csv ? csv : "-", csv != NULL, msg, sizeof msg);
  if (st != SIDETRACK_OK) code = cli_fail(cli_status_code(st), msg); /* a malformed row is bad input: 2 */
  sidetrack_journal_close(j);
  return code;
}
