/*
 * util.c -- messages, clock, atomic file output.
 */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <errno.h>
#include <sys/stat.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

void st_msg(char *msg, size_t len, const char *fmt, ...) {
  if (!msg || len == 0) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, len, fmt, ap);
  va_end(ap);
}

double st_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

sidetrack_status st_atomic_open(st_atomic_file *af, const char *path, char *msg, size_t msglen) {
  memset(af, 0, sizeof *af);
  if (strcmp(path, "-") == 0) {
    af->f = stdout;
    af->is_stdout = 1;
    return SIDETRACK_OK;
  }
  if (strlen(path) + 32 >= sizeof af->tmp) {
    st_msg(msg, msglen, "%s: path too long", path);
    return SIDETRACK_EIO;
  }
  snprintf(af->path, sizeof af->path, "%s", path);
  snprintf(af->tmp, sizeof af->tmp, "%s.tmp.%ld", path, (long)getpid());
  af->f = fopen(af->tmp, "w");
  if (!af->f) {
    st_msg(msg, msglen, "%s: cannot write: %s", path, strerror(errno));
    return SIDETRACK_EIO;
  }
  return SIDETRACK_OK;
}

sidetrack_status st_atomic_commit(st_atomic_file *af, char *msg, size_t msglen) {
  if (af->is_stdout) {
    fflush(stdout);
    return ferror(stdout) ? SIDETRACK_EIO : SIDETRACK_OK;
  }
  int bad = ferror(af->f);
  if (fclose(af->f) != 0) bad = 1;
  af->f = NULL;
  if (bad || rename(af->tmp, af->path) != 0) {
    st_msg(msg, msglen, "%s: cannot write: %s", af->path, strerror(errno));
    remove(af->tmp);
    return SIDETRACK_EIO;
  }
  return SIDETRACK_OK;
}

void st_atomic_abort(st_atomic_file *af) {
  if (af->is_stdout || !af->f) return;
  fclose(af->f);
  af->f = NULL;
  remove(af->tmp);
}

/* mkdir -p */
sidetrack_status st_mkdirs(const char *dir, char *msg, size_t msglen) {
  char buf[4096];
  size_t n = strlen(dir);
  if (n == 0 || n >= sizeof buf) {
    st_msg(msg, msglen, "%s: invalid directory name", dir);
    return SIDETRACK_EIO;
  }
  memcpy(buf, dir, n + 1);
  for (size_t i = 1; i <= n; i++) {
    if (buf[i] != '/' && buf[i] != '\0') continue;
    char c = buf[i];
    buf[i] = '\0';
    if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
      st_msg(msg, msglen, "%s: cannot create directory: %s", buf, strerror(errno));
      return SIDETRACK_EIO;
    }
    buf[i] = c;
  }
  struct stat sb;
  if (stat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode)) {
    st_msg(msg, msglen, "%s: not a directory", dir);
    return SIDETRACK_EIO;
  }
  return SIDETRACK_OK;
}

sidetrack_status st_write_text(const char *path, const char *text, char *msg, size_t msglen) {
  st_atomic_file af;
  sidetrack_status st = st_atomic_open(&af, path, msg, msglen);
  if (st != SIDETRACK_OK) return st;
  if (fputs(text, af.f) == EOF || fputc('\n', af.f) == EOF) {
    st_msg(msg, msglen, "%s: cannot write: %s", path, strerror(errno));
    st_atomic_abort(&af);
    return SIDETRACK_EIO;
  }
  return st_atomic_commit(&af, msg, msglen);
}

unsigned st_ncores(void) {
  long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 && n < 4096 ? (unsigned)n : 1u;
}
