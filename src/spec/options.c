/*
 * options.c -- the optimiser and uq options of a problem: the "default"
 * preset and the one validation function of each. Problem files
 * ([optimiser], [uncertain]) and the CLI both go through
 * sidetrack_optimiser_options_validate(), so their messages are the same
 * "optimiser.KEY: reason".
 */
#include "spec.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *const algorithms[] = {"cobyla", "neldermead", "sbplx", "bobyqa", "direct",
                                         "crs2",   "isres",      "mlsl",  NULL};
static const char *const local_algorithms[] = {"cobyla", "bobyqa", "neldermead", "sbplx", NULL};

#define MAX_STARTS 1024

sidetrack_status sidetrack_optimiser_options_preset(sidetrack_optimiser_options *o, const char *name) {
  if (!o) return SIDETRACK_EINVAL;
  if (name && strcmp(name, "default") != 0) return SIDETRACK_EINVAL;
  memset(o, 0, sizeof *o);
  snprintf(o->algorithm, sizeof o->algorithm, "cobyla");
  snprintf(o->local_algorithm, sizeof o->local_algorithm, "bobyqa");
  o->max_evaluations = 200;
  o->xtol_rel = 1e-4;
  o->ftol_rel = 1e-8;
  o->max_time = 0.0;
  o->initial_step = 0.1;
  o->seed = 1;
  o->starts = 1;
  o->max_consecutive_failures = 20;
  return SIDETRACK_OK;
}

/* Is the NUL-terminated word of a char[n] field one of list[]? */
static int one_of(const char *word, size_t n, const char *const *list) {
  if (!memchr(word, '\0', n)) return 0;
  for (size_t i = 0; list[i]; i++)
    if (strcmp(word, list[i]) == 0) return 1;
  return 0;
}

static void join(const char *const *list, char *buf, size_t n) {
  size_t used = 0;
  buf[0] = '\0';
  for (size_t i = 0; list[i]; i++) {
    int w = snprintf(buf + used, n - used, "%s%s", i ? ", " : "", list[i]);
    if (w < 0 || (size_t)w >= n - used) break;
    used += (size_t)w;
  }
}

static sidetrack_status bad_word(char *msg, size_t msglen, const char *key, const char *word, size_t n,
                                 const char *const *list) {
  char all[160];
  join(list, all, sizeof all);
  if (!memchr(word, '\0', n))
    st_msg(msg, msglen, "optimiser.%s: not one of %s", key, all);
  else
    st_msg(msg, msglen, "optimiser.%s: '%s' is not one of %s", key, word, all);
  return SIDETRACK_EINVAL;
}

static sidetrack_status bad_tol(char *msg, size_t msglen, const char *key, double v) {
  if (!isfinite(v)) {
    st_msg(msg, msglen, "optimiser.%s: not a finite number", key);
    return SIDETRACK_ENONFINITE;
  }
  st_msg(msg, msglen, "optimiser.%s: must not be negative, got %g", key, v);
  return SIDETRACK_EINVAL;
}

sidetrack_status sidetrack_optimiser_options_validate(const sidetrack_optimiser_options *o, char *msg,
                                                      size_t msglen) {
  if (!o) return SIDETRACK_EINVAL;
  if (!one_of(o->algorithm, sizeof o->algorithm, algorithms))
    return bad_word(msg, msglen, "algorithm", o->algorithm, sizeof o->algorithm, algorithms);
  if (!one_of(o->local_algorithm, sizeof o->local_algorithm, local_algorithms))
    return bad_word(msg, msglen, "local_algorithm", o->local_algorithm, sizeof o->local_algorithm,
                    local_algorithms);
  if (o->max_evaluations < 1) {
    st_msg(msg, msglen, "optimiser.max_evaluations: must be at least 1, got %ld", o->max_evaluations);
    return SIDETRACK_EINVAL;
  }
  if (!(isfinite(o->xtol_rel) && o->xtol_rel >= 0)) return bad_tol(msg, msglen, "xtol_rel", o->xtol_rel);
  if (!(isfinite(o->ftol_rel) && o->ftol_rel >= 0)) return bad_tol(msg, msglen, "ftol_rel", o->ftol_rel);
  if (!(isfinite(o->max_time) && o->max_time >= 0)) {
    if (!isfinite(o->max_time)) return bad_tol(msg, msglen, "max_time", o->max_time);
    st_msg(msg, msglen, "optimiser.max_time: must not be negative, got %g s (0 = no limit)", o->max_time);
    return SIDETRACK_EINVAL;
  }
  if (!isfinite(o->initial_step)) return bad_tol(msg, msglen, "initial_step", o->initial_step);
  if (!(o->initial_step > 0 && o->initial_step <= 1)) {
    st_msg(msg, msglen,
           "optimiser.initial_step: must be in (0, 1] (a fraction of each variable's range), got %g",
           o->initial_step);
    return SIDETRACK_EINVAL;
  }
  if (o->starts < 1 || o->starts > MAX_STARTS) {
    st_msg(msg, msglen, "optimiser.starts: must be in 1..%d, got %d", MAX_STARTS, o->starts);
    return SIDETRACK_EINVAL;
  }
  if (o->max_consecutive_failures < 1) {
    st_msg(msg, msglen, "optimiser.max_consecutive_failures: must be at least 1, got %d",
           o->max_consecutive_failures);
    return SIDETRACK_EINVAL;
  }
  return SIDETRACK_OK;
}

