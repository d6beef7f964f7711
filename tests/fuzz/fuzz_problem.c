/*
 * fuzz_problem -- libFuzzer target for the problem-file reader (problem.c on
 * libinih) and the --set parser.
 *
 * Each input is written to a scratch file (fuzz_common.h), loaded with
 * sidetrack_problem_load and validated with sidetrack_problem_validate. The
 * input's first line, up to the first newline and without leading '#', ';'
 * and blanks, is also applied as a --set "KEY=VALUE" with
 * sidetrack_problem_set: when the file loaded, to the loaded problem (a
 * first line "# tool.L2 = 300 mm" is a comment of the file), which is then
 * validated again; and to a fresh handle (the paper preset).
 *
 * Invariants (a violation traps, libFuzzer reports a crash):
 *  - a failing call leaves a non-empty sidetrack_problem_errmsg; a failed
 *    load leaves the paper preset and no design, objective or constraint; a
 *    failed --set leaves the parameters as they were;
 *  - a successful load keeps the path and a 16-hex-digit digest;
 *  - a validated problem has valid model parameters (sidetrack_params_validate
 *    agrees), finite design ranges lower < upper with the start inside, at
 *    most two objectives, finite constraint bounds on known metrics.
 * Nothing here simulates.
 */
#include "fuzz_common.h"

#include "sidetrack.h"

#include <math.h>

static void check_digest(const sidetrack_problem pb) {
  const char *d = sidetrack_problem_digest(pb);
  FUZZ_CHECK(d != NULL);
  FUZZ_CHECK(strlen(d) == 16);
  for (size_t i = 0; i < 16; i++) FUZZ_CHECK((d[i] >= '0' && d[i] <= '9') || (d[i] >= 'a' && d[i] <= 'f'));
}

static void check_failed(const sidetrack_problem pb, sidetrack_status st) {
  FUZZ_CHECK(st != SIDETRACK_OK);
  const char *m = sidetrack_problem_errmsg(pb);
  if (fuzz_verbose()) fprintf(stderr, "  %s: %s\n", sidetrack_strerror(st), m ? m : "(null)");
  FUZZ_CHECK(m != NULL && m[0] != '\0');
  FUZZ_CHECK(strlen(m) < 8192);
}

/* After a successful sidetrack_problem_validate. */
static void check_valid(const sidetrack_problem pb) {
  char why[1024] = "";
  FUZZ_CHECK(sidetrack_params_validate(sidetrack_problem_params(pb), why, sizeof why) == SIDETRACK_OK);
  check_digest(pb);
  size_t nd = sidetrack_problem_ndesign(pb);
  FUZZ_CHECK(nd <= 32);
  for (size_t i = 0; i < nd; i++) {
    const sidetrack_design_var *d = sidetrack_problem_design(pb, i);
    FUZZ_CHECK(d != NULL);
    FUZZ_CHECK(sidetrack_param_find(d->key) != NULL);
    FUZZ_CHECK(isfinite(d->lower) && isfinite(d->upper) && d->lower < d->upper);
    FUZZ_CHECK(d->start >= d->lower && d->start <= d->upper);
  }
  FUZZ_CHECK(sidetrack_problem_design(pb, nd) == NULL);
  size_t no = sidetrack_problem_nobjectives(pb);
  FUZZ_CHECK(no <= 2);
  if (nd > 0) FUZZ_CHECK(no >= 1);
  for (size_t i = 0; i < no; i++)
    FUZZ_CHECK(sidetrack_metric_index(sidetrack_problem_objective(pb, i)->metric) >= 0);
  size_t nc = sidetrack_problem_nconstraints(pb);
  FUZZ_CHECK(nc <= 16);
  for (size_t i = 0; i < nc; i++) {
    const sidetrack_constraint *c = sidetrack_problem_constraint(pb, i);
    FUZZ_CHECK(sidetrack_metric_index(c->metric) >= 0);
    FUZZ_CHECK(isfinite(c->bound));
    FUZZ_CHECK(c->op == SIDETRACK_LE || c->op == SIDETRACK_GE);
  }
  char omsg[1024] = "";
  FUZZ_CHECK(sidetrack_optimiser_options_validate(sidetrack_problem_optimiser(pb), omsg, sizeof omsg) ==
             SIDETRACK_OK);
}

static void validate_and_check(sidetrack_problem pb) {
  sidetrack_status st = sidetrack_problem_validate(pb);
  if (fuzz_verbose() && st == SIDETRACK_OK)
    fprintf(stderr, "  valid: %zu design, %zu objectives, %zu constraints\n", sidetrack_problem_ndesign(pb),
            sidetrack_problem_nobjectives(pb), sidetrack_problem_nconstraints(pb));
  if (st == SIDETRACK_OK)
    check_valid(pb);
  else
    check_failed(pb, st);
}

static void apply_set(sidetrack_problem pb, const char *assignment) {
  sidetrack_params before;
  memcpy(&before, sidetrack_problem_params(pb), sizeof before);
  sidetrack_status st = sidetrack_problem_set(pb, assignment);
  if (st != SIDETRACK_OK) {
    check_failed(pb, st);
    FUZZ_CHECK(memcmp(&before, sidetrack_problem_params(pb), sizeof before) == 0);
    return;
  }
  check_digest(pb);
  validate_and_check(pb);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  fuzz_setup("problem");
  fuzz_write(data, size);

  /* the --set assignment: the first line without leading '#', ';' and
   * blanks, so that "# tool.L2 = 300 mm" is both a comment of the file and
   * an override of the loaded problem */
  const uint8_t *nl = memchr(data, '\n', size);
  size_t n1 = nl ? (size_t)(nl - data) : size, skip = 0;
  while (skip < n1 && (data[skip] == '#' || data[skip] == ';' || data[skip] == ' ' || data[skip] == '\t'))
    skip++;
  char *first = fuzz_strndup(data + skip, n1 - skip);

  sidetrack_problem pb = sidetrack_problem_create();
  FUZZ_CHECK(pb != NULL);
  sidetrack_status st = sidetrack_problem_load(pb, fuzz_file);
  if (st == SIDETRACK_OK) {
    FUZZ_CHECK(sidetrack_problem_path(pb) && strcmp(sidetrack_problem_path(pb), fuzz_file) == 0);
    check_digest(pb);
    validate_and_check(pb);
    apply_set(pb, first);
  } else {
    /* a failed load keeps the message and the path, the rest is the preset */
    check_failed(pb, st);
    sidetrack_params preset;
    sidetrack_params_preset(&preset, "paper");
    FUZZ_CHECK(memcmp(&preset, sidetrack_problem_params(pb), sizeof preset) == 0);
    FUZZ_CHECK(sidetrack_problem_ndesign(pb) == 0 && sidetrack_problem_nobjectives(pb) == 0 &&
               sidetrack_problem_nconstraints(pb) == 0);
  }
  sidetrack_problem_destroy(pb);

  sidetrack_problem fresh = sidetrack_problem_create();
  FUZZ_CHECK(fresh != NULL);
  apply_set(fresh, first);
  sidetrack_problem_destroy(fresh);

  free(first);
  return 0;
}
