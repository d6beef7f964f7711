/*
 * cmd_keys.c -- `sidetrack keys`: every problem-file key with its default, SI unit and source.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

int cmd_keys(int argc, char **argv) {
  (void)argc;
  (void)argv;
  for (size_t i = 0; i < sidetrack_param_count(); i++) {
    const sidetrack_param_info *k = sidetrack_param_at(i);
    sidetrack_params p;
    char v[64];
    double x;
    sidetrack_params_preset(&p, "paper");
    if (sidetrack_params_get(&p, k->key, &x) == SIDETRACK_OK)
      snprintf(v, sizeof v, "%.10g", x);
    else
      sidetrack_params_format(&p, k->key, v, sizeof v);
    printf("%-30s %-22s %-12s %s\n", k->key, v, k->choices ? k->choices : k->si_unit, k->help);
  }
  return 0;
}
