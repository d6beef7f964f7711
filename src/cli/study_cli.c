/*
 * study_cli.c -- what `sweep` and `sensitivity` share: one batch run with
 * threads, journal, ranks, the progress line and Ctrl-C (cli.h).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <sys/resource.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

typedef struct {
  progress_state ps;
  long failed;
} study_progress;

static void on_row(void *ud, const sidetrack_evaluation *ev, long done, long limit, double best,
                   int feasible) {
  study_progress *sp = ud;
  (void)best, (void)feasible;
  if (ev->status != SIDETRACK_EVAL_OK) sp->failed++;
  char text[48];
  snprintf(text, sizeof text, "%ld failed", sp->failed);
  progress_line(&sp->ps, done, limit, 0, text);
}

size_t study_metric_count(const sidetrack_problem pb, const study_run_options *o) {
  return o->nominal ? sidetrack_metric_count() : sidetrack_study_metric_count(pb);
}

sidetrack_batch study_run(const sidetrack_problem pb, size_t nkeys, const char *const *keys, size_t n,
                          const double *designs, double *metrics, sidetrack_eval_status *status,
                          const study_run_options *o, sidetrack_batch_result *res, int *code, char *msg,
                          size_t msglen) {
  *code = 0;
  int robust = study_metric_count(pb, o) > sidetrack_metric_count();
  for (size_t k = 0; robust && k < nkeys; k++)
    for (size_t u = 0; u < sidetrack_problem_nuncertain(pb); u++)
      if (strcmp(keys[k], sidetrack_problem_uncertain(pb, u)->key) == 0) {
        snprintf(msg, msglen,
                 "%s is an [uncertain] parameter: a study whose outputs are statistics over its samples "
                 "cannot also set it (study it with `sensitivity --factors uncertain`, or take it out of "
                 "[uncertain])",
                 keys[k]);
        *code = EXIT_USAGE;
        return NULL;
      }
  sidetrack_batch b =
      robust ? sidetrack_batch_create_uncertain(pb, nkeys, keys) : sidetrack_batch_create(pb, nkeys, keys);
  if (!b) {
    snprintf(msg, msglen, "cannot create the batch (a key is unknown, repeated or not numeric)");
    *code = EXIT_USAGE;
    return NULL;
  }
  char jpath[4200] = "";
  if (o->journal && o->journal[0]) cli_rank_journal(o->journal, o->rank, jpath, sizeof jpath);
  sidetrack_batch_set_jobs(b, o->jobs);
  sidetrack_batch_set_journal(b, jpath, o->resume);
  /* resuming under mpirun: this rank's file also learns the merged rows of
   * every rank of the earlier run */
  if (o->resume && o->rank > 0 && jpath[0]) sidetrack_batch_set_journal_seed(b, o->journal);
  if (o->nranks > 1) sidetrack_batch_set_ranks(b, o->rank, o->nranks, cli_mpi_allgather, NULL);
  study_progress sp;
  memset(&sp, 0, sizeof sp);
  progress_begin(&sp.ps, o->quiet, o->rank);
  sidetrack_batch_set_progress(b, on_row, &sp);
  /* Ctrl-C, SIGTERM, SIGHUP: main.c's cli_install_signals() handler calls
   * sidetrack_interrupt(), which stops the rows under way within a step
   * and the batch after them (unfinished rows are not journaled) */
  sidetrack_status st = sidetrack_batch_run(b, n, designs, metrics, status, res);
  progress_end(&sp.ps);
  /* every rank learns whether any rank failed or was stopped */
  int bad = st != SIDETRACK_OK, stopped = res->stopped;
  int anybad = cli_mpi_any(bad), anystop = cli_mpi_any(stopped);
  if (anybad) {
    snprintf(msg, msglen, "%s", bad ? sidetrack_batch_errmsg(b) : "another rank failed");
    if (!msg[0]) snprintf(msg, msglen, "%s", sidetrack_strerror(st)); /* never "no reason given" */
    *code = st == SIDETRACK_EIO || st == SIDETRACK_EINVAL || !bad ? EXIT_USAGE : EXIT_FAIL;
    sidetrack_batch_destroy(b);
    return NULL;
  }
  if (o->rank == 0 && o->nranks > 1 && o->journal && o->journal[0] &&
      cli_merge_rank_journals_into(b, o->journal, o->nranks, msg, msglen) != 0)
    fprintf(stderr, "sidetrack: warning: merging the rank journals: %s\n", msg);
  if (anystop) {
    /* points, not simulations (a robust point is many): the rows that
     * finished here (another rank's rows are not counted) */
    size_t finished = 0;
    for (size_t p = 0; p < n; p++) finished += status[p] != SIDETRACK_EVAL_SKIPPED;
    snprintf(
        msg, msglen,
        "interrupted after %zu of %zu points (%ld simulations): the journal keeps every finished one; rerun "
        "with --resume",
        finished, n, res->evaluations);
    *code = cli_interrupt_code();
    sidetrack_batch_destroy(b);
    return NULL;
  }
  return b;
}

