/*
 * problem.c -- problem files (INI) and --set overrides.
 *
 * A problem file has one INI section per key prefix of the MODEL 8 table
 * ([tool], [material], ..., [simulation]); `L1 = 640 mm` in [tool] sets the
 * key "tool.L1". Omitted keys keep the "paper" preset. An optional
 * [problem] section names a base file (loaded first, its values then
 * overridden), a name and a description.
 *
 * Parsing uses libinih through ini_parse_stream() with our own reader. The
 * reader sees every physical line first, so it counts lines (Debian's inih
 * passes no line numbers to the handler), rejects what inih would silently
 * mangle (over-long lines are split by inih, leading blanks start a
 * multi-line continuation, NUL bytes end a line early), strips comments
 * ('#' or ';' at the start of a line, ';' after a blank inside a line) and
 * hands inih a normalised "name=value" or "[section]" line.
 *
 * Loading is done in three steps per file: (1) parse and check the file's
 * syntax, sections and key names, collecting the assignments; (2) load the
 * base file, if any, recursively; (3) apply this file's assignments in file
 * order. Every error is one line in the handle: "FILE:LINE: KEY: reason",
 * "FILE:LINE: reason" for a line that has no recognisable key, "FILE: reason"
 * for whole-file errors, "--set KEY=VALUE: KEY: reason" for overrides.
 */
#define _POSIX_C_SOURCE 200809L
#include "internal.h"

#include <ini.h>

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#define ERRLEN 8192
#define MAX_BASE_DEPTH 8          /* base files may nest this deep */
#define MAX_FILE_BYTES (1L << 20) /* a problem file is text of a few kB */
#define MAX_SECTIONS 32
#define MAX_NAME 63               /* longest key or section name accepted */

/* ------------------------------------------------------------- the handle */

typedef struct {
  const char *file; /* NULL: the preset default; else a string of names[] */
  int line;         /* 0 for --set */
} origin_t;

struct sidetrack_problem_s {
  sidetrack_params p;
  size_t nkeys;
  origin_t *origin;   /* per key of the table: where it was last assigned */
  char **names;       /* owned strings (file paths, --set texts) origins point to */
  size_t nnames, capnames;
  char *path;         /* the problem file as given to load */
  char *name, *description; /* [problem] name, description (stored, unused) */
  char errmsg[ERRLEN];
};

static sidetrack_status seterr(sidetrack_problem pb, sidetrack_status st, const char *file,
                               int line, const char *key, const char *fmt, ...) ST_PRINTF(6, 7);

static sidetrack_status seterr(sidetrack_problem pb, sidetrack_status st, const char *file,
                               int line, const char *key, const char *fmt, ...) {
  size_t used = 0;
  char *m = pb->errmsg;
  int w = 0;
  m[0] = '\0';
  if (file && line > 0) w = snprintf(m, ERRLEN, "%s:%d: ", file, line);
  else if (file) w = snprintf(m, ERRLEN, "%s: ", file);
  if (w > 0) used = (size_t)w < ERRLEN ? (size_t)w : ERRLEN - 1;
  if (key && used < ERRLEN) {
    w = snprintf(m + used, ERRLEN - used, "%s: ", key);
    if (w > 0) used += (size_t)w < ERRLEN - used ? (size_t)w : ERRLEN - used - 1;
  }
  va_list ap;
  va_start(ap, fmt);
  if (used < ERRLEN) vsnprintf(m + used, ERRLEN - used, fmt, ap);
  va_end(ap);
  return st;
}

/* Keep a copy of s for the handle's lifetime (origins point to it). */
static const char *keep(sidetrack_problem pb, const char *s) {
  if (pb->nnames == pb->capnames) {
    size_t cap = pb->capnames ? 2 * pb->capnames : 8;
    char **n = realloc(pb->names, cap * sizeof *n);
    if (!n) return NULL;
    pb->names = n;
    pb->capnames = cap;
  }
  char *c = malloc(strlen(s) + 1);
  if (!c) return NULL;
  strcpy(c, s);
  pb->names[pb->nnames++] = c;
  return c;
}

static char *dupstr(const char *s) {
  char *c = malloc(strlen(s) + 1);
  if (c) strcpy(c, s);
  return c;
}

static void reset(sidetrack_problem pb) {
  sidetrack_params_preset(&pb->p, "paper");
  for (size_t i = 0; i < pb->nkeys; i++) pb->origin[i] = (origin_t){NULL, 0};
  for (size_t i = 0; i < pb->nnames; i++) free(pb->names[i]);
  pb->nnames = 0;
  free(pb->path), pb->path = NULL;
  free(pb->name), pb->name = NULL;
  free(pb->description), pb->description = NULL;
  pb->errmsg[0] = '\0';
}

sidetrack_problem sidetrack_problem_create(void) {
  sidetrack_problem pb = calloc(1, sizeof *pb);
  if (!pb) return NULL;
  pb->nkeys = sidetrack_param_count();
  pb->origin = calloc(pb->nkeys ? pb->nkeys : 1, sizeof *pb->origin);
  if (!pb->origin) {
    free(pb);
    return NULL;
  }
  reset(pb);
  return pb;
}

