/*
 * journal_best.c -- read a journal and print the best feasible design.
 *
 * Shows: the journal as the record of a study. Every evaluation of
 * `sidetrack optimise` / `pareto` (or of sidetrack_opt_run) is a row of an
 * SQLite journal; sidetrack_journal_export writes them as CSV, which this
 * program reads back to find the best feasible row for the problem's
 * objective. With no journal at hand it first makes one: a short
 * sidetrack_opt_run of the problem (budget 4), journaled to JOURNAL.
 *
 * Run:   ./example_journal_best problems/min-overcut.ini run.journal.sqlite
 *        (PROBLEM with [design] and [objective], JOURNAL: read if it exists)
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
  if (access(jpath, F_OK) != 0 && make_journal(pb, jpath) != 0) return 1;

  char msg[512];
  sidetrack_journal j = NULL;
  if (sidetrack_journal_open_read(&j, jpath, msg, sizeof msg) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", msg);
    return 2;
  }
  FILE *csv = tmpfile();
  if (!csv || sidetrack_journal_export(j, csv, 1, msg, sizeof msg) != SIDETRACK_OK) {
    fprintf(stderr, "%s\n", csv ? msg : "tmpfile failed");
    return 1;
  }
  sidetrack_journal_close(j);
  rewind(csv);

  /* CSV columns: id,start,status,feasible,objective,DESIGN KEYS...,METRICS...,... */
  const sidetrack_objective *ob = sidetrack_problem_objective(pb, 0);
  size_t nd = sidetrack_problem_ndesign(pb);
  char line[8192], best[8192] = "";
  double best_value = 0;
  long rows = 0, feasible = 0;
  if (!fgets(line, sizeof line, csv)) return 1; /* header */
  while (fgets(line, sizeof line, csv)) {
    char copy[8192];
    snprintf(copy, sizeof copy, "%s", line);
    char *save = NULL, *id = strtok_r(copy, ",", &save);
    strtok_r(NULL, ",", &save); /* start */
    char *status = strtok_r(NULL, ",", &save), *feas = strtok_r(NULL, ",", &save);
    char *obj = strtok_r(NULL, ",", &save);
    rows++;
    if (!id || !status || !feas || !obj || strcmp(status, "ok") != 0 || strcmp(feas, "1") != 0) continue;
    feasible++;
    double v = strtod(obj, NULL);
    int better = ob->sense == SIDETRACK_MAXIMIZE ? v > best_value : v < best_value;
    if (!best[0] || better) best_value = v, snprintf(best, sizeof best, "%s", line);
  }
  fclose(csv);
  printf("%s: %ld evaluations, %ld feasible\n", jpath, rows, feasible);
  if (!best[0]) {
    printf("no feasible design\n");
    sidetrack_problem_destroy(pb);
    return 1;
  }
  printf("best feasible: %s = %.6g\n", ob->metric, best_value);
  /* the design values follow the objective column, in [design] order */
  char *save = NULL, *tok = strtok_r(best, ",", &save);
  for (int c = 1; tok && c < 5; c++) tok = strtok_r(NULL, ",", &save);
  for (size_t i = 0; i < nd && (tok = strtok_r(NULL, ",", &save)); i++)
    printf("  %-28s %.10g\n", sidetrack_problem_design(pb, i)->key, strtod(tok, NULL));
  sidetrack_problem_destroy(pb);
  return 0;
}
