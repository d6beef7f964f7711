/*
 * cli.c -- helpers shared by the command files (cli.h).
 */
#define _XOPEN_SOURCE 700
#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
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

static int g_failed = 0; /* a message was printed: cli_exit adds none */

int cli_fail(int code, const char *msg) {
  /* one line always: control characters of paths and values (newlines,
   * terminal escapes) are written as \n, \t, \r or \xNN */
  char buf[4096];
  size_t o = 0;
  const char *m = msg && msg[0] ? msg : "failed (no reason given)";
  for (const unsigned char *c = (const unsigned char *)m; *c && o + 5 < sizeof buf; c++) {
    if (*c >= 0x20 && *c != 0x7f) {
      buf[o++] = (char)*c;
    } else if (*c == '\n' || *c == '\t' || *c == '\r') {
      buf[o++] = '\\';
      buf[o++] = *c == '\n' ? 'n' : *c == '\t' ? 't' : 'r';
    } else {
      o += (size_t)snprintf(buf + o, sizeof buf - o, "\\x%02x", *c);
    }
  }
  buf[o] = '\0';
  fprintf(stderr, "sidetrack: %s\n", buf);
  g_failed = 1;
  return code;
}

/* ---- signals */

static volatile sig_atomic_t g_signal = 0; /* the first signal received */

static void on_signal(int sig) {
  if (g_signal) { /* the second: leave at once, removing temporaries */
    sidetrack_remove_temporaries();
    _exit(128 + g_signal);
  }
  g_signal = sig;
  sidetrack_interrupt(); /* running simulations stop within a step, studies after it */
}

void cli_install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGHUP, &sa, NULL);
  /* past RLIMIT_FSIZE a write fails with EFBIG (and the output layer
   * removes its temporary) instead of the process dying with a core */
  signal(SIGXFSZ, SIG_IGN);
}

int cli_interrupted(void) { return g_signal != 0 || sidetrack_interrupted(); }

int cli_interrupt_code(void) { return g_signal ? 128 + g_signal : 130; }

int cli_status_code(sidetrack_status st) {
  switch (st) {
    case SIDETRACK_OK:
      return 0;
    case SIDETRACK_EINTERRUPTED:
      return cli_interrupt_code();
    case SIDETRACK_ESOLVER:
    case SIDETRACK_ESTEPS:
    case SIDETRACK_ENONFINITE:
    case SIDETRACK_ENOMEM:
    case SIDETRACK_EDOMAIN:
      return EXIT_FAIL;
    default:
      return EXIT_USAGE;
  }
}

int cli_exit(int code) {
  errno = 0;
  if (fflush(stdout) != 0 || ferror(stdout)) {
    char msg[256];
    snprintf(msg, sizeof msg, "standard output: write error: %s", errno ? strerror(errno) : "I/O error");
    if (!g_failed) cli_fail(EXIT_USAGE, msg);
    return code ? code : EXIT_USAGE;
  }
  return code;
}

/* Same file (device and inode when both exist, else the same directory
 * and name)? */
static int same_file(const char *a, const char *b) {
  struct stat sa, sb;
  if (stat(a, &sa) == 0 && stat(b, &sb) == 0) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  if (strcmp(a, b) == 0) return 1;
  char da[4096], db[4096];
  const char *ba = strrchr(a, '/'), *bb = strrchr(b, '/');
  snprintf(da, sizeof da, "%.*s", ba ? (int)(ba - a) + 1 : 1, ba ? a : ".");
  snprintf(db, sizeof db, "%.*s", bb ? (int)(bb - b) + 1 : 1, bb ? b : ".");
  if (strcmp(ba ? ba + 1 : a, bb ? bb + 1 : b) != 0) return 0;
  char *ra = realpath(da, NULL), *rb = realpath(db, NULL);
  int same = ra && rb && strcmp(ra, rb) == 0;
  free(ra), free(rb);
  return same;
}