void sidetrack_problem_destroy(sidetrack_problem pb) {
  if (!pb) return;
  reset(pb);
  free(pb->names);
  free(pb->origin);
  free(pb);
}

const sidetrack_params *sidetrack_problem_params(const sidetrack_problem pb) {
  return pb ? &pb->p : NULL;
}

const char *sidetrack_problem_path(const sidetrack_problem pb) { return pb ? pb->path : NULL; }

const char *sidetrack_problem_errmsg(const sidetrack_problem pb) {
  return pb ? pb->errmsg : "no problem handle (out of memory?)";
}

/* ------------------------------------------------------- keys, suggestions */

static size_t key_index(const char *key) {
  const sidetrack_param_info *info = sidetrack_param_find(key);
  if (!info) return (size_t)-1;
  size_t n = sidetrack_param_count();
  for (size_t i = 0; i < n; i++)
    if (sidetrack_param_at(i) == info) return i;
  return (size_t)-1;
}

/* Levenshtein distance, for "did you mean"; large for long strings. */
static size_t edit_distance(const char *a, const char *b) {
  size_t la = strlen(a), lb = strlen(b);
  if (la > MAX_NAME || lb > MAX_NAME) return 1000;
  size_t prev[MAX_NAME + 1], cur[MAX_NAME + 1];
  for (size_t j = 0; j <= lb; j++) prev[j] = j;
  for (size_t i = 1; i <= la; i++) {
    cur[0] = i;
    for (size_t j = 1; j <= lb; j++) {
      size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      size_t del = prev[j] + 1, ins = cur[j - 1] + 1;
      cur[j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
    }
    memcpy(prev, cur, (lb + 1) * sizeof prev[0]);
  }
  return prev[lb];
}

/* Distance for suggestions: the edit distance, but a typed prefix of at
 * least 3 characters ("mat" for "material") counts as 1. */
static size_t closeness(const char *typed, const char *cand) {
  size_t tl = strlen(typed), d = edit_distance(typed, cand);
  if (tl >= 3 && tl < strlen(cand) && strncmp(typed, cand, tl) == 0 && d > 1) d = 1;
  return d;
}

/* The parameter sections: the key prefixes of the table, in table order. */
typedef struct {
  const char *name; /* points into a table key: not terminated at len */
  size_t len;
} secname;

static size_t param_sections(secname *out, size_t max) {
  size_t n = 0, nk = sidetrack_param_count();
  for (size_t i = 0; i < nk; i++) {
    const char *k = sidetrack_param_at(i)->key;
    const char *dot = strchr(k, '.');
    if (!dot) continue;
    size_t len = (size_t)(dot - k), j;
    for (j = 0; j < n; j++)
      if (out[j].len == len && strncmp(out[j].name, k, len) == 0) break;
    if (j == n && n < max) out[n++] = (secname){k, len};
  }
  return n;
}

/* ------------------------------------------------- extra section handlers */

/* Sections that are not parameter prefixes. Each lists its keys (checked
 * while parsing, used for suggestions) and applies a value in file order,
 * after the base file. Later issues register [design], [objective],
 * [constraints] and [optimiser] here; until then they are unknown sections. */
typedef sidetrack_status (*extra_apply_fn)(sidetrack_problem pb, const char *name,
                                           const char *value, char *why, size_t whylen);

typedef struct {
  const char *section;
  const char *const *keys; /* NULL-terminated */
  extra_apply_fn apply;
} extra_section;

static sidetrack_status problem_apply(sidetrack_problem pb, const char *name, const char *value,
                                      char *why, size_t whylen) {
  char **dst = NULL;
  if (strcmp(name, "base") == 0) return SIDETRACK_OK; /* handled while loading */
  if (strcmp(name, "name") == 0) dst = &pb->name;
  else if (strcmp(name, "description") == 0) dst = &pb->description;
  else {
    st_msg(why, whylen, "unknown key");
    return SIDETRACK_EKEY;
  }
  char *c = dupstr(value);
  if (!c) {
    st_msg(why, whylen, "out of memory");
    return SIDETRACK_ENOMEM;
  }
  free(*dst);
  *dst = c;
  return SIDETRACK_OK;
}

static const char *const problem_keys[] = {"base", "name", "description", NULL};

static const extra_section extra_sections[] = {
    {"problem", problem_keys, problem_apply},
    /* {"design", design_keys, design_apply},           later issue */
    /* {"objective", objective_keys, objective_apply},  later issue */
    /* {"constraints", ...}, {"optimiser", ...}         later issues */
};
#define NEXTRA (sizeof extra_sections / sizeof extra_sections[0])

/* Section index: 0..nps-1 parameter sections, nps.. extra sections; -1 unknown. */
typedef struct {
  secname ps[MAX_SECTIONS];
  size_t nps;
} sections;

static int section_find(const sections *S, const char *name, size_t len) {
  for (size_t i = 0; i < S->nps; i++)
    if (S->ps[i].len == len && strncmp(S->ps[i].name, name, len) == 0) return (int)i;
  for (size_t i = 0; i < NEXTRA; i++)
    if (strlen(extra_sections[i].section) == len && strncmp(extra_sections[i].section, name, len) == 0)
      return (int)(S->nps + i);
  return -1;
}

static void section_name(const sections *S, int idx, char *buf, size_t n) {
  if (idx < 0) snprintf(buf, n, "?");
  else if ((size_t)idx < S->nps) snprintf(buf, n, "%.*s", (int)S->ps[idx].len, S->ps[idx].name);
  else snprintf(buf, n, "%s", extra_sections[(size_t)idx - S->nps].section);
}

/* " (did you mean [tool]?)" or "". */
static void suggest_section(const sections *S, const char *name, char *buf, size_t n) {
  size_t best = 3;
  char bestname[MAX_NAME + 1] = "", cand[MAX_NAME + 1];
  buf[0] = '\0';
  for (size_t i = 0; i < S->nps + NEXTRA; i++) {
    section_name(S, (int)i, cand, sizeof cand);
    size_t d = closeness(name, cand);
    if (d < best) best = d, snprintf(bestname, sizeof bestname, "%s", cand);
  }
  if (bestname[0]) snprintf(buf, n, " (did you mean [%s]?)", bestname);
}

/* Nearest key for name in section sec (a parameter or extra section):
 * " (did you mean 'L1'?)" within the section, else
 * " (did you mean 'operation.wob'?)" from another section, else "". */
static void suggest_key(const sections *S, int sec, const char *name, char *buf, size_t n) {
  size_t best_same = 3, best_other = 3;
  char same[MAX_NAME + 1] = "", other[2 * MAX_NAME + 2] = "";
  char secbuf[MAX_NAME + 1];
  section_name(S, sec, secbuf, sizeof secbuf);
  buf[0] = '\0';
  size_t nk = sidetrack_param_count();
  for (size_t i = 0; i < nk; i++) {
    const char *k = sidetrack_param_at(i)->key;
    const char *dot = strchr(k, '.');
    if (!dot) continue;
    size_t d = closeness(name, dot + 1);
    int in_sec = strlen(secbuf) == (size_t)(dot - k) && strncmp(k, secbuf, (size_t)(dot - k)) == 0;
    if (in_sec && d < best_same) best_same = d, snprintf(same, sizeof same, "%s", dot + 1);
    if (!in_sec && d < best_other) best_other = d, snprintf(other, sizeof other, "%s", k);
  }
  if (sec >= 0 && (size_t)sec >= S->nps) {
    const char *const *ks = extra_sections[(size_t)sec - S->nps].keys;
    for (size_t i = 0; ks && ks[i]; i++) {
      size_t d = closeness(name, ks[i]);
      if (d < best_same) best_same = d, snprintf(same, sizeof same, "%s", ks[i]);
    }
  }
  if (same[0]) snprintf(buf, n, " (did you mean '%s'?)", same);
  else if (other[0]) snprintf(buf, n, " (did you mean '%s'?)", other);
}

/* Nearest full key for a --set key ("tool.L11" or a bare "L1"). */
static void suggest_full_key(const char *key, char *buf, size_t n) {
  size_t best = 3, nk = sidetrack_param_count();
  const char *bestkey = NULL;
  int bare = strchr(key, '.') == NULL;
  for (size_t i = 0; i < nk; i++) {
    const char *k = sidetrack_param_at(i)->key;
    const char *dot = strchr(k, '.');
    size_t d = closeness(key, k);
    if (bare && dot) {
      size_t d2 = closeness(key, dot + 1);
      if (d2 < d) d = d2;
    }
    if (d < best) best = d, bestkey = k;
  }
  buf[0] = '\0';
  if (bestkey) snprintf(buf, n, " (did you mean '%s'?)", bestkey);
}

/* ------------------------------------------------------------ file loading */

typedef struct {
  char *section, *name, *value;
  int line;
} entry;

typedef struct load_state load_state;

typedef struct {
  load_state *ls;
  const char *file; /* as shown in messages; kept by the handle */
  const char *data;
  size_t len, pos;
  int line;         /* physical line last handed to inih */
  int cur;          /* current section index, -1 before the first header */
  int content;      /* saw a section header or a key */
  sidetrack_status st;
  entry *entries;
  size_t n, cap;
  size_t base;      /* index of the [problem] base entry, or (size_t)-1 */
} frame;

struct load_state {
  sidetrack_problem pb;
  sections S;
  unsigned long long seen; /* bit i: section i appeared in some file of the chain */
  int depth;
  const char *chain[MAX_BASE_DEPTH + 2];
  dev_t dev[MAX_BASE_DEPTH + 2];
  ino_t ino[MAX_BASE_DEPTH + 2];
};

static int is_blank(char c) { return c == ' ' || c == '\t'; }

/* A plausible key at the start of a line, for messages about malformed lines. */
static void guess_key(const frame *f, const char *s, size_t n, char *buf, size_t bufn) {
  size_t k = 0;
  buf[0] = '\0';
  while (k < n && k < MAX_NAME &&
         ((s[k] >= 'a' && s[k] <= 'z') || (s[k] >= 'A' && s[k] <= 'Z') ||
          (s[k] >= '0' && s[k] <= '9') || s[k] == '_' || s[k] == '.' || s[k] == '-'))
    k++;
  if (k == 0 || f->cur < 0) return;
  if (k < n && !(is_blank(s[k]) || s[k] == '=' || s[k] == ':')) return;
  char sec[MAX_NAME + 1];
  section_name(&f->ls->S, f->cur, sec, sizeof sec);
  snprintf(buf, bufn, "%s.%.*s", sec, (int)k, s);
}

/* Bytes that a text problem file may not hold: NUL and other control
 * characters (tab excepted), DEL, and malformed UTF-8. Returns the offset of
 * the first bad byte, or n. */
static size_t bad_byte(const char *s, size_t n) {
  const unsigned char *u = (const unsigned char *)s;
  size_t i = 0;
  while (i < n) {
    unsigned c = u[i];
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t') || c == 0x7f) return i;
      i++;
      continue;
    }
    size_t len = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    if (len == 0 || i + len > n) return i;
    for (size_t j = 1; j < len; j++)
      if ((u[i + j] & 0xc0) != 0x80) return i;
    if ((c == 0xe0 && u[i + 1] < 0xa0) || (c == 0xed && u[i + 1] >= 0xa0) ||
        (c == 0xf0 && u[i + 1] < 0x90) || (c == 0xf4 && u[i + 1] >= 0x90))
      return i; /* overlong, surrogate, beyond U+10FFFF */
    i += len;
  }
  return n;
}

