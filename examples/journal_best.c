/*
 * journal_best.c -- read a journal and print the best feasible design.
 *
 * Shows: the journal as the record of a study. Every evaluation of
 * `sidetrack optimise` / `pareto` (or of sidetrack_opt_run) is a row of an
 * SQLite journal; sidetrack_journal_each hands them back one by one as
 * sidetrack_evaluation records (design, every metric, constraints, status),
 * here to find the best feasible one for the problem's objective. With no
 * journal at hand it first makes one: a short sidetrack_opt_run of the
 * problem (budget 4), journaled to JOURNAL.
 *
 * Run:   ./example_journal_best problems/min-overcut.ini run.journal.sqlite
 *        (PROBLEM with [design] and [objective]; JOURNAL is read if it exists)
 */
#define _POSIX_C_SOURCE 200809L
#include <sidetrack.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* A short optimisation that leaves its journal at path. */
static int make_journal(const sidetrack_problem pb, const char *path) {
  sidetrack_opt opt = sidetrack_opt_create(pb);
  sidetrack_opt_result r;
  int ok = opt && sidetrack_opt_set_max_evaluations(opt, 4) == SIDETRACK_OK &&
           sidetrack_opt_set_journal(opt, path, 0) == SIDETRACK_OK &&
           sidetrack_opt_run(opt, &r) == SIDETRACK_OK;
  if (!ok)
    fprintf(stderr, "optimise: %s\n", opt ? sidetrack_opt_errmsg(opt) : "out of memory");
  else
    printf("made %s: %ld evaluations\n", path, r.evaluations);
  sidetrack_opt_destroy(opt);
  return ok ? 0 : -1;
}

/* What the row callback keeps: the best feasible evaluation so far. */
typedef struct {
  int metric;            /* sidetrack_metric_index of the objective */
  sidetrack_sense sense; /* minimise or maximise it */
  long rows, feasible, best_id;
  double best_value;
  double best_design[64]; /* a copy: ev's arrays live only during the call */
  size_t ndesign;
} best_state;

static int on_row(void *ud, const sidetrack_evaluation *ev) {
  best_state *b = ud;
  b->rows++;
  if (ev->status != SIDETRACK_EVAL_OK || !ev->feasible) return 0; /* failed or infeasible */
  b->feasible++;
  double v = ev->metrics[b->metric];
  int better = b->sense == SIDETRACK_MAXIMIZE ? v > b->best_value : v < b->best_value;
  if (b->best_id == 0 || better) {
    b->best_id = ev->id;
    b->best_value = v;
    b->ndesign = ev->ndesign < 64 ? ev->ndesign : 64;
    memcpy(b->best_design, ev->design, b->ndesign * sizeof *ev->design);
  }
  return 0; /* 0: go on; nonzero would stop the iteration */
}

int main(int argc, char **argv) {
  const char *path = argc > 1 ? argv[1] : "problems/min-overcut.ini";
  const char *jpath = argc > 2 ? argv[2] : "example.journal.sqlite";
  sidetrack_problem pb = sidetrack_problem_create();
  if (!pb || sidetrack_problem_load(pb, path) != SIDETRACK_OK ||
      sidetrack_problem_validate(pb) != SIDETRACK_OK || sidetrack_problem_nobjectives(pb) == 0) {
    fprintf(stderr, "%s\n", pb ? sidetrack_problem_errmsg(pb) : "out of memory");
    sidetrack_problem_destroy(pb);
    return 2;
  }
  if (access(jpath, F_OK) != 0 && make_journal(pb, jpath) != 0) {
    sidetrack_problem_destroy(pb);
    return 1;
  }

  char msg[512];
  sidetrack_journal j = NULL; /* read-only: creates nothing beside the file */
  if (sidetrack_journal_open_read(&j, jpath, msg, sizeof msg) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", msg);
    sidetrack_problem_destroy(pb);
    return 2;
  }
  const sidetrack_objective *ob = sidetrack_problem_objective(pb, 0);
  best_state b;
  memset(&b, 0, sizeof b);
  b.metric = sidetrack_metric_index(ob->metric);
  b.sense = ob->sense;
  sidetrack_status st = sidetrack_journal_each(j, on_row, &b);
  if (st != SIDETRACK_OK) fprintf(stderr, "%s\n", sidetrack_journal_errmsg(j));
  printf("%s: %ld evaluations, %ld feasible\n", jpath, b.rows, b.feasible);
  if (st == SIDETRACK_OK && b.best_id > 0) {
    printf("best feasible: evaluation %ld, %s = %.6g\n", b.best_id, ob->metric, b.best_value);
    for (size_t i = 0; i < b.ndesign; i++) /* the journal's design keys, in [design] order */
      printf("  %-28s %.10g\n", sidetrack_journal_design_key(j, i), b.best_design[i]);
  } else if (st == SIDETRACK_OK) {
    printf("no feasible design\n");
  }
  sidetrack_journal_close(j);
  sidetrack_problem_destroy(pb);
  return st != SIDETRACK_OK ? 2 : b.best_id > 0 ? 0 : 1;
}