int probe_distinct(const char *out, const char *in, char *msg, size_t n) {
  if (!out || !in || strcmp(out, "-") == 0 || !same_file(out, in)) return 0;
  snprintf(msg, n, "%.1000s: cannot write: it is the same file as the input %.1000s", out, in);
  return -1;
}

int probe_journal(const char *journal, char *msg, size_t n) {
  if (journal && !journal[0]) {
    snprintf(msg, n, "--journal: empty path (give a file name)");
    return -1;
  }
  return 0;
}

int probe_journal_path(const char *jpath, char *msg, size_t n) {
  return jpath && jpath[0] && sidetrack_output_claim(jpath, "journal", msg, n) != SIDETRACK_OK ? -1 : 0;
}

int probe_file(const char *path, char *msg, size_t n) {
  if (strcmp(path, "-") == 0) return 0;
  if (!path[0]) {
    snprintf(msg, n, "empty output path (give a file name or -)");
    return -1;
  }
  /* the output layer's own checks: an input, a FIFO, a device (written
   * directly, nothing to probe) */
  struct stat sb;
  if (sidetrack_output_check(path, msg, n) != SIDETRACK_OK) return -1;
  if (sidetrack_output_claim(path, NULL, msg, n) != SIDETRACK_OK) return -1; /* two outputs at one file */
  if (stat(path, &sb) == 0 && S_ISCHR(sb.st_mode)) return 0;
  if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
    snprintf(msg, n, "%s: is a directory, not a file", path);
    return -1;
  }
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmp.%ld", path, (long)getpid());
  /* O_EXCL: only a file this probe created is removed */
  int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0 && errno != EEXIST) {
    snprintf(msg, n, "%s: cannot write: %s", path, strerror(errno));
    return -1;
  }
  if (fd >= 0) close(fd), unlink(tmp);
  return 0;
}