static char *fail_line(frame *f, sidetrack_status st, const char *key, const char *fmt, ...)
    ST_PRINTF(4, 5);

static char *fail_line(frame *f, sidetrack_status st, const char *key, const char *fmt, ...) {
  char why[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, sizeof why, fmt, ap);
  va_end(ap);
  f->st = seterr(f->ls->pb, st, f->file, f->line, key && key[0] ? key : NULL, "%s", why);
  return NULL;
}

/* inih's reader: one physical line per call, checked and normalised. */
static char *reader(char *str, int num, void *stream) {
  frame *f = stream;
  if (f->st != SIDETRACK_OK || f->pos >= f->len) return NULL;
  const char *s = f->data + f->pos;
  size_t rest = f->len - f->pos;
  const char *nl = memchr(s, '\n', rest);
  size_t n = nl ? (size_t)(nl - s) : rest;
  f->pos += n + (nl ? 1 : 0);
  f->line++;
  if (n > 0 && s[n - 1] == '\r') n--;
  if (f->line == 1 && n >= 3 && memcmp(s, "\xef\xbb\xbf", 3) == 0) s += 3, n -= 3; /* BOM */
  char key[2 * MAX_NAME + 2];

  size_t bad = bad_byte(s, n);
  if (bad < n && s[bad] == '\r')
    return fail_line(f, SIDETRACK_ESYNTAX, NULL,
                     "carriage return inside a line at column %zu (use LF or CRLF line ends)",
                     bad + 1);
  if (bad < n)
    return fail_line(f, SIDETRACK_ESYNTAX, NULL,
                     "binary data, not a text problem file (byte 0x%02x at column %zu)",
                     (unsigned)(unsigned char)s[bad], bad + 1);
  /* inih needs room for the line, "\r\n" and NUL; longer lines it splits */
  size_t maxlen = num > 3 ? (size_t)num - 3 : 0;
  if (n > maxlen) {
    while (n > 0 && is_blank(*s)) s++, n--;
    guess_key(f, s, n, key, sizeof key);
    return fail_line(f, SIDETRACK_ESYNTAX, key, "line is longer than %zu characters", maxlen);
  }
  while (n > 0 && is_blank(*s)) s++, n--; /* no multi-line continuations */
  while (n > 0 && is_blank(s[n - 1])) n--;
  if (n == 0 || s[0] == '#' || s[0] == ';') {
    strcpy(str, "\n");
    return str;
  }
  if (s[0] == '[') {
    const char *close = memchr(s, ']', n);
    if (!close)
      return fail_line(f, SIDETRACK_ESYNTAX, NULL, "unterminated section header '%.*s' (no ']')",
                       (int)(n > 40 ? 40 : n), s);
    const char *after = close + 1, *end = s + n;
    while (after < end && is_blank(*after)) after++;
    if (after < end && *after != ';' && *after != '#')
      return fail_line(f, SIDETRACK_ESYNTAX, NULL, "unexpected text '%.*s' after section header",
                       (int)(end - after > 40 ? 40 : end - after), after);
    const char *a = s + 1, *b = close;
    while (a < b && is_blank(*a)) a++;
    while (b > a && is_blank(b[-1])) b--;
    size_t len = (size_t)(b - a);
    if (len == 0) return fail_line(f, SIDETRACK_ESYNTAX, NULL, "empty section name '[]'");
    int idx = section_find(&f->ls->S, a, len);
    if (idx < 0) {
      char nm[MAX_NAME + 1], hint[160];
      snprintf(nm, sizeof nm, "%.*s", (int)(len > MAX_NAME ? MAX_NAME : len), a);
      suggest_section(&f->ls->S, nm, hint, sizeof hint);
      return fail_line(f, SIDETRACK_EKEY, NULL, "unknown section [%s]%s", nm, hint);
    }
    f->cur = idx;
    f->content = 1;
    f->ls->seen |= 1ull << idx;
    snprintf(str, (size_t)num, "[%.*s]\n", (int)len, a);
    return str;
  }
  const char *eq = memchr(s, '=', n);
  const char *colon = memchr(s, ':', eq ? (size_t)(eq - s) : n);
  if (!eq || colon) {
    guess_key(f, s, n, key, sizeof key);
    return fail_line(f, SIDETRACK_ESYNTAX, key, "%s (expected 'KEY = VALUE' or '[section]')",
                     colon ? "':' is not an assignment, use '='" : "missing '='");
  }
  size_t nlen = (size_t)(eq - s);
  while (nlen > 0 && is_blank(s[nlen - 1])) nlen--;
  if (nlen == 0) return fail_line(f, SIDETRACK_ESYNTAX, NULL, "missing key name before '='");
  if (f->cur < 0) {
    snprintf(key, sizeof key, "%.*s", (int)(nlen > MAX_NAME ? MAX_NAME : nlen), s);
    return fail_line(f, SIDETRACK_EKEY, key, "key before the first [section] header");
  }
  if (nlen > MAX_NAME) {
    char sec[MAX_NAME + 1];
    section_name(&f->ls->S, f->cur, sec, sizeof sec);
    return fail_line(f, SIDETRACK_EKEY, NULL, "unknown key '%.*s...' in [%s]", 20, s, sec);
  }
  /* value: up to a ';' that starts it or follows a blank (inline comment) */
  const char *v = eq + 1, *vend = s + n;
  while (v < vend && is_blank(*v)) v++;
  for (const char *c = v; c < vend; c++)
    if (*c == ';' && (c == v || is_blank(c[-1]))) {
      vend = c;
      break;
    }
  while (vend > v && is_blank(vend[-1])) vend--;
  f->content = 1;
  snprintf(str, (size_t)num, "%.*s=%.*s\n", (int)nlen, s, (int)(vend - v), v);
  return str;
}

