/*
 * cmd_calibrate.c -- `sidetrack calibrate` (placeholder until calibrate.c lands).
 */
#include "cli.h"

int cmd_calibrate(int argc, char **argv) {
  (void)argc, (void)argv;
  return cli_fail(EXIT_USAGE, "calibrate: not built yet");
}
