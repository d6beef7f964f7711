/*
 * metric_name.c -- the metric-name grammar. A metric name is a base metric
 * (sidetrack_metric_name) or BASE.STAT with STAT one of mean, std, min, max
 * or pNN (NN in 1..99): a statistic over a problem's [uncertain] samples
 * (computed in uq.c). The list of metrics a study reports is the
 * problem's (problem.c, sidetrack_problem_metric_*).
 */
#include "spec.h"

#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------- statistics */

int st_stat_kind(const char *stat, double *pct) {
  if (strcmp(stat, "mean") == 0) return 0;
  if (strcmp(stat, "std") == 0) return 1;
  if (strcmp(stat, "min") == 0) return 2;
  if (strcmp(stat, "max") == 0) return 3;
  if (stat[0] == 'p' && stat[1] >= '0' && stat[1] <= '9' &&
      (stat[2] == '\0' || (stat[2] >= '0' && stat[2] <= '9' && stat[3] == '\0'))) {
    int v = atoi(stat + 1);
    if (v >= 1 && v <= 99) {
      *pct = v;
      return 4;
    }
  }
  return -1;
}

sidetrack_status sidetrack_metric_parse(const char *name, int *base, char *msg, size_t msglen) {
  if (!name) return SIDETRACK_EINVAL;
  int bi = sidetrack_metric_index(name);
  if (bi >= 0) {
    if (base) *base = bi;
    return SIDETRACK_OK;
  }
  const char *dot = strrchr(name, '.');
  if (!dot) {
    st_msg(msg, msglen, "unknown metric '%s'", name);
    return SIDETRACK_EKEY;
  }
  char b[SIDETRACK_NAME_MAX];
  size_t bl = (size_t)(dot - name);
  if (bl >= sizeof b) bl = sizeof b - 1;
  memcpy(b, name, bl);
  b[bl] = '\0';
  bi = sidetrack_metric_index(b);
  if (bi < 0) {
    st_msg(msg, msglen, "unknown metric '%s' in the statistic '%s'", b, name);
    return SIDETRACK_EKEY;
  }
  double pct;
  if (st_stat_kind(dot + 1, &pct) < 0) {
    st_msg(msg, msglen,
           "unknown statistic '%s' of %s (mean, std, min, max, or pNN with NN in 1..99, e.g. p90)", dot + 1,
           b);
    return SIDETRACK_EKEY;
  }
  if (base) *base = bi;
  return SIDETRACK_OK;
}