/* inih's handler: check the key, detect duplicates, collect the entry. */
static int handler(void *user, const char *section, const char *name, const char *value) {
  frame *f = user;
  if (f->st != SIDETRACK_OK) return 0;
  const sections *S = &f->ls->S;
  int sec = section_find(S, section, strlen(section));
  char key[2 * MAX_NAME + 2], hint[200];
  snprintf(key, sizeof key, "%s.%s", section, name);
  if (sec < 0) { /* the reader accepts only known sections; a safety net */
    fail_line(f, SIDETRACK_EKEY, key, "unknown section [%s]", section);
    return 0;
  }
  int known = 0;
  if ((size_t)sec < S->nps) known = sidetrack_param_find(key) != NULL;
  else {
    const char *const *ks = extra_sections[(size_t)sec - S->nps].keys;
    for (size_t i = 0; ks && ks[i]; i++)
      if (strcmp(ks[i], name) == 0) known = 1;
  }
  if (!known) {
    suggest_key(S, sec, name, hint, sizeof hint);
    fail_line(f, SIDETRACK_EKEY, key, "unknown key '%s' in [%s]%s", name, section, hint);
    return 0;
  }
  for (size_t i = 0; i < f->n; i++)
    if (strcmp(f->entries[i].section, section) == 0 && strcmp(f->entries[i].name, name) == 0) {
      fail_line(f, SIDETRACK_ESYNTAX, key, "duplicate key, first set on line %d",
                f->entries[i].line);
      return 0;
    }
  if (f->n == f->cap) {
    size_t cap = f->cap ? 2 * f->cap : 32;
    entry *e = realloc(f->entries, cap * sizeof *e);
    if (!e) {
      fail_line(f, SIDETRACK_ENOMEM, key, "out of memory");
      return 0;
    }
    f->entries = e, f->cap = cap;
  }
  entry *e = &f->entries[f->n];
  e->section = dupstr(section), e->name = dupstr(name), e->value = dupstr(value);
  e->line = f->line;
  if (!e->section || !e->name || !e->value) {
    free(e->section), free(e->name), free(e->value);
    fail_line(f, SIDETRACK_ENOMEM, key, "out of memory");
    return 0;
  }
  if (strcmp(section, "problem") == 0 && strcmp(name, "base") == 0) f->base = f->n;
  f->n++;
  return 1;
}