/* ---------------------------------------------------------- uq options */

#define UQ_MAX_SAMPLES 100000L

/* The one table of sampling names. */
static const st_name samplings[] = {{"sobol", SIDETRACK_SAMPLING_SOBOL},
                                    {"lhs", SIDETRACK_SAMPLING_LHS},
                                    {"random", SIDETRACK_SAMPLING_RANDOM}};
#define NSAMPLINGS (sizeof samplings / sizeof samplings[0])

const char *sidetrack_sampling_name(sidetrack_sampling s) {
  return st_name_of(samplings, NSAMPLINGS, (int)s);
}

sidetrack_status sidetrack_sampling_parse(const char *name, sidetrack_sampling *out) {
  int v = 0;
  if (!out || st_value_of(samplings, NSAMPLINGS, name, &v) != 0) return SIDETRACK_EINVAL;
  *out = (sidetrack_sampling)v;
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_uq_options_preset(sidetrack_uq_options *o, const char *name) {
  if (!o || !name || strcmp(name, "default") != 0) return SIDETRACK_EINVAL;
  o->samples = 32;
  o->sampling = SIDETRACK_SAMPLING_SOBOL;
  o->seed = 1;
  return SIDETRACK_OK;
}

sidetrack_status sidetrack_uq_options_validate(const sidetrack_uq_options *o, char *msg, size_t msglen) {
  if (!o) return SIDETRACK_EINVAL;
  if (o->samples < 2 || o->samples > UQ_MAX_SAMPLES) {
    st_msg(msg, msglen, "samples: %ld is not in 2..%ld", o->samples, UQ_MAX_SAMPLES);
    return SIDETRACK_EINVAL;
  }
  if (o->sampling != SIDETRACK_SAMPLING_SOBOL && o->sampling != SIDETRACK_SAMPLING_LHS &&
      o->sampling != SIDETRACK_SAMPLING_RANDOM) {
    st_msg(msg, msglen, "sampling: not sobol, lhs or random");
    return SIDETRACK_EINVAL;
  }
  return SIDETRACK_OK;
}

sidetrack_status st_uq_set_option(sidetrack_uq_options *o, const char *name, const char *value, char *why,
                                  size_t whylen) {
  char v[128];
  st_trim(value, strlen(value), v, sizeof v);
  unsigned long n = 0;
  if (strcmp(name, "samples") == 0) {
    if (sidetrack_parse_integer(v, 0, NULL, &n) != SIDETRACK_OK || n < 2 ||
        n > (unsigned long)UQ_MAX_SAMPLES) {
      st_msg(why, whylen, "'%s' is not a whole number in 2..%ld", v, UQ_MAX_SAMPLES);
      return SIDETRACK_EINVAL;
    }
    o->samples = (long)n;
  } else if (strcmp(name, "sampling") == 0) {
    if (sidetrack_sampling_parse(v, &o->sampling) != SIDETRACK_OK) {
      st_msg(why, whylen, "'%s' is not sobol, lhs or random", v);
      return SIDETRACK_EINVAL;
    }
  } else if (strcmp(name, "seed") == 0) {
    if (sidetrack_parse_integer(v, 0, NULL, &n) != SIDETRACK_OK || n < 1 || n > SIDETRACK_SEED_MAX) {
      st_msg(why, whylen, "'%s' is not a whole number in 1..%lu (the generator, MT19937, uses 32 bits)", v,
             SIDETRACK_SEED_MAX);
      return SIDETRACK_EINVAL;
    }
    o->seed = (unsigned long)n;
  } else {
    st_msg(why, whylen, "unknown option");
    return SIDETRACK_EKEY;
  }
  return SIDETRACK_OK;
}
