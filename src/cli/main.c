/*
 * main.c -- the `sidetrack` command line: a pure client of sidetrack.h.
 * Maps command names to their cmd_* functions (one file each, cmd_NAME.c).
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

static void usage(FILE *f) {
  fprintf(f,
          "usage: sidetrack simulate PROBLEM [--set KEY=VALUE]... [--json PATH|-] [--csv DIR]\n"
          "                          [--plot DIR]\n"
          "       sidetrack optimise PROBLEM [--algorithm A] [--max-evaluations N] [--seed S]\n"
          "                          [--starts N] [--jobs N] [--journal FILE] [--resume]\n"
          "                          [--json PATH|-] [--set KEY=VALUE]... [--quiet]\n"
          "                          [--verify]\n"
          "       sidetrack pareto PROBLEM [--points N] [--method epsilon|weighted] [--jobs N]\n"
          "                          [--journal FILE] [--resume] [--json PATH|-] [--plot PATH]\n"
          "                          [--csv PATH] [--algorithm A] [--max-evaluations N]\n"
          "                          [--set KEY=VALUE]... [--quiet]\n"
          "       sidetrack verify RESULT.json [--point I] [--json PATH|-]\n"
          "       sidetrack journal FILE [--csv PATH|-]\n"
          "       sidetrack keys            list every problem-file key, its SI unit and source\n"
          "       sidetrack uq PROBLEM [--samples N] [...]   (see sidetrack uq --help)\n"
          "       sidetrack calibrate PROBLEM [--starts N] [...]   (see sidetrack calibrate --help)\n"
          "       sidetrack --version | --help\n"
          "\n"
          "simulate  runs the three milling stages of PROBLEM (an INI problem file), the\n"
          "          stage-3 beam-column and the window model of Eq. 59, and prints a summary.\n"
          "  --set KEY=VALUE  override a key, e.g. --set \"tool.L2=250 mm\" (bare number = SI)\n"
          "  --json PATH|-    write the result as JSON (\"-\": JSON is all of standard output)\n"
          "  --csv DIR        write stage1.csv, stage2.csv, stage3.csv time series\n"
          "  --plot DIR       draw the paper's figures (PNG and SVG)\n"
          "\n"
          "optimise  searches the [design] variables of PROBLEM for the best [objective]\n"
          "          under its [constraints] with NLopt; every evaluation goes to an SQLite\n"
          "          journal (default NAME.journal.sqlite next to --json or in the working\n"
          "          directory); --resume answers evaluations already journaled from it.\n"
          "  --algorithm A    cobyla (default), neldermead, sbplx, bobyqa, direct, crs2, isres,\n"
          "                   mlsl\n"
          "  --starts N       N local searches from seeded start points, run on --jobs threads\n"
          "                   (default: one per core)\n"
          "  --seed S         seed of the stochastic algorithms and of the start points\n"
          "  --verify         re-simulate the best design at the end (see verify)\n"
          "pareto    traces the front of PROBLEM's two objectives: the anchors (each\n"
          "          objective alone), then --points - 2 sub-problems (epsilon bounds or\n"
          "          weights between them) on --jobs threads; under mpirun the\n"
          "          sub-problems are spread over the ranks and rank 0 merges\n"
          "verify    re-simulates an optimum (optimise JSON) or a front point (pareto\n"
          "          JSON, --point I): same settings, tighter tolerances, the other\n"
          "          integrator, twice the duration, +-1 %% of each range;\n"
          "          exit 0 verified, 1 not\n"
          "journal   lists a journal, or exports it as CSV\n"
          "exit status: 0 ok, 1 simulation failed or no feasible design, 2 bad input,\n"
          "             130 interrupted (Ctrl-C; the journal is kept, --resume continues)\n");
}

static const struct {
  const char *name;
  int (*fn)(int argc, char **argv);
} commands[] = {
    {"simulate", cmd_simulate},   {"optimise", cmd_optimise},
    {"optimize", cmd_optimise},   {"pareto", cmd_pareto},
    {"verify", cmd_verify},       {"journal", cmd_journal},
    {"keys", cmd_keys},           {"uq", cmd_uq},
    {"calibrate", cmd_calibrate},
};

int main(int argc, char **argv) {
  if (argc < 2) {
    usage(stderr);
    return EXIT_USAGE;
  }
  const char *cmd = argv[1];
  if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0 || strcmp(cmd, "help") == 0) {
    usage(stdout);
    return 0;
  }
  if (strcmp(cmd, "--version") == 0) {
    printf("sidetrack %s\n", SIDETRACK_VERSION);
    return 0;
  }
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (strcmp(cmd, commands[i].name) == 0) return commands[i].fn(argc - 2, argv + 2);
  char msg[256];
  snprintf(msg, sizeof msg,
           "%s: unknown command (simulate, optimise, pareto, verify, journal, keys, uq, calibrate; see "
           "sidetrack --help)",
           cmd);
  return cli_fail(EXIT_USAGE, msg);
}
