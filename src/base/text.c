/*
 * text.c -- the text helpers every layer uses: trimming, whole numbers and
 * the edit distance behind every "did you mean" (problem-file keys,
 * sections and metrics in problem.c; commands and options in the CLI).
 * One rule each, so a typo gets the same treatment wherever it is typed.
 */
#include "base.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

static int blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

char *st_trim(const char *s, size_t n, char *buf, size_t bufn) {
  while (n > 0 && blank(*s)) s++, n--;
  while (n > 0 && blank(s[n - 1])) n--;
  if (n >= bufn) n = bufn - 1;
  memmove(buf, s, n);
  buf[n] = '\0';
  return buf;
}

void st_list_append(char *buf, size_t n, const char *name) {
  size_t used = strlen(buf);
  size_t need = strlen(name) + (used ? 2 : 0);
  if (used + need + 1 > n) return; /* keep whole names only */
  snprintf(buf + used, n - used, "%s%s", used ? ", " : "", name);
}

const char *st_name_of(const st_name *t, size_t n, int value) {
  for (size_t i = 0; i < n; i++)
    if (t[i].value == value) return t[i].name;
  return "?";
}

int st_value_of(const st_name *t, size_t n, const char *name, int *value) {
  for (size_t i = 0; name && i < n; i++)
    if (strcmp(name, t[i].name) == 0) {
      *value = t[i].value;
      return 0;
    }
  return -1;
}

sidetrack_status sidetrack_parse_integer(const char *text, int allow_negative, long *out,
                                         unsigned long *uout) {
  if (!text || (allow_negative ? !out : !uout)) return SIDETRACK_EINVAL;
  const char *p = text;
  if (*p == '+' || (*p == '-' && allow_negative)) p++;
  if (!*p) return SIDETRACK_ESYNTAX;
  for (const char *q = p; *q; q++)
    if (*q < '0' || *q > '9') return SIDETRACK_ESYNTAX;
  errno = 0;
  if (allow_negative) {
    long v = strtol(text, NULL, 10);
    if (errno == ERANGE) return SIDETRACK_EINVAL;
    *out = v;
  } else {
    unsigned long v = strtoul(text, NULL, 10);
    if (errno == ERANGE) return SIDETRACK_EINVAL;
    *uout = v;
  }
  return SIDETRACK_OK;
}

size_t sidetrack_edit_distance(const char *a, const char *b) {
  /* optimal string alignment: insertions, deletions, substitutions and
   * transpositions of neighbours ("jsno" -> "json") cost one each */
  enum { MAXLEN = 64 };
  if (!a || !b) return (size_t)-1;
  size_t na = strlen(a), nb = strlen(b);
  if (na > MAXLEN || nb > MAXLEN) return na > nb ? na : nb;
  size_t d[MAXLEN + 1][MAXLEN + 1];
  for (size_t i = 0; i <= na; i++) d[i][0] = i;
  for (size_t j = 0; j <= nb; j++) d[0][j] = j;
  for (size_t i = 1; i <= na; i++)
    for (size_t j = 1; j <= nb; j++) {
      size_t best = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
      if (d[i - 1][j] + 1 < best) best = d[i - 1][j] + 1;
      if (d[i][j - 1] + 1 < best) best = d[i][j - 1] + 1;
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] && d[i - 2][j - 2] + 1 < best)
        best = d[i - 2][j - 2] + 1;
      d[i][j] = best;
    }
  return d[na][nb];
}
