/*
 * cli.h -- what the command files of the `sidetrack` CLI share (git's
 * builtin.h). The CLI is a pure client of sidetrack.h: nothing here reaches
 * into the library's internals. One command per file, cmd_NAME.c, with its
 * usage text beside its code; main.c maps names to cmd_* functions.
 *
 * Exit status: 0 success, 1 the simulation failed (solver, step budget) or
 * no feasible design, 2 bad input (usage, problem file, values, output
 * paths), 130 interrupted. Every error is one line on stderr:
 * "sidetrack: MESSAGE".
 */
#ifndef SIDETRACK_CLI_H
#define SIDETRACK_CLI_H

#include "sidetrack.h"

#include <stddef.h>
#include <stdio.h>
#include <time.h>

enum { EXIT_FAIL = 1, EXIT_USAGE = 2 };

/* Print "sidetrack: MSG" on stderr and return code. */
int cli_fail(int code, const char *msg);
/* Fail early, before computing, when an output file or directory cannot be
 * created: 0 ok, -1 with the reason in msg. */
int probe_file(const char *path, char *msg, size_t n);
int probe_dir(const char *dir, char *msg, size_t n);
/* Hostile paths (issue 10): an output that names the input in (-1 with
 * "OUT: cannot write: it is the same file as the input IN"), an empty
 * --journal. */
int probe_distinct(const char *out, const char *in, char *msg, size_t n);
int probe_journal(const char *journal, char *msg, size_t n);
/* Signals: SIGINT, SIGTERM, SIGHUP: the first stops the running simulation
 * within one integrator step and the study after it (exit 128 + signal:
 * 130 for Ctrl-C); the second removes the temporaries and exits at once.
 * SIGXFSZ is ignored: a write past RLIMIT_FSIZE fails with EFBIG. */
void cli_install_signals(void);
int cli_interrupted(void);
int cli_interrupt_code(void);
/* The exit code of a library status: 0, 1 (the simulation failed), 2 (bad
 * input, output paths), 128 + signal (interrupted). */
int cli_status_code(sidetrack_status st);
/* At exit: standard output flushed and checked (a full disk is exit 2). */
int cli_finish(int code);
/* Load PROBLEM and apply every "--set KEY=VALUE" of argv; then validate
 * (study = 1: the whole problem, 0: the model values only). */
int load_problem(sidetrack_problem pb, const char *problem, int argc, char **argv, int study);
/* Default journal: NAME.journal.sqlite beside the JSON output, else in the
 * working directory, NAME from the problem file. */
void default_journal(const char *problem, const char *json, char *out, size_t n);
/* The live progress line of the studies (stderr, only on a terminal). */
typedef struct {
  int live;
  struct timespec t0;
  const char *unit;
} progress_state;
double elapsed(const struct timespec *t0);
void on_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best, int feasible);
/* The table of verify's checks. */
void print_verify(FILE *f, const sidetrack_verify_report *rep);

/* The commands (argv after the command name). */
int cmd_simulate(int argc, char **argv);
int cmd_optimise(int argc, char **argv);
int cmd_pareto(int argc, char **argv);
int cmd_verify(int argc, char **argv);
int cmd_journal(int argc, char **argv);
int cmd_keys(int argc, char **argv);

#endif
