/*
 * fuzz_quantity -- libFuzzer target for the value/unit parser (units.c) and
 * the key setter on top of it (params.c).
 *
 * The input, as a NUL-terminated string, is parsed with
 * sidetrack_parse_quantity for every dimension, and set with
 * sidetrack_params_set on every key of the table (a few dozen; each set is a
 * table look-up and one parse).
 *
 * Invariants (a violation traps):
 *  - a successful parse gives a finite SI value; a failed one an error
 *    status and a non-empty message;
 *  - a successful set leaves the key readable: sidetrack_params_get gives a
 *    finite value (or EINVAL for a choice key or "auto"), and the value
 *    written back by sidetrack_params_format sets the same value again
 *    (17 digits read back to the same double);
 *  - a failed set leaves a non-empty message and the parameters unchanged.
 */
#include "fuzz_common.h"

#include "sidetrack.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char *text = fuzz_strndup(data, size);
  char msg[512];

  for (int d = SIDETRACK_DIM_NONE; d <= SIDETRACK_DIM_CHOICE; d++) {
    double si = NAN;
    msg[0] = '\0';
    sidetrack_status st = sidetrack_parse_quantity(text, (sidetrack_dim)d, &si, msg, sizeof msg);
    if (st == SIDETRACK_OK) {
      FUZZ_CHECK(isfinite(si));
    } else {
      FUZZ_CHECK(msg[0] != '\0');
      FUZZ_CHECK(strlen(msg) < sizeof msg);
    }
  }

  sidetrack_params p, q;
  sidetrack_params_preset(&p, "paper");
  for (size_t i = 0; i < sidetrack_param_count(); i++) {
    const char *key = sidetrack_param_at(i)->key;
    sidetrack_params before;
    memcpy(&before, &p, sizeof p);
    msg[0] = '\0';
    sidetrack_status st = sidetrack_params_set(&p, key, text, msg, sizeof msg);
    if (st != SIDETRACK_OK) {
      FUZZ_CHECK(msg[0] != '\0');
      FUZZ_CHECK(memcmp(&before, &p, sizeof p) == 0);
      continue;
    }
    double v = NAN;
    sidetrack_status gs = sidetrack_params_get(&p, key, &v);
    FUZZ_CHECK(gs == SIDETRACK_OK || gs == SIDETRACK_EINVAL);
    if (gs == SIDETRACK_OK) FUZZ_CHECK(isfinite(v));
    char back[64];
    FUZZ_CHECK(sidetrack_params_format(&p, key, back, sizeof back) == SIDETRACK_OK);
    memcpy(&q, &p, sizeof p);
    msg[0] = '\0';
    FUZZ_CHECK(sidetrack_params_set(&q, key, back, msg, sizeof msg) == SIDETRACK_OK);
    char again[64];
    FUZZ_CHECK(sidetrack_params_format(&q, key, again, sizeof again) == SIDETRACK_OK);
    FUZZ_CHECK(strcmp(back, again) == 0);
    if (gs == SIDETRACK_OK) {
      double w = NAN;
      FUZZ_CHECK(sidetrack_params_get(&q, key, &w) == SIDETRACK_OK);
      FUZZ_CHECK(w == v);
    }
  }

  free(text);
  return 0;
}
