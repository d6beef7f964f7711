/*
 * fuzz_common.h -- shared by the libFuzzer targets in tests/fuzz/: a private
 * scratch directory and one input file in it, rewritten for every input.
 *
 * The scratch directory is made once under $TMPDIR (default /tmp). It holds
 * symbolic links to every file of ./problems/ and to ./problems itself, so
 * that a fuzzed problem file can name a base ("base = paper.ini" or
 * "base = problems/paper.ini") as the committed problem files do. The
 * fuzzers therefore run with the project root as working directory
 * (scripts/fuzz.sh does so). The directory is removed at normal exit; a
 * crash leaves it behind, which is why scripts/fuzz.sh points TMPDIR at a
 * directory of its own.
 */
#ifndef SIDETRACK_FUZZ_COMMON_H
#define SIDETRACK_FUZZ_COMMON_H

#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#define FUZZ_CHECK(cond)                                                             \
  do {                                                                               \
    if (!(cond)) {                                                                   \
      fprintf(stderr, "%s:%d: invariant violated: %s\n", __FILE__, __LINE__, #cond); \
      __builtin_trap();                                                              \
    }                                                                                \
  } while (0)

static char fuzz_dir[PATH_MAX];
static char fuzz_file[PATH_MAX + 32];
static int fuzz_fd = -1;

static inline void fuzz_cleanup(void) {
  if (!fuzz_dir[0]) return;
  DIR *d = opendir(fuzz_dir);
  if (d) {
    struct dirent *e;
    char p[PATH_MAX + 300];
    while ((e = readdir(d)) != NULL) {
      if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
      snprintf(p, sizeof p, "%s/%s", fuzz_dir, e->d_name);
      unlink(p);
    }
    closedir(d);
  }
  rmdir(fuzz_dir);
  fuzz_dir[0] = '\0';
}

/* The scratch directory and the input file FUZZ_DIR/input.XXXXXX (suffix
 * given); aborts when they cannot be made: a fuzzer without them tests
 * nothing. */
static inline void fuzz_setup(const char *stem) {
  if (fuzz_fd >= 0) return;
  const char *tmp = getenv("TMPDIR");
  if (!tmp || !tmp[0]) tmp = "/tmp";
  snprintf(fuzz_dir, sizeof fuzz_dir, "%s/sidetrack-%s.XXXXXX", tmp, stem);
  if (!mkdtemp(fuzz_dir)) {
    perror("fuzz: mkdtemp");
    abort();
  }
  atexit(fuzz_cleanup);
  char cwd[PATH_MAX], src[PATH_MAX + 300], dst[PATH_MAX + 300];
  if (!getcwd(cwd, sizeof cwd)) {
    perror("fuzz: getcwd");
    abort();
  }
  DIR *d = opendir("problems");
  if (!d) {
    fprintf(stderr, "fuzz: no ./problems directory: run from the project root\n");
    abort();
  }
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    if (e->d_name[0] == '.') continue;
    snprintf(src, sizeof src, "%s/problems/%s", cwd, e->d_name);
    snprintf(dst, sizeof dst, "%s/%s", fuzz_dir, e->d_name);
    if (symlink(src, dst) != 0) perror("fuzz: symlink");
  }
  closedir(d);
  snprintf(src, sizeof src, "%s/problems", cwd);
  snprintf(dst, sizeof dst, "%s/problems", fuzz_dir);
  if (symlink(src, dst) != 0) perror("fuzz: symlink");
  snprintf(fuzz_file, sizeof fuzz_file, "%s/input.XXXXXX", fuzz_dir);
  fuzz_fd = mkstemp(fuzz_file);
  if (fuzz_fd < 0) {
    perror("fuzz: mkstemp");
    abort();
  }
}

/* Replace the input file's contents with data[0..size). */
static inline void fuzz_write(const uint8_t *data, size_t size) {
  if (ftruncate(fuzz_fd, 0) != 0) {
    perror("fuzz: ftruncate");
    abort();
  }
  size_t done = 0;
  while (done < size) {
    ssize_t w = pwrite(fuzz_fd, data + done, size - done, (off_t)done);
    if (w <= 0) {
      perror("fuzz: pwrite");
      abort();
    }
    done += (size_t)w;
  }
}

/* SIDETRACK_FUZZ_VERBOSE=1 in the environment: print each input's outcome
 * (for checking what a corpus file reaches). */
static inline int fuzz_verbose(void) {
  static int v = -1;
  if (v < 0) v = getenv("SIDETRACK_FUZZ_VERBOSE") != NULL;
  return v;
}

/* A NUL-terminated copy (cut at the first NUL, as a C caller sees it). */
static inline char *fuzz_strndup(const uint8_t *data, size_t size) {
  char *s = malloc(size + 1);
  if (!s) abort();
  memcpy(s, data, size);
  s[size] = '\0';
  return s;
}

#endif
