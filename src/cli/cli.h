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

/* MPI for the studies built on sidetrack_batch (sweep, sensitivity, uq,
 * calibrate). cli_mpi_begin initialises MPI only under a launcher
 * (OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK set), else *rank = 0,
 * *nranks = 1 and nothing happens; cli_mpi_end finalises what it began.
 * cli_mpi_allgather is a sidetrack_allgather_fn for
 * sidetrack_batch_set_ranks. cli_mpi_any returns 1 on every rank when
 * `bad` is non-zero on any rank (so no rank waits for a failed one). */
void cli_mpi_begin(int *rank, int *nranks);
void cli_mpi_end(void);
int cli_mpi_allgather(void *ud, const void *send, size_t bytes, void *recv);
int cli_mpi_any(int bad);
/* The journal of a rank: PATH for rank 0, PATH.rankN for the others. */
void cli_rank_journal(const char *path, int rank, char *out, size_t n);
/* On rank 0 after a distributed run: import PATH.rank1 .. PATH.rank(n-1)
 * into PATH (a batch journal: digest and keys as the batch's) and remove
 * each merged file with its -wal/-shm. 0, or -1 with the reason in msg. */
int cli_merge_rank_journals(const char *path, int nranks, const char *digest, size_t nkeys,
                            const char *const *keys, char *msg, size_t n);

/* The commands (argv after the command name). */
int cmd_simulate(int argc, char **argv);
int cmd_optimise(int argc, char **argv);
int cmd_pareto(int argc, char **argv);
int cmd_verify(int argc, char **argv);
int cmd_journal(int argc, char **argv);
int cmd_keys(int argc, char **argv);
int cmd_uq(int argc, char **argv);
int cmd_calibrate(int argc, char **argv);

#endif
