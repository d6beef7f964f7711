/*
 * cli.c -- helpers shared by the command files (cli.h).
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

#ifdef SIDETRACK_HAVE_MPI
#include <mpi.h>
#endif

int cli_fail(int code, const char *msg) {
  fprintf(stderr, "sidetrack: %s\n", msg);
  return code;
}

int probe_file(const char *path, char *msg, size_t n) {
  if (strcmp(path, "-") == 0) return 0;
  struct stat sb;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
    snprintf(msg, n, "%s: is a directory, not a file", path);
    return -1;
  }
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
  FILE *f = fopen(tmp, "w");
  if (!f) {
    snprintf(msg, n, "%s: cannot write: %s", path, strerror(errno));
    return -1;
  }
  fclose(f);
  remove(tmp);
  return 0;
}

int probe_dir(const char *dir, char *msg, size_t n) {
  char path[4096];
  snprintf(path, sizeof path, "%s", dir);
  for (;;) {
    struct stat sb;
    if (stat(path, &sb) == 0) {
      if (!S_ISDIR(sb.st_mode)) {
        snprintf(msg, n, "%.400s: %.400s is not a directory", dir, path);
        return -1;
      }
      if (access(path, W_OK) != 0) {
        snprintf(msg, n, "%.400s: cannot write in %.400s: %.100s", dir, path, strerror(errno));
        return -1;
      }
      return 0;
    }
    char *slash = strrchr(path, '/');
    while (slash && slash > path && slash[1] == '\0') { /* trailing slashes */
      *slash = '\0';
      slash = strrchr(path, '/');
    }
    if (!slash)
      snprintf(path, sizeof path, ".");
    else if (slash == path)
      path[1] = '\0';
    else
      *slash = '\0';
  }
}

int load_problem(sidetrack_problem pb, const char *problem, int argc, char **argv, int study) {
  if (sidetrack_problem_load(pb, problem) != SIDETRACK_OK)
    return cli_fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  for (int i = 0; i + 1 < argc; i++)
    if (strcmp(argv[i], "--set") == 0 && sidetrack_problem_set(pb, argv[++i]) != SIDETRACK_OK)
      return cli_fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  sidetrack_status st = study ? sidetrack_problem_validate(pb) : sidetrack_problem_validate_model(pb);
  if (st != SIDETRACK_OK) return cli_fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  return 0;
}

void default_journal(const char *problem, const char *json, char *out, size_t n) {
  int beside_json = json && strcmp(json, "-") != 0;
  const char *path = beside_json ? json : problem;
  const char *slash = strrchr(path, '/');
  const char *name = slash ? slash + 1 : path;
  const char *dot = strrchr(name, '.');
  size_t stem = dot && dot != name ? (size_t)(dot - name) : strlen(name);
  size_t dir = beside_json ? (size_t)(name - path) : 0; /* keep the JSON's directory */
  snprintf(out, n, "%.*s%.*s.journal.sqlite", (int)dir, path, (int)stem, name);
}

double elapsed(const struct timespec *t0) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

void on_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best, int feasible) {
  progress_state *ps = ud;
  (void)ev;
  if (!ps->live) return;
  double e = elapsed(&ps->t0);
  fprintf(stderr, "\r  evaluation %ld/%ld  best %.6g%s  %.1f eval/s  %02d:%02d   ", done, limit, best,
          isnan(best) ? ""
          : feasible  ? " (feasible)"
                      : " (infeasible)",
          e > 0 ? (double)done / e : 0.0, (int)(e / 60), (int)e % 60);
  fflush(stderr);
}

void print_verify(FILE *f, const sidetrack_verify_report *rep) {
  fprintf(f, "\n  %-17s %-50s %16s %16s %11s %10s  %s\n", "check", "quantity", "reference", "value",
          "difference", "tolerance", "result");
  for (size_t i = 0; i < rep->nchecks; i++) {
    const sidetrack_verify_check *c = &rep->checks[i];
    fprintf(f, "  %-17s %-50s %16.10g %16.10g %11.3e %10.3e  %s\n", c->check, c->quantity, c->reference,
            c->value, c->diff, c->tolerance, c->pass ? "pass" : "FAIL");
  }
  fprintf(f, "\n  active constraints: %s\n  verified: %s (tolerance %.3g relative)\n",
          rep->active[0] ? rep->active : "none", rep->verified ? "yes" : "NO", rep->tolerance);
}

/* ------------------------------------------------------------------ MPI */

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

int cli_mpi_allgather(void *ud, const void *send, size_t bytes, void *recv) {
  (void)ud;
#ifdef SIDETRACK_HAVE_MPI
  if (mpi_began && bytes <= (size_t)2147483647)
    return MPI_Allgather(send, (int)bytes, MPI_BYTE, recv, (int)bytes, MPI_BYTE, MPI_COMM_WORLD) ==
                   MPI_SUCCESS
               ? 0
               : -1;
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

void cli_rank_journal(const char *path, int rank, char *out, size_t n) {
  if (rank == 0)
    snprintf(out, n, "%s", path);
  else
    snprintf(out, n, "%s.rank%d", path, rank);
}

int cli_merge_rank_journals(const char *path, int nranks, const char *digest, size_t nkeys,
                            const char *const *keys, char *msg, size_t n) {
  if (nranks <= 1 || !path[0]) return 0;
  sidetrack_journal j = NULL;
  if (sidetrack_journal_open(&j, path, digest, nkeys, keys, 0, 1, msg, n) != SIDETRACK_OK) return -1;
  int rc = 0;
  for (int r = 1; r < nranks && rc == 0; r++) {
    char other[4200];
    long imported = 0;
    cli_rank_journal(path, r, other, sizeof other);
    if (sidetrack_journal_import(j, other, &imported, msg, n) != SIDETRACK_OK) {
      rc = -1;
      break;
    }
    static const char *const suffix[] = {"", "-wal", "-shm"};
    for (int k = 0; k < 3; k++) {
      char f[4300];
      snprintf(f, sizeof f, "%s%s", other, suffix[k]);
      remove(f);
    }
  }
  sidetrack_journal_close(j);
  return rc;
}