/* Bytes the process may still allocate: MemAvailable, and the room left
 * under RLIMIT_AS and RLIMIT_DATA (ulimit -v, -d). 0: unknown. */
static double available_bytes(void) {
  if (cli_max_memory > 0) return cli_max_memory; /* --max-memory overrides */
  double avail = 0;
  FILE *f = fopen("/proc/meminfo", "r");
  char line[256];
  while (f && fgets(line, sizeof line, f)) {
    double kb;
    if (sscanf(line, "MemAvailable: %lf kB", &kb) == 1) avail = kb * 1024;
  }
  if (f) fclose(f);
  double used = 0; /* the address space already taken (VmSize) */
  f = fopen("/proc/self/status", "r");
  while (f && fgets(line, sizeof line, f)) {
    double kb;
    if (sscanf(line, "VmSize: %lf kB", &kb) == 1) used = kb * 1024;
  }
  if (f) fclose(f);
  static const int lim[2] = {RLIMIT_AS, RLIMIT_DATA};
  for (int i = 0; i < 2; i++) {
    struct rlimit rl;
    if (getrlimit(lim[i], &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) continue;
    double room = (double)rl.rlim_cur - used;
    if (room < 0) room = 0;
    if (avail == 0 || room < avail) avail = room > 0 ? room : 1;
  }
  return avail;
}

/* bytes as "12.3 GiB", "512 MiB", "3.1 KiB" or "200 bytes" into buf */
static const char *human(char *buf, size_t n, double b) {
  if (b >= 1073741824.0)
    snprintf(buf, n, "%.1f GiB", b / 1073741824.0);
  else if (b >= 1048576.0)
    snprintf(buf, n, "%.0f MiB", b / 1048576.0);
  else if (b >= 1024.0)
    snprintf(buf, n, "%.1f KiB", b / 1024.0);
  else
    snprintf(buf, n, "%.0f bytes", b);
  return buf;
}

int study_check_memory(const sidetrack_problem pb, size_t n, size_t nkeys, const study_run_options *o,
                       int json, const char *option, char *msg, size_t msglen) {
  /* measured: a row holds its design and metrics twice at most
   * (the caller's arrays and the batch's), its status and two reason
   * pointers; a robust row 1 + S inner rows; the JSON tree (jansson) about
   * STUDY_JSON_BYTES per number of a point while it is written */
  double nm = (double)study_metric_count(pb, o), nb = (double)sidetrack_metric_count();
  double per = 8.0 * ((double)nkeys + 2 * nm) + 32;
  if (study_metric_count(pb, o) > sidetrack_metric_count()) {
    double s = (double)sidetrack_problem_uq_options(pb)->samples + 1;
    per += s * (8.0 * ((double)nkeys + (double)sidetrack_problem_nuncertain(pb) + nb) + 16);
  }
  if (json) per += STUDY_JSON_BYTES * (1 + (double)nkeys + nm);
  double need = per * (double)n, have = available_bytes();
  if (have <= 0 || need <= have) return 0;
  char hn[32], hh[32];
  snprintf(msg, msglen,
           "%s: %zu points need about %s (%.0f bytes each%s), more than the %s of memory %s: "
           "fewer points%s%s",
           option, n, human(hn, sizeof hn, need), per, json ? " with the --json tree" : "",
           human(hh, sizeof hh, have), cli_max_memory > 0 ? "allowed by --max-memory" : "available",
           json ? ", or --csv instead of --json (written row by row)" : "",
           cli_max_memory > 0 ? ", or a larger --max-memory" : " (or --max-memory SIZE to override)");
  return -1;
}

double cli_memory_available(void) { return available_bytes(); }

int cli_check_memory(double n, double per, double base, const char *what, const char *option, char *msg,
                     size_t msglen) {
  double need = base + per * n, have = available_bytes();
  if (have <= 0 || need <= have) return 0;
  char hn[32], hh[32];
  snprintf(msg, msglen,
           "%s: %.0f %s need about %s (%.0f bytes each), more than the %s of memory %s: "
           "fewer %s%s",
           option, n, what, human(hn, sizeof hn, need), per, human(hh, sizeof hh, have),
           cli_max_memory > 0 ? "allowed by --max-memory" : "available", what,
           cli_max_memory > 0 ? ", or a larger --max-memory" : " (or --max-memory SIZE to override)");
  return -1;
}

double cli_evaluation_bytes(const sidetrack_problem pb) {
  /* as study_check_memory: the design and the metrics twice (the study's
   * copy and the batch's), status and reason pointers; a robust evaluation
   * also holds its 1 + S inner rows (keys, samples, base metrics) */
  double nk = (double)sidetrack_problem_ndesign(pb), nm = (double)sidetrack_study_metric_count(pb),
         nb = (double)sidetrack_metric_count(), nu = (double)sidetrack_problem_nuncertain(pb);
  double per = 8.0 * (2 * nk + 2 * nm) + 32;
  if (nu > 0 && sidetrack_study_metric_count(pb) > sidetrack_metric_count())
    per += ((double)sidetrack_problem_uq_options(pb)->samples + 1) * (8.0 * (nk + nu + nb) + 16);
  return per;
}

int study_parse_long(const char *opt, const char *text, long min, long max, long *out, char *msg, size_t n) {
  long v = 0;
  if (sidetrack_parse_integer(text, 1, &v, NULL) != SIDETRACK_OK || v < min || v > max) {
    snprintf(msg, n, "%s %s: expected a whole number in %ld..%ld", opt, text, min, max);
    return -1;
  }
  *out = v;
  return 0;
}

void study_default_journal(const char *problem, const char *json, const char *kind, char *out, size_t n) {
  char base[4096];
  default_journal(problem, json, base, sizeof base);
  static const char suffix[] = ".journal.sqlite";
  size_t len = strlen(base), sl = sizeof suffix - 1;
  if (len >= sl && strcmp(base + len - sl, suffix) == 0) len -= sl;
  snprintf(out, n, "%.*s.%s%s", (int)len, base, kind, suffix);
}

int study_prepare_outputs(const char *problem, const char *kind, const char *journal, const char *json,
                          const char *csv, const char *plot, int rank, char *jpath, size_t jlen) {
  char msg[2048];
  if (journal)
    snprintf(jpath, jlen, "%s", journal);
  else
    study_default_journal(problem, json, kind, jpath, jlen);
  cli_note_journal(jpath);
  int bad =
      rank == 0 &&
      (probe_journal(journal, msg, sizeof msg) != 0 || probe_journal_path(jpath, msg, sizeof msg) != 0 ||
       (json && probe_file(json, msg, sizeof msg) != 0) || (csv && probe_file(csv, msg, sizeof msg) != 0) ||
       (plot && probe_dir(plot, msg, sizeof msg) != 0) ||
       (json && csv && strcmp(json, "-") == 0 && strcmp(csv, "-") == 0 &&
        snprintf(msg, sizeof msg, "--json - and --csv -: only one can be standard output")));
  if (cli_mpi_any(bad)) return bad ? cli_fail(EXIT_USAGE, msg) : EXIT_USAGE;
  return 0;
}

/* "a,b,c" -> metric indices; -1 with msg on an unknown name. */
int study_parse_metrics(sidetrack_problem pb, const char *what, const char *list, int stats, size_t *idx,
                        size_t *n, char *msg, size_t msglen) {
  size_t k = 0;
  const char *p = list;
  for (;;) {
    const char *comma = strchr(p, ',');
    size_t len = comma ? (size_t)(comma - p) : strlen(p);
    char name[SIDETRACK_NAME_MAX];
    while (len > 0 && *p == ' ') p++, len--;
    while (len > 0 && p[len - 1] == ' ') len--;
    if (len == 0 || len >= sizeof name) {
      snprintf(msg, msglen, "%s %s: an empty or over-long metric name", what, list);
      return -1;
    }
    memcpy(name, p, len);
    name[len] = '\0';
    int i = sidetrack_study_metric_index(pb, name);
    if ((i < 0 || (size_t)i >= sidetrack_metric_count()) && strchr(name, '.')) {
      char why[512] = "";
      if (!stats) {
        snprintf(msg, msglen,
                 "%s %s: '%s' is a statistic over the [uncertain] samples, not an output of this study", what,
                 list, name);
        return -1;
      }
      if (sidetrack_problem_add_metric(pb, name, why, sizeof why) != SIDETRACK_OK) {
        snprintf(msg, msglen, "%s %s: %s", what, list, why);
        return -1;
      }
      i = sidetrack_study_metric_index(pb, name);
    }
    if (i < 0) {
      size_t nm = stats ? sidetrack_study_metric_count(pb) : sidetrack_metric_count(),
             used = (size_t)snprintf(msg, msglen, "%s %s: unknown metric '%s' (metrics:", what, list, name);
      for (size_t j = 0; j < nm && used < msglen; j++)
        used += (size_t)snprintf(msg + used, msglen - used, " %s", sidetrack_study_metric_name(pb, j));
      if (stats && sidetrack_problem_nuncertain(pb) > 0 && used < msglen)
        used += (size_t)snprintf(msg + used, msglen - used, ", or a statistic METRIC.STAT");
      if (used < msglen) snprintf(msg + used, msglen - used, ")");
      return -1;
    }
    for (size_t j = 0; j < k; j++)
      if (idx[j] == (size_t)i) {
        snprintf(msg, msglen, "%s %s: '%s' given twice", what, list, name);
        return -1;
      }
    idx[k++] = (size_t)i;
    if (!comma) break;
    p = comma + 1;
  }
  *n = k;
  return 0;
}

const char *cli_eng(char *buf, size_t n, sidetrack_dim dim, double si) {
  switch (dim) {
    case SIDETRACK_DIM_LENGTH:
      snprintf(buf, n, "%.4g mm", si * 1e3);
      break;
    case SIDETRACK_DIM_FORCE:
      snprintf(buf, n, "%.4g kN", si * 1e-3);
      break;
    case SIDETRACK_DIM_ANGULAR_SPEED:
      snprintf(buf, n, "%.4g rad/s (%.3g rpm)", si, si * 30.0 / 3.14159265358979323846);
      break;
    case SIDETRACK_DIM_TORQUE:
      snprintf(buf, n, "%.4g N m", si);
      break;
    case SIDETRACK_DIM_TIME:
      if (si >= 3600)
        snprintf(buf, n, "%.4g h", si / 3600);
      else
        snprintf(buf, n, "%.4g s", si);
      break;
    case SIDETRACK_DIM_STIFFNESS:
      snprintf(buf, n, "%.4g kN/mm", si * 1e-6);
      break;
    default:
      snprintf(buf, n, "%.4g", si);
  }
  return buf;
}

int cli_algorithm_arg(const char *opt, const char *v) {
  static const char *const names[] = {"cobyla", "neldermead", "sbplx", "bobyqa",
                                      "direct", "crs2",       "isres", "mlsl"};
  sidetrack_optimiser_options o;
  sidetrack_optimiser_options_preset(&o, "default");
  char why[256] = "";
  int fits = v && strlen(v) < sizeof o.algorithm;
  if (fits) {
    snprintf(o.algorithm, sizeof o.algorithm, "%s", v);
    fits = sidetrack_optimiser_options_validate(&o, why, sizeof why) == SIDETRACK_OK;
  }
  if (fits) return 0;
  char msg[512];
  const char *near = cli_nearest(v ? v : "", names, sizeof names / sizeof names[0]);
  snprintf(msg, sizeof msg,
           "%s %.60s: not an algorithm (cobyla, neldermead, sbplx, bobyqa, direct, crs2, isres, mlsl)%s%s%s",
           opt, v ? v : "", near ? "; did you mean " : "", near ? near : "", near ? "?" : "");
  return cli_fail(EXIT_USAGE, msg);
}

/* Whether the run's journal held rows before it (set by cli_note_journal):
 * without, every row answered by the journal repeats a design of this run. */
static int journal_existed = 1;

void cli_note_journal(const char *jpath) { journal_existed = jpath && jpath[0] && access(jpath, F_OK) == 0; }

const char *cli_cached_words(void) {
  return journal_existed ? "from the journal" : "repeats of this run's designs";
}
