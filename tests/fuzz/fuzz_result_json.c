/*
 * fuzz_result_json -- libFuzzer target for the JSON result reader of
 * `sidetrack verify` (st_verify_read in verify.c, on jansson).
 *
 * The first byte picks the point (--point): '-' is -1 (no point given),
 * '0'..'9' are 0..9, any other byte its signed value; the rest of the input
 * is written to a scratch file and read with st_verify_read, which parses
 * the JSON, loads and validates the problem it names (relative to the
 * working directory -- the project root -- or to the scratch directory,
 * which links every file of problems/) and checks the design keys. It never
 * simulates.
 *
 * Invariants (a violation traps):
 *  - an error leaves a non-empty message and an empty st_verify_input;
 *  - success gives a problem, a finite value for every design key (in the
 *    problem's order), finite metrics, and a point that fits the result's
 *    kind (an optimise best only for point <= 0, a front point only for
 *    point >= 0); st_verify_input_free empties it again.
 */
#include "fuzz_common.h"

#include "study/study.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  fuzz_setup("result_json");
  long point = data[0] == '-' ? -1 : data[0] >= '0' && data[0] <= '9' ? data[0] - '0' : (long)(int8_t)data[0];
  fuzz_write(data + 1, size - 1);

  st_verify_input in;
  char msg[1024];
  memset(msg, 'x', sizeof msg);
  sidetrack_status st = st_verify_read(fuzz_file, point, &in, msg, sizeof msg);
  FUZZ_CHECK(memchr(msg, '\0', sizeof msg) != NULL);
  if (fuzz_verbose())
    fprintf(stderr, "st_verify_read(point %ld): %s: %s\n", point, sidetrack_strerror(st),
            st == SIDETRACK_OK ? "ok" : msg);
  if (st != SIDETRACK_OK) {
    FUZZ_CHECK(msg[0] != '\0');
    FUZZ_CHECK(in.pb == NULL && in.design == NULL);
    return 0;
  }
  FUZZ_CHECK(in.pb != NULL && in.design != NULL);
  if (in.front_point)
    FUZZ_CHECK(point >= 0);
  else
    FUZZ_CHECK(point <= 0);
  for (size_t i = 0; i < sidetrack_problem_ndesign(in.pb); i++) FUZZ_CHECK(isfinite(in.design[i]));
  /* the first twelve metrics are required and finite; those appended later
   * (peak_drive_torque_Nm) read as NaN, "not recorded", from a result written
   * before them (spec/result_file.c), never as an infinity */
  for (size_t k = 0; k < sidetrack_metric_count(); k++)
    FUZZ_CHECK(isfinite(in.metrics[k]) || (k >= 12 && isnan(in.metrics[k])));
  st_verify_input_free(&in);
  FUZZ_CHECK(in.pb == NULL && in.design == NULL);
  return 0;
}
