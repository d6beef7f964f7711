/*
 * test_tmpdir.h -- the group fixture of the cmocka tests that write problem
 * files: a fresh directory under /tmp (dir) for the group and the absolute
 * path of problems/paper.ini (paper) for their `base =` lines. The tests
 * run from the project root (CTest's WORKING_DIRECTORY).
 *
 * Include after cmocka.h in one test file; define TMPDIR_TAG first (the
 * directory's prefix, e.g. "uq").
 */
#ifndef SIDETRACK_TEST_TMPDIR_H
#define SIDETRACK_TEST_TMPDIR_H

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

static char dir[256], paper[4200];

static int setup(void **state) {
  (void)state;
  snprintf(dir, sizeof dir, "/tmp/sidetrack_test_%s.XXXXXX", TMPDIR_TAG);
  if (!mkdtemp(dir)) return -1;
  char cwd[4096];
  if (!getcwd(cwd, sizeof cwd)) return -1;
  snprintf(paper, sizeof paper, "%s/problems/paper.ini", cwd);
  return 0;
}

static int teardown(void **state) {
  (void)state;
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  return system(cmd) == 0 ? 0 : -1;
}

/* A problem file NAME.ini in dir: "[problem] base = paper" then body;
 * loaded and validated, the status must be expect (the reader's message
 * on stderr otherwise). Needs sidetrack.h. */
static inline sidetrack_problem tmp_problem(const char *name, const char *body, sidetrack_status expect) {
  char path[512], text[8192];
  snprintf(path, sizeof path, "%s/%s.ini", dir, name);
  snprintf(text, sizeof text, "[problem]\nbase = %s\n%s", paper, body);
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
  sidetrack_problem pb = sidetrack_problem_create();
  assert_non_null(pb);
  sidetrack_status st = sidetrack_problem_load(pb, path);
  if (st == SIDETRACK_OK) st = sidetrack_problem_validate(pb);
  if (st != expect) fprintf(stderr, "%s: %s\n", name, sidetrack_problem_errmsg(pb));
  assert_int_equal(st, expect);
  return pb;
}

#endif