/* Read a whole file into memory. */
static sidetrack_status read_all(const char *path, char **data, size_t *len, char *why,
                                 size_t whylen) {
  *data = NULL, *len = 0;
  FILE *fp = fopen(path, "rb");
  if (!fp) {
    st_msg(why, whylen, "cannot open: %s", strerror(errno));
    return SIDETRACK_EIO;
  }
  size_t cap = 4096, n = 0;
  char *buf = malloc(cap);
  if (!buf) {
    fclose(fp);
    st_msg(why, whylen, "out of memory");
    return SIDETRACK_ENOMEM;
  }
  for (;;) {
    if (n == cap) {
      if (cap > (size_t)MAX_FILE_BYTES) break;
      char *b = realloc(buf, 2 * cap);
      if (!b) {
        free(buf), fclose(fp);
        st_msg(why, whylen, "out of memory");
        return SIDETRACK_ENOMEM;
      }
      buf = b, cap *= 2;
    }
    size_t got = fread(buf + n, 1, cap - n, fp);
    n += got;
    if (got == 0) break;
  }
  int err = ferror(fp) ? errno : 0;
  fclose(fp);
  if (err) {
    free(buf);
    st_msg(why, whylen, "cannot read: %s", strerror(err));
    return SIDETRACK_EIO;
  }
  if (n > (size_t)MAX_FILE_BYTES) {
    free(buf);
    st_msg(why, whylen, "larger than %ld bytes, not a problem file", MAX_FILE_BYTES);
    return SIDETRACK_ESYNTAX;
  }
  *data = buf, *len = n;
  return SIDETRACK_OK;
}

