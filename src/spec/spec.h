/*
 * spec.h -- the spec layer's internals (src/spec/): the problem file as a
 * plain description and the grammars it is written in (axes, distributions,
 * metric names, option presets). Not API. Uses only base/.
 */
#ifndef SIDETRACK_SPEC_H
#define SIDETRACK_SPEC_H

#include "base/base.h"

/* The journal digest of parameters p with nkeys keys varied (problem.c):
 * FNV-1a 64 over "KEY=VALUE\n" of every other key of the table, then
 * "design:KEY\n" per varied key; sidetrack_problem_digest() is this with
 * the [design] keys. */
void st_digest_params(const sidetrack_params *p, size_t nkeys, const char *const *keys, char out[17]);

/* The run's --set assignments and problem files with their SHA-256, as
 * one JSON line (problem.c). */
void st_problem_source(const sidetrack_problem pb, char *buf, size_t n);

/* One [uncertain] line: KEY = DIST(ARGS) in the key's unit syntax. */
sidetrack_status st_parse_uncertain(const char *key, const char *value, sidetrack_uncertain_var *u, char *why,
                                    size_t whylen);
/* One [uncertain] option (samples, sampling, seed). */
sidetrack_status st_uq_set_option(sidetrack_uq_options *o, const char *name, const char *value, char *why,
                                  size_t whylen);

/* The statistic part of a metric name ("mean" .. "pNN", metric_name.c):
 * kind 0 mean, 1 std, 2 min, 3 max, 4 percentile (*pct = NN); -1 if none. */
int st_stat_kind(const char *stat, double *pct);

#endif
