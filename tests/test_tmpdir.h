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

#endif