/* "dir/of/from/base" unless base is absolute or from has no directory. */
static char *resolve_base(const char *from, const char *base) {
  const char *slash = strrchr(from, '/');
  size_t dl = base[0] == '/' || !slash ? 0 : (size_t)(slash - from) + 1;
  char *r = malloc(dl + strlen(base) + 1);
  if (!r) return NULL;
  memcpy(r, from, dl);
  strcpy(r + dl, base);
  return r;
}

static void free_entries(frame *f) {
  for (size_t i = 0; i < f->n; i++) free(f->entries[i].section), free(f->entries[i].name), free(f->entries[i].value);
  free(f->entries);
  f->entries = NULL, f->n = f->cap = 0;
}

/* Load one file (and its bases) into ls->pb->p. from/from_line: the
 * [problem] base line that names this file, NULL for the top file. */
static sidetrack_status load_file(load_state *ls, const char *path, const char *from,
                                  int from_line) {
  sidetrack_problem pb = ls->pb;
  char why[1024];
  const char *file = keep(pb, path);
  if (!file) return seterr(pb, SIDETRACK_ENOMEM, path, 0, NULL, "out of memory");
  if (ls->depth > MAX_BASE_DEPTH)
    return seterr(pb, SIDETRACK_ESYNTAX, from, from_line, "problem.base",
                  "base files nested deeper than %d levels", MAX_BASE_DEPTH);
  struct stat sb;
  if (stat(path, &sb) != 0) {
    int e = errno;
    if (from)
      return seterr(pb, SIDETRACK_EIO, from, from_line, "problem.base", "cannot open '%s': %s",
                    path, strerror(e));
    return seterr(pb, SIDETRACK_EIO, path, 0, NULL, "cannot open: %s", strerror(e));
  }
  if (S_ISDIR(sb.st_mode)) {
    if (from)
      return seterr(pb, SIDETRACK_EIO, from, from_line, "problem.base", "'%s' is a directory",
                    path);
    return seterr(pb, SIDETRACK_EIO, path, 0, NULL, "cannot read: is a directory");
  }
  for (int i = 0; i < ls->depth; i++)
    if (ls->dev[i] == sb.st_dev && ls->ino[i] == sb.st_ino) {
      char chain[3000];
      size_t used = 0;
      chain[0] = '\0';
      for (int j = i; j < ls->depth; j++) {
        int w = snprintf(chain + used, sizeof chain - used, "%s -> ", ls->chain[j]);
        if (w < 0 || (size_t)w >= sizeof chain - used) break;
        used += (size_t)w;
      }
      return seterr(pb, SIDETRACK_ESYNTAX, from, from_line, "problem.base",
                    "base file cycle: %s%s", chain, path);
    }
  char *data;
  size_t len;
  sidetrack_status st = read_all(path, &data, &len, why, sizeof why);
  if (st != SIDETRACK_OK) {
    if (from)
      return seterr(pb, st, from, from_line, "problem.base", "'%s': %s", path, why);
    return seterr(pb, st, path, 0, NULL, "%s", why);
  }

  frame f;
  memset(&f, 0, sizeof f);
  f.ls = ls, f.file = file, f.data = data, f.len = len, f.cur = -1, f.st = SIDETRACK_OK;
  f.base = (size_t)-1;
  ls->chain[ls->depth] = file, ls->dev[ls->depth] = sb.st_dev, ls->ino[ls->depth] = sb.st_ino;
  ls->depth++;

  /* 1: parse and check */
  int rc = ini_parse_stream(reader, &f, handler, &f);
  st = f.st;
  if (st == SIDETRACK_OK && rc == -2) st = seterr(pb, SIDETRACK_ENOMEM, file, 0, NULL, "out of memory");
  else if (st == SIDETRACK_OK && rc != 0)
    st = seterr(pb, SIDETRACK_ESYNTAX, file, rc, NULL, "syntax error");
  if (st == SIDETRACK_OK && !f.content)
    st = seterr(pb, SIDETRACK_ESYNTAX, file, 0, NULL, "empty file (no [section] and no key)");

  /* 2: the base file */
  if (st == SIDETRACK_OK && f.base != (size_t)-1) {
    const entry *b = &f.entries[f.base];
    if (b->value[0] == '\0') {
      st = seterr(pb, SIDETRACK_ESYNTAX, file, b->line, "problem.base", "empty file name");
    } else {
      char *bp = resolve_base(file, b->value);
      if (!bp) st = seterr(pb, SIDETRACK_ENOMEM, file, b->line, "problem.base", "out of memory");
      else st = load_file(ls, bp, file, b->line);
      free(bp);
    }
  }

  /* 3: this file's values, in file order */
  for (size_t i = 0; st == SIDETRACK_OK && i < f.n; i++) {
    const entry *e = &f.entries[i];
    char key[2 * MAX_NAME + 2];
    snprintf(key, sizeof key, "%s.%s", e->section, e->name);
    int sec = section_find(&ls->S, e->section, strlen(e->section));
    why[0] = '\0';
    if (sec >= 0 && (size_t)sec < ls->S.nps) {
      st = sidetrack_params_set(&pb->p, key, e->value, why, sizeof why);
      size_t k = key_index(key);
      if (st == SIDETRACK_OK && k < pb->nkeys) pb->origin[k] = (origin_t){file, e->line};
    } else if (sec >= 0) {
      st = extra_sections[(size_t)sec - ls->S.nps].apply(pb, e->name, e->value, why, sizeof why);
    } else {
      st = SIDETRACK_EKEY;
      st_msg(why, sizeof why, "unknown section [%s]", e->section);
    }
    if (st != SIDETRACK_OK) {
      const char *hash = strstr(e->value, " #");
      if (!hash) hash = strstr(e->value, "\t#");
      seterr(pb, st, file, e->line, key, "%s%s", why,
             hash ? " (inline comments start with ';', '#' only at the start of a line)" : "");
    }
  }

  ls->depth--;
  free_entries(&f);
  free(data);
  return st;
}