int probe_dir(const char *dir, char *msg, size_t n) {
  char path[4096];
  if (!dir[0]) {
    snprintf(msg, n, "empty output directory name");
    return -1;
  }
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

int load_problem(sidetrack_problem pb, const char *problem, const cli_common *c, int study) {
  if (sidetrack_problem_load(pb, problem) != SIDETRACK_OK)
    return cli_fail(EXIT_USAGE, sidetrack_problem_errmsg(pb));
  for (size_t i = 0; c && i < c->nsets; i++)
    if (sidetrack_problem_set(pb, c->sets[i]) != SIDETRACK_OK)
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

int cli_progress_forced = 0;
double cli_max_memory = 0;

/* "512M", "2G", "1.5GiB", "4096": bytes (K, M, G, T: powers of 1024). */
static int memory_size_arg(const char *v, double *out) {
  char *end = NULL;
  errno = 0;
  double x = v && *v && *v != '-' && *v != '+' ? strtod(v, &end) : 0;
  if (!end || end == v || errno || !isfinite(x) || x <= 0) return -1;
  static const char units[] = "KMGT";
  const char *u = *end ? strchr(units, toupper((unsigned char)*end)) : NULL;
  if (*end && !u) {
    if ((*end != 'B' && *end != 'b') || end[1]) return -1;
    end++;
  }
  if (u) {
    x *= pow(1024.0, (double)(u - units + 1));
    end++;
    if (*end == 'i') end++;
    if (*end == 'B' || *end == 'b') end++;
  }
  if (*end || x < 1 || x > 1e18) return -1;
  *out = floor(x);
  return 0;
}

void progress_begin(progress_state *ps, int quiet, int rank) {
  memset(ps, 0, sizeof *ps);
  ps->unit = "";
  ps->tty = isatty(2);
  ps->live = (ps->tty || cli_progress_forced) && !quiet && rank == 0;
  ps->printed = -1;
  clock_gettime(CLOCK_MONOTONIC, &ps->t0);
}

static void mmss(char *buf, size_t n, double s) {
  if (!(s >= 0) || s > 359999) {
    snprintf(buf, n, "--:--");
    return;
  }
  int t = (int)(s + 0.5); /* < 100 h */
  if (t >= 3600)
    snprintf(buf, n, "%d:%02d:%02d", t / 3600 % 100, t / 60 % 60, t % 60);
  else
    snprintf(buf, n, "%02d:%02d", t / 60 % 60, t % 60);
}

void progress_line(progress_state *ps, long done, long limit, int budget, const char *text) {
  if (!ps->live) return;
  double e = elapsed(&ps->t0);
  int last = limit > 0 && done >= limit;
  if (!ps->tty && !last && ps->printed >= 0 && e - ps->printed < 1.0) return; /* a log: one a second */
  ps->printed = e;
  char el[32], eta[48] = "";
  mmss(el, sizeof el, e);
  if (limit > 0 && done > 0 && !last) {
    char t[32];
    mmss(t, sizeof t, e / (double)done * (double)(limit - done));
    snprintf(eta, sizeof eta, "  ETA %s%s", budget ? "<= " : "", t);
  }
  char count[48];
  if (limit > 0)
    snprintf(count, sizeof count, "%ld/%ld", done, limit);
  else
    snprintf(count, sizeof count, "%ld", done);
  fprintf(stderr, "%s  evaluation %s%s%s  %.1f eval/s  %s%s%s", ps->tty ? "\r" : "", count,
          text[0] ? "  " : "", text, e > 0 ? (double)done / e : 0.0, el, eta, ps->tty ? "   " : "\n");
  fflush(stderr);
}

void progress_end(progress_state *ps) {
  if (ps->live && ps->tty) fputc('\n', stderr);
}

void on_progress(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best, int feasible) {
  progress_state *ps = ud;
  (void)ev;
  char text[96] = "";
  if (!isnan(best)) /* uq and calibrate have no best */
    snprintf(text, sizeof text, "best %.6g%s", best, feasible ? " (feasible)" : " (infeasible)");
  progress_line(ps, done, limit, ps->budget, text);
}

void print_verify(FILE *f, const sidetrack_verify_report *rep) {
  fprintf(f, "\n  %-17s %-50s %16s %16s %11s %10s  %s\n", "check", "quantity", "reference", "value",
          "difference", "tolerance", "result");
  size_t ninfo = 0;
  for (size_t i = 0; i < rep->nchecks; i++) {
    const sidetrack_verify_check *c = &rep->checks[i];
    /* information is not a pass; a one-sided check passes beyond its tolerance */
    const char *verdict = !c->pass         ? "FAIL"
                          : c->informative ? "info"
                          : isfinite(c->diff) && isfinite(c->tolerance) && fabs(c->diff) > c->tolerance
                              ? "pass (one-sided)"
                              : "pass";
    fprintf(f, "  %-17s %-50s %16.10g %16.10g %11.3e %10.3e  %s\n", c->check, c->quantity, c->reference,
            c->value, c->diff, c->tolerance, verdict);
    ninfo += c->informative != 0;
  }
  if (ninfo)
    fprintf(f,
            "  info: stated for information (an infeasible neighbour, twice the samples), never a failure\n");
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

void cli_rank_journal(const char *path, int rank, char *out, size_t n) {
  if (rank == 0)
    snprintf(out, n, "%s", path);
  else
    snprintf(out, n, "%s.rank%d", path, rank);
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
    cli_rank_journal(path, r, other, sizeof other);
    if (access(other, F_OK) != 0) continue; /* that rank journaled nothing */
    sidetrack_status st = j ? sidetrack_journal_import(j, other, &imported, msg, n)
                            : sidetrack_batch_import(b, other, &imported, msg, n);
    if (st != SIDETRACK_OK) return -1;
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
  int rc = sidetrack_journal_import(j, path, &imported, msg, n) == SIDETRACK_OK ? 0 : -1;
  sidetrack_journal_close(j);
  return rc;
}

int cli_merge_rank_journals_into(sidetrack_batch b, const char *path, int nranks, char *msg, size_t n) {
  if (nranks <= 1 || !path[0]) return 0;
  return merge_ranks(NULL, b, path, nranks, msg, n);
}

/* ================================================================ parsing */

/* The getopt_long table and short-option string built from a command's
 * cli_option table (private to this file). */
typedef struct {
  struct option *longopts;
  char shortopts[64];
  size_t nopts;
} getopt_table;

static const cli_option *find_by_id(const cli_command *cmd, int id) {
  for (const cli_option *o = cmd->options; o->name; o++)
    if (o->id == id) return o;
  return NULL;
}

static const cli_option *find_by_name(const cli_command *cmd, const char *name, size_t len) {
  for (const cli_option *o = cmd->options; o->name; o++)
    if (strlen(o->name) == len && strncmp(o->name, name, len) == 0) return o;
  return NULL;
}

void cli_begin(cli_parser *p, const cli_command *cmd, int argc, char **argv) {
  memset(p, 0, sizeof *p);
  p->cmd = cmd;
  p->argc = argc;
  p->argv = argv;
  p->stop = -1;
  size_t n = 0;
  while (cmd->options[n].name) n++;
  getopt_table *t = calloc(1, sizeof *t);
  p->pos = calloc((size_t)argc + 1, sizeof *p->pos);
  p->common.sets = calloc((size_t)argc + 1, sizeof *p->common.sets);
  if (t) t->longopts = calloc(n + 1, sizeof *t->longopts);
  if (!t || !t->longopts || !p->pos || !p->common.sets) {
    if (t) free(t->longopts);
    free(t);
    p->stop = cli_fail(EXIT_FAIL, "out of memory");
    return;
  }
  /* "-": positional arguments come back in order (code 1) whatever
   * POSIXLY_CORRECT says; ":": a missing value is reported as ':'. */
  size_t k = 0;
  t->shortopts[k++] = '-';
  t->shortopts[k++] = ':';
  for (size_t i = 0; i < n; i++) {
    const cli_option *o = &cmd->options[i];
    t->longopts[i].name = o->name;
    t->longopts[i].has_arg = o->metavar ? required_argument : no_argument;
    t->longopts[i].flag = NULL;
    t->longopts[i].val = o->id;
    if (o->short_name && k + 3 < sizeof t->shortopts) {
      t->shortopts[k++] = o->short_name;
      if (o->metavar) t->shortopts[k++] = ':';
    }
  }
  t->shortopts[k] = '\0';
  t->nopts = n;
  p->getopt_table = t;
  optind = 0; /* glibc: a full re-initialisation of getopt's state */
  opterr = 0;
}

int cli_end(cli_parser *p) {
  getopt_table *t = p->getopt_table;
  if (t) free(t->longopts);
  free(t);
  free(p->pos);
  free(p->common.sets);
  p->getopt_table = NULL;
  p->pos = NULL;
  p->common.sets = NULL;
  return p->stop < 0 ? 0 : p->stop;
}

/* "--jsn: unknown option of simulate; did you mean --json? (see sidetrack
 * simulate --help)": the suggestion is the option nearest in edit distance,
 * or every option the text is an ambiguous prefix of. */
static int unknown_option(cli_parser *p, const char *text) {
  const cli_command *cmd = p->cmd;
  char msg[1024];
  if (text[0] == '-' && text[1] == '-') {
    const char *name = text + 2;
    size_t len = strcspn(name, "=");
    char word[128];
    snprintf(word, sizeof word, "%.*s", (int)(len < sizeof word - 1 ? len : sizeof word - 1), name);
    const cli_option *exact = find_by_name(cmd, word, strlen(word));
    if (exact && name[len] == '=' && !exact->metavar) {
      snprintf(msg, sizeof msg, "%.200s: --%s takes no value (see sidetrack %s --help)", text, exact->name,
               cmd->name);
      return p->stop = cli_fail(EXIT_USAGE, msg);
    }
    char prefixes[512] = "";
    size_t nprefix = 0;
    const char *names[64];
    size_t nnames = 0;
    for (const cli_option *o = cmd->options; o->name; o++) {
      if (nnames < 64) names[nnames++] = o->name;
      if (len && strncmp(o->name, word, strlen(word)) == 0) {
        size_t used = strlen(prefixes);
        snprintf(prefixes + used, sizeof prefixes - used, "%s--%s", nprefix ? ", " : "", o->name);
        nprefix++;
      }
    }
    if (nprefix > 1) {
      snprintf(msg, sizeof msg, "%.200s: ambiguous option of %s: %s? (see sidetrack %s --help)", text,
               cmd->name, prefixes, cmd->name);
      return p->stop = cli_fail(EXIT_USAGE, msg);
    }
    const char *near = cli_nearest(word, names, nnames);
    if (near)
      snprintf(msg, sizeof msg, "%.200s: unknown option of %s; did you mean --%s? (see sidetrack %s --help)",
               text, cmd->name, near, cmd->name);
    else
      snprintf(msg, sizeof msg, "%.200s: unknown option of %s (see sidetrack %s --help)", text, cmd->name,
               cmd->name);
  } else {
    snprintf(msg, sizeof msg, "%.200s: unknown option of %s (see sidetrack %s --help)", text, cmd->name,
             cmd->name);
  }
  return p->stop = cli_fail(EXIT_USAGE, msg);
}

/* The shared options: their values go to p->common. Returns 1 when id was
 * one of them. */
static int common_option(cli_parser *p, int id, const char *arg) {
  cli_common *c = &p->common;
  int bad = 0;
  switch (id) {
    case CLI_OPT_HELP:
      cli_print_help(stdout, p->cmd);
      p->stop = 0;
      return 1;
    case CLI_OPT_SET:
      c->sets[c->nsets++] = arg;
      return 1;
    case CLI_OPT_JSON:
      bad = cli_path_arg("--json", arg, 1);
      c->json = arg;
      break;
    case CLI_OPT_JOURNAL:
      bad = cli_path_arg("--journal", arg, 0);
      c->journal = arg;
      break;
    case CLI_OPT_RESUME:
      c->resume = 1;
      return 1;
    case CLI_OPT_QUIET:
      c->quiet = 1;
      return 1;
    case CLI_OPT_PROGRESS:
      cli_progress_forced = 1;
      return 1;
    case CLI_OPT_JOBS:
      bad = cli_long_arg("--jobs", arg, 1, 4096, &c->jobs);
      break;
    case CLI_OPT_MAX_MEMORY:
      if (memory_size_arg(arg, &cli_max_memory) != 0) {
        char msg[256];
        snprintf(msg, sizeof msg, "--max-memory %.60s: expected a size such as 512M or 2G (K, M, G, T)",
                 arg ? arg : "");
        bad = cli_fail(EXIT_USAGE, msg);
      }
      break;
    case CLI_OPT_SEED:
      bad = cli_seed_arg("--seed", arg, &c->seed);
      c->have_seed = 1;
      break;
    default:
      return 0;
  }
  if (bad) p->stop = bad;
  return 1;
}

int cli_next(cli_parser *p, const char **arg) {
  getopt_table *t = p->getopt_table;
  *arg = NULL;
  while (p->stop < 0 && t) {
    int o = getopt_long(p->argc + 1, p->argv - 1, t->shortopts, t->longopts, NULL);
    if (o == -1) { /* "--" ends the options: the rest is positional */
      for (int i = optind; i < p->argc + 1; i++) p->pos[p->npos++] = p->argv[i - 1];
      return CLI_END;
    }
    if (o == 1) {
      p->pos[p->npos++] = optarg;
      continue;
    }
    const char *text = p->argv[optind - 2]; /* the option just read (argv is shifted by one) */
    if (o == ':') {
      const cli_option *opt = optopt ? find_by_id(p->cmd, optopt) : NULL;
      char msg[512];
      if (opt)
        snprintf(msg, sizeof msg, "--%s: missing argument %s (see sidetrack %s --help)", opt->name,
                 opt->metavar, p->cmd->name);
      else
        snprintf(msg, sizeof msg, "%.200s: missing argument (see sidetrack %s --help)", text, p->cmd->name);
      p->stop = cli_fail(EXIT_USAGE, msg);
      break;
    }
    if (o == '?') {
      if (text[0] == '-' && text[1] == '-') {
        unknown_option(p, text);
      } else {
        char shorttext[8];
        snprintf(shorttext, sizeof shorttext, "-%c", optopt ? optopt : '?');
        unknown_option(p, shorttext);
      }
      break;
    }
    for (const cli_option *so = p->cmd->options; o < 256 && so->name; so++)
      if (so->short_name && so->short_name == o) { /* -X: the id of its long option */
        o = so->id;
        break;
      }
    if (common_option(p, o, optarg)) continue;
    *arg = optarg;
    return o;
  }
  return CLI_END;
}

int cli_finish(cli_parser *p, size_t min, size_t max) {
  if (p->stop >= 0) return 1;
  char msg[1024];
  if (p->npos < min) {
    snprintf(msg, sizeof msg, "%s: missing %s (see sidetrack %s --help)", p->cmd->name, p->cmd->args,
             p->cmd->name);
    p->stop = cli_fail(EXIT_USAGE, msg);
  } else if (p->npos > max && max == 0) {
    snprintf(msg, sizeof msg, "%s: takes no arguments, got '%.300s' (see sidetrack %s --help)", p->cmd->name,
             p->pos[0], p->cmd->name);
    p->stop = cli_fail(EXIT_USAGE, msg);
  } else if (p->npos > max) {
    snprintf(msg, sizeof msg, "%.300s: unexpected argument, %s is already %.300s (see sidetrack %s --help)",
             p->pos[max], p->cmd->args, p->pos[0], p->cmd->name);
    p->stop = cli_fail(EXIT_USAGE, msg);
  }
  return p->stop >= 0;
}

/* ---------------------------------------------------------- option values */

int cli_long_arg(const char *opt, const char *v, long lo, long hi, long *out) {
  long n = 0;
  if (!v || sidetrack_parse_integer(v, 1, &n, NULL) != SIDETRACK_OK || n < lo || n > hi) {
    char msg[512];
    if (lo == 1)
      snprintf(msg, sizeof msg, "%s %.100s: expected a positive integer up to %ld", opt, v ? v : "", hi);
    else if (lo == 0)
      snprintf(msg, sizeof msg, "%s %.100s: expected a non-negative integer up to %ld", opt, v ? v : "", hi);
    else
      snprintf(msg, sizeof msg, "%s %.100s: expected an integer from %ld to %ld", opt, v ? v : "", lo, hi);
    return cli_fail(EXIT_USAGE, msg);
  }
  *out = n;
  return 0;
}

int cli_seed_arg(const char *opt, const char *v, unsigned long *out) {
  unsigned long n = 0;
  if (!v || sidetrack_parse_integer(v, 0, NULL, &n) != SIDETRACK_OK || n < 1 || n > SIDETRACK_SEED_MAX) {
    char msg[512];
    snprintf(msg, sizeof msg,
             "%s %.100s: expected a whole number from 1 to %lu (the generators, MT19937, use 32 bits)", opt,
             v ? v : "", SIDETRACK_SEED_MAX);
    return cli_fail(EXIT_USAGE, msg);
  }
  *out = n;
  return 0;
}

int cli_double_arg(const char *opt, const char *v, double lo, double hi, double *out) {
  char *end = NULL;
  errno = 0;
  /* decimal numbers only, as in problem files (no hex, nan, inf) */
  int ok = v && *v && !isspace((unsigned char)*v) && !strpbrk(v, "xXnNiI");
  double x = ok ? strtod(v, &end) : 0;
  if (!ok || !end || *end || errno == ERANGE || !isfinite(x) || x < lo || x > hi) {
    char msg[512];
    snprintf(msg, sizeof msg, "%s %.100s: expected a number from %g to %g", opt, v ? v : "", lo, hi);
    return cli_fail(EXIT_USAGE, msg);
  }
  *out = x;
  return 0;
}

int cli_path_arg(const char *opt, const char *v, int dash_ok) {
  char msg[512];
  if (!v || !*v) {
    snprintf(msg, sizeof msg, "%s \"\": empty path", opt);
    return cli_fail(EXIT_USAGE, msg);
  }
  if (strcmp(v, "-") == 0 && !dash_ok) {
    snprintf(msg, sizeof msg, "%s -: standard output is not possible here; give a file", opt);
    return cli_fail(EXIT_USAGE, msg);
  }
  if (v[0] == '-' && v[1] == '-') {
    snprintf(msg, sizeof msg, "%s %.200s: missing argument? (for a file of that name write ./%.200s)", opt, v,
             v);
    return cli_fail(EXIT_USAGE, msg);
  }
  return 0;
}

/* ------------------------------------------------------------------- help */

/* Print help text from column col to column 79, wrapped at spaces. The
 * first line is already at col. */
static void print_wrapped_help(FILE *f, const char *help, int col) {
  const int width = 79 - col;
  int used = 0;
  for (const char *s = help; *s;) {
    if (*s == ' ' || *s == '\n') {
      s++;
      continue;
    }
    int n = (int)strcspn(s, " \n");
    if (used && used + 1 + n > width) {
      fprintf(f, "\n%*s", col, "");
      used = 0;
    }
    fprintf(f, "%s%.*s", used ? " " : "", n, s);
    used += (used ? 1 : 0) + n;
    s += n;
  }
  fputc('\n', f);
}

void cli_print_help(FILE *f, const cli_command *cmd) {
  enum { COL = 28 };
  const char *sep = cmd->args[0] ? " " : "";
  fprintf(f, "usage: sidetrack %s%s%s [OPTION]...\n", cmd->name, sep, cmd->args);
  if (cmd->alias) fprintf(f, "       sidetrack %s%s%s [OPTION]...\n", cmd->alias, sep, cmd->args);
  fprintf(f, "%s\n\n%s\n\noptions:\n", cmd->summary, cmd->description);
  for (const cli_option *o = cmd->options; o->name; o++) {
    char head[128];
    if (o->short_name)
      snprintf(head, sizeof head, "  -%c, --%s%s%s", o->short_name, o->name, o->metavar ? " " : "",
               o->metavar ? o->metavar : "");
    else
      snprintf(head, sizeof head, "      --%s%s%s", o->name, o->metavar ? " " : "",
               o->metavar ? o->metavar : "");
    int w = (int)strlen(head);
    if (w < COL - 1)
      fprintf(f, "%-*s", COL, head);
    else
      fprintf(f, "%s\n%*s", head, COL, "");
    print_wrapped_help(f, o->help, COL);
  }
  fprintf(f, "  Values: --opt=VALUE or --opt VALUE; \"--\" ends the options.\n\nexamples:\n");
  for (const char *s = cmd->examples; *s;) {
    size_t n = strcspn(s, "\n");
    fprintf(f, "  %.*s\n", (int)n, s);
    s += n + (s[n] == '\n');
  }
  fprintf(f, "\nexit status:\n");
  for (const char *s = cmd->exits; *s;) {
    size_t n = strcspn(s, "\n");
    fprintf(f, "  %.*s\n", (int)n, s);
    s += n + (s[n] == '\n');
  }
}

/* ------------------------------------------------------------ suggestions */

const char *cli_nearest(const char *word, const char *const *names, size_t n) {
  const char *best = NULL;
  size_t bestd = (size_t)-1;
  for (size_t i = 0; i < n; i++) {
    size_t d = sidetrack_edit_distance(word, names[i]);
    if (d < bestd) bestd = d, best = names[i];
  }
  /* a typo: at most a third of the word wrong (one edit for short words) */
  size_t len = strlen(word), limit = len / 3 > 1 ? len / 3 : 1;
  return best && bestd <= limit && bestd < strlen(best) ? best : NULL;
}
