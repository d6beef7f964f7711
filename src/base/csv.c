/*
 * csv.c -- the one reader of the CSV inputs (the [calibrate] data file and
 * `sweep --designs`), so that both follow one set of rules:
 *   - the file is opened as every input (sidetrack_input_open: regular
 *     files only, never waiting on a FIFO, noted as an input);
 *   - a UTF-8 byte order mark at the start is skipped;
 *   - a NUL byte anywhere is refused ("PATH:LINE: a NUL byte (column C): not
 *     a text file"), found in the bytes getline read, not by strlen;
 *   - a double quote is refused: quoted cells are not supported;
 *   - blank lines and lines starting with '#' are skipped; cells are split
 *     at commas and trimmed of blanks, "\r" and "\n";
 *   - a line longer than max_line bytes is refused.
 */
#define _POSIX_C_SOURCE 200809L
#include "base.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct sidetrack_csv_s {
  FILE *f;
  char *path;
  char *line;
  size_t cap, max_line;
  int lineno;
};

sidetrack_csv sidetrack_csv_open(const char *path, size_t max_line, char *msg, size_t msglen) {
  sidetrack_csv c = calloc(1, sizeof *c);
  if (!c || !(c->path = strdup(path))) {
    free(c);
    st_msg(msg, msglen, "%s: out of memory", path);
    return NULL;
  }
  c->f = sidetrack_input_open(path, msg, msglen);
  if (!c->f) {
    free(c->path), free(c);
    return NULL;
  }
  c->max_line = max_line ? max_line : 8190;
  return c;
}

int sidetrack_csv_line(const sidetrack_csv c) { return c ? c->lineno : 0; }

static int is_blank_char(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n'; }

int sidetrack_csv_row(sidetrack_csv c, char **cells, size_t max, size_t *ncells, char *msg, size_t msglen) {
  *ncells = 0;
  for (;;) {
    errno = 0;
    ssize_t got = getline(&c->line, &c->cap, c->f);
    if (got < 0) {
      if (ferror(c->f)) {
        st_msg(msg, msglen, "%s: cannot read: %s", c->path, errno ? strerror(errno) : "I/O error");
        return -1;
      }
      return 0;
    }
    c->lineno++;
    size_t n = (size_t)got;
    char *s = c->line;
    if (c->lineno == 1 && n >= 3 && memcmp(s, "\xef\xbb\xbf", 3) == 0) s += 3, n -= 3; /* BOM */
    const char *nul = memchr(s, '\0', n);
    if (nul) {
      st_msg(msg, msglen, "%s:%d: a NUL byte (column %zu): not a text file", c->path, c->lineno,
             (size_t)(nul - s) + 1);
      return -1;
    }
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r')) s[--n] = '\0';
    if (n > c->max_line) {
      st_msg(msg, msglen, "%s:%d: line longer than %zu bytes", c->path, c->lineno, c->max_line);
      return -1;
    }
    if (memchr(s, '"', n)) {
      st_msg(msg, msglen, "%s:%d: quoted cells are not supported", c->path, c->lineno);
      return -1;
    }
    while (*s && is_blank_char(*s)) s++;
    if (*s == '\0' || *s == '#') continue;
    size_t k = 0;
    for (char *p = s;;) {
      char *comma = strchr(p, ',');
      if (comma) *comma = '\0';
      while (*p && is_blank_char(*p)) p++;
      char *e = p + strlen(p);
      while (e > p && is_blank_char(e[-1])) *--e = '\0';
      if (k < max) cells[k] = p;
      k++;
      if (!comma) break;
      p = comma + 1;
    }
    *ncells = k;
    return 1;
  }
}

void sidetrack_csv_close(sidetrack_csv c) {
  if (!c) return;
  if (c->f) fclose(c->f);
  free(c->line), free(c->path), free(c);
}