sidetrack_status sidetrack_problem_load(sidetrack_problem pb, const char *path) {
  if (!pb) return SIDETRACK_EINVAL;
  reset(pb);
  if (!path || !path[0]) return seterr(pb, SIDETRACK_EINVAL, NULL, 0, NULL, "no problem file given");
  pb->path = dupstr(path);
  if (!pb->path) return seterr(pb, SIDETRACK_ENOMEM, path, 0, NULL, "out of memory");

  load_state ls;
  memset(&ls, 0, sizeof ls);
  ls.pb = pb;
  ls.S.nps = param_sections(ls.S.ps, MAX_SECTIONS);
  sidetrack_status st = load_file(&ls, path, NULL, 0);
  if (st == SIDETRACK_OK) {
    /* every parameter section must appear somewhere in the base chain */
    char missing[512] = "";
    size_t nmiss = 0, used = 0;
    int first = -1;
    for (size_t i = 0; i < ls.S.nps; i++) {
      if (ls.seen & (1ull << i)) continue;
      if (first < 0) first = (int)i;
      else {
        int w = snprintf(missing + used, sizeof missing - used, "%s[%.*s]", nmiss > 1 ? ", " : "",
                         (int)ls.S.ps[i].len, ls.S.ps[i].name);
        if (w > 0 && (size_t)w < sizeof missing - used) used += (size_t)w;
      }
      nmiss++;
    }
    if (first >= 0)
      st = seterr(pb, SIDETRACK_EKEY, path, 0, NULL, "missing section [%.*s]%s%s%s",
                  (int)ls.S.ps[first].len, ls.S.ps[first].name, nmiss > 1 ? " (also missing " : "",
                  missing, nmiss > 1 ? ")" : "");
  }
  if (st != SIDETRACK_OK) {
    /* keep the message and the path; the parameters go back to the preset */
    char msg[ERRLEN];
    memcpy(msg, pb->errmsg, ERRLEN);
    char *keep_path = pb->path;
    pb->path = NULL;
    reset(pb);
    pb->path = keep_path;
    memcpy(pb->errmsg, msg, ERRLEN);
    return st;
  }
  pb->errmsg[0] = '\0';
  return SIDETRACK_OK;
}

/* ---------------------------------------------------------------- --set */

