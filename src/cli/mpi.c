/*
 * mpi.c -- MPI for the CLI (cli.h): start and finish, the allgather of the
 * batches, agreement across ranks, and the rank journals merged after a run.
 */
#define _XOPEN_SOURCE 700
#include "cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#ifdef SIDETRACK_HAVE_MPI
#include <mpi.h>
#endif

static int mpi_began;

void cli_mpi_begin(int *rank, int *nranks) {
  *rank = 0;
  *nranks = 1;
#ifdef SIDETRACK_HAVE_MPI
  /* only under a launcher: a plain run stays free of MPI start-up */
  if (getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMI_SIZE") || getenv("PMIX_RANK")) {
    MPI_Init(NULL, NULL);
    MPI_Comm_rank(MPI_COMM_WORLD, rank);
    MPI_Comm_size(MPI_COMM_WORLD, nranks);
    mpi_began = 1;
  }
#endif
}

void cli_mpi_end(void) {
#ifdef SIDETRACK_HAVE_MPI
  if (mpi_began) MPI_Finalize();
#endif
  mpi_began = 0;
}

/* The allgather of the batches and of lockstep optimisation, which happens
 * once per batch after each rank's share of its rows: a rank done first
 * would spin inside a blocking MPI_Allgather at 100 % of a core (OpenMPI
 * polls) for the rest of the batch, taking that core from the ranks still
 * simulating whenever the machine has more work than cores. So the
 * collective is started non-blocking and tested every 0.5 ms with a sleep
 * in between: at most about 1 ms per batch, which costs seconds. */
int cli_mpi_allgather(void *ud, const void *send, size_t bytes, void *recv) {
  (void)ud;
#ifdef SIDETRACK_HAVE_MPI
  if (mpi_began && bytes <= (size_t)2147483647) {
    MPI_Request rq;
    if (MPI_Iallgather(send, (int)bytes, MPI_BYTE, recv, (int)bytes, MPI_BYTE, MPI_COMM_WORLD, &rq) !=
        MPI_SUCCESS)
      return -1;
    for (int done = 0;;) {
      if (MPI_Test(&rq, &done, MPI_STATUS_IGNORE) != MPI_SUCCESS) return -1;
      if (done) return 0;
      struct timespec ts = {0, 500000};
      nanosleep(&ts, NULL);
    }
  }
#endif
  if (!mpi_began) {
    memcpy(recv, send, bytes);
    return 0;
  }
  return -1;
}

int cli_mpi_any(int bad) {
#ifdef SIDETRACK_HAVE_MPI
  if (mpi_began) {
    int any = 0;
    MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return any != 0;
  }
#endif
  return bad != 0;
}

int cli_mpi_max(int v) {
#ifdef SIDETRACK_HAVE_MPI
  if (mpi_began) {
    int max = v;
    MPI_Allreduce(&v, &max, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return max;
  }
#endif
  return v;
}

void cli_rank_journal(const char *path, int rank, int nranks, char *out, size_t n) {
  sidetrack_rank_journal_path(path, rank, nranks, out, n); /* out "" when it does not fit */
}

/* Remove PATH.rankR and its -wal/-shm once merged. */
static void remove_rank_journal(const char *other) {
  static const char *const suffix[] = {"", "-wal", "-shm"};
  for (int k = 0; k < 3; k++) {
    char f[4300];
    snprintf(f, sizeof f, "%s%s", other, suffix[k]);
    remove(f);
  }
}

/* Import PATH.rank1 .. into j (a journal handle) or into b's journal. */
static int merge_ranks(sidetrack_journal j, sidetrack_batch b, const char *path, int nranks, char *msg,
                       size_t n) {
  for (int r = 1; r < nranks; r++) {
    char other[4200];
    long imported = 0;
    cli_rank_journal(path, r, nranks, other, sizeof other);
    if (access(other, F_OK) != 0) continue; /* that rank journaled nothing */
    sidetrack_status st =
        j ? sidetrack_journal_import(j, other, &imported) : sidetrack_batch_import(b, other, &imported);
    if (st != SIDETRACK_OK) {
      snprintf(msg, n, "%s", j ? sidetrack_journal_errmsg(j) : sidetrack_batch_errmsg(b));
      return -1;
    }
    remove_rank_journal(other);
  }
  return 0;
}

/* Open PATH as the journal id describes (created if missing). */
static sidetrack_status open_id(sidetrack_journal *j, const char *path, const cli_journal_id *id, char *msg,
                                size_t n) {
  const char *kp[sizeof id->keys / sizeof id->keys[0]];
  for (size_t k = 0; k < id->nkeys; k++) kp[k] = id->keys[k];
  return sidetrack_journal_open(j, path, id->digest, id->nkeys, kp, id->ncon, 1, msg, n);
}

int cli_problem_journal_id(const sidetrack_problem pb, cli_journal_id *id) {
  memset(id, 0, sizeof *id);
  if (sidetrack_problem_nuncertain(pb) > 0) {
    sidetrack_uq uq = sidetrack_uq_create(pb);
    if (!uq) return -1;
    snprintf(id->digest, sizeof id->digest, "%s", sidetrack_uq_digest(uq));
    for (size_t k = 0; k < sidetrack_uq_nkeys(uq); k++) cli_journal_id_add(id, sidetrack_uq_key(uq, k));
    sidetrack_uq_destroy(uq);
    return 0;
  }
  snprintf(id->digest, sizeof id->digest, "%s", sidetrack_problem_digest(pb));
  for (size_t k = 0; k < sidetrack_problem_ndesign(pb); k++)
    cli_journal_id_add(id, sidetrack_problem_design(pb, k)->key);
  id->ncon = sidetrack_problem_nconstraints(pb);
  return 0;
}

int cli_merge_rank_journals(const char *path, int nranks, const cli_journal_id *id, char *msg, size_t n) {
  if (nranks <= 1 || !path[0]) return 0;
  sidetrack_journal j = NULL;
  if (open_id(&j, path, id, msg, n) != SIDETRACK_OK) return -1;
  int rc = merge_ranks(j, NULL, path, nranks, msg, n);
  sidetrack_journal_close(j);
  return rc;
}

void cli_journal_id_add(cli_journal_id *id, const char *key) {
  if (id->nkeys < sizeof id->keys / sizeof id->keys[0])
    snprintf(id->keys[id->nkeys++], sizeof id->keys[0], "%s", key);
}

int cli_merge_after_run(const char *path, int rank, int nranks, const cli_journal_id *id, char *msg,
                        size_t n) {
  cli_mpi_any(0); /* every rank has closed its journal */
  if (rank != 0) return 0;
  return cli_merge_rank_journals(path, nranks, id, msg, n);
}

int cli_seed_rank_journal(const char *path, const char *mine, const cli_journal_id *id, char *msg, size_t n) {
  if (access(path, F_OK) != 0) return 0; /* nothing journaled yet */
  sidetrack_journal j = NULL;
  long imported = 0;
  if (open_id(&j, mine, id, msg, n) != SIDETRACK_OK) return -1;
  int rc = 0;
  if (sidetrack_journal_import(j, path, &imported) != SIDETRACK_OK) {
    snprintf(msg, n, "%s", sidetrack_journal_errmsg(j));
    rc = -1;
  }
  sidetrack_journal_close(j);
  return rc;
}

int cli_merge_rank_journals_into(sidetrack_batch b, const char *path, int nranks, char *msg, size_t n) {
  if (nranks <= 1 || !path[0]) return 0;
  return merge_ranks(NULL, b, path, nranks, msg, n);
}