sidetrack_status sidetrack_problem_set(sidetrack_problem pb, const char *assignment) {
  if (!pb) return SIDETRACK_EINVAL;
  if (!assignment) return seterr(pb, SIDETRACK_EINVAL, NULL, 0, NULL, "--set: no assignment");
  char where[600];
  snprintf(where, sizeof where, "--set %s", assignment);
  const char *eq = strchr(assignment, '=');
  if (!eq) return seterr(pb, SIDETRACK_ESYNTAX, where, 0, NULL, "expected KEY=VALUE");
  const char *a = assignment, *b = eq;
  while (a < b && is_blank(*a)) a++;
  while (b > a && is_blank(b[-1])) b--;
  if (a == b) return seterr(pb, SIDETRACK_ESYNTAX, where, 0, NULL, "missing KEY before '='");
  char key[2 * MAX_NAME + 2], why[1024], hint[200];
  size_t klen = (size_t)(b - a);
  if (klen >= sizeof key) klen = sizeof key - 1;
  memcpy(key, a, klen);
  key[klen] = '\0';
  size_t k = key_index(key);
  if (k == (size_t)-1) {
    suggest_full_key(key, hint, sizeof hint);
    return seterr(pb, SIDETRACK_EKEY, where, 0, key, "unknown key '%s'%s", key, hint);
  }
  why[0] = '\0';
  sidetrack_status st = sidetrack_params_set(&pb->p, key, eq + 1, why, sizeof why);
  if (st != SIDETRACK_OK) return seterr(pb, st, where, 0, key, "%s", why);
  const char *w = keep(pb, where);
  if (!w) return seterr(pb, SIDETRACK_ENOMEM, where, 0, key, "out of memory");
  if (k < pb->nkeys) pb->origin[k] = (origin_t){w, 0};
  pb->errmsg[0] = '\0';
  return SIDETRACK_OK;
}

/* ------------------------------------------------------------- validation */

/* Is word in msg as a whole word (not part of a longer key or name)? */
static int mentions(const char *msg, const char *word) {
  size_t wl = strlen(word);
  for (const char *p = strstr(msg, word); p; p = strstr(p + 1, word)) {
    char before = p == msg ? ' ' : p[-1], after = p[wl];
#define ST_WORDCHAR(c) \
  ((c) == '.' || (c) == '_' || ((c) >= 'a' && (c) <= 'z') || ((c) >= 'A' && (c) <= 'Z') || \
   ((c) >= '0' && (c) <= '9'))
    if (!ST_WORDCHAR(before) && !ST_WORDCHAR(after)) return 1;
#undef ST_WORDCHAR
  }
  return 0;
}

/* Does the message name key i: in full, or by its bare name ("L1" in
 * "L1+L2+L3") when it shares the section of the key the message is about? */
static int names_key(const char *msg, size_t i, const char *about) {
  const char *key = sidetrack_param_at(i)->key, *dot = strchr(key, '.');
  if (mentions(msg, key)) return 1;
  if (!dot || !about) return 0;
  size_t sl = (size_t)(dot - key);
  return strncmp(about, key, sl + 1) == 0 && mentions(msg, dot + 1);
}

sidetrack_status sidetrack_problem_validate(sidetrack_problem pb) {
  if (!pb) return SIDETRACK_EINVAL;
  char why[1024] = "";
  sidetrack_status st = sidetrack_params_validate(&pb->p, why, sizeof why);
  if (st == SIDETRACK_OK) {
    pb->errmsg[0] = '\0';
    return SIDETRACK_OK;
  }
  /* messages begin with "KEY: "; name where that key was set */
  size_t k = (size_t)-1;
  const char *colon = strstr(why, ": ");
  if (colon && (size_t)(colon - why) < 2 * MAX_NAME) {
    char key[2 * MAX_NAME + 2];
    memcpy(key, why, (size_t)(colon - why));
    key[colon - why] = '\0';
    k = key_index(key);
  }
  origin_t o = k < pb->nkeys ? pb->origin[k] : (origin_t){NULL, 0};
  /* other keys the message names that were changed from the preset, and
   * where: the line to look at when the key the message is about kept its
   * default ("casing.inner_diameter set at x.ini:7") */
  sidetrack_params ref;
  sidetrack_params_preset(&ref, "paper");
  const char *about = k < pb->nkeys ? sidetrack_param_at(k)->key : NULL;
  const char *body = colon ? colon + 2 : why;
  char also[1024] = "";
  size_t used = 0, nk = sidetrack_param_count();
  for (size_t i = 0; i < nk && i < pb->nkeys; i++) {
    if (i == k || !pb->origin[i].file || !names_key(body, i, about)) continue;
    const char *name = sidetrack_param_at(i)->key;
    char now[64], def[64];
    sidetrack_params_format(&pb->p, name, now, sizeof now);
    sidetrack_params_format(&ref, name, def, sizeof def);
    if (strcmp(now, def) == 0) continue;
    int w = pb->origin[i].line > 0
                ? snprintf(also + used, sizeof also - used, "; %s set at %s:%d", name,
                           pb->origin[i].file, pb->origin[i].line)
                : snprintf(also + used, sizeof also - used, "; %s set by %s", name,
                           pb->origin[i].file);
    if (w > 0 && (size_t)w < sizeof also - used) used += (size_t)w;
  }
  if (o.file) return seterr(pb, st, o.file, o.line, NULL, "%s%s", why, also);
  return seterr(pb, st, pb->path, 0, NULL, "%s%s", why, also);
}
