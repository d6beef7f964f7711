#!/usr/bin/env bash
# schema_outputs.sh SIDETRACK PROJECT_ROOT -- the JSON of every command
# (simulate, optimise, verify, pareto, sweep, sensitivity Morris and Sobol',
# uq, calibrate) validates against docs/schema/outputs.schema.json, on small
# runs of the shipped problems at short stage durations. The schema allows
# additional properties, so new fields do not fail this test; a field it
# requires that goes missing or changes type does. A spoiled output must fail
# validation (the validator is not a no-op). Needs python3-jsonschema
# (scripts/install-deps.sh); without it the test is skipped (exit 77).
set -u
BIN=$(realpath "$1") || exit 2
ROOT=$(cd "$2" && pwd) || exit 2
SCHEMA=$ROOT/docs/schema/outputs.schema.json
if ! python3 -c 'import jsonschema' 2>/dev/null; then
  echo "# SKIP: python3 has no jsonschema module (apt-get install python3-jsonschema)"
  exit 77
fi
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 2
. "$ROOT/tests/tap.sh"
P=$ROOT/problems
SHORT=(--set simulation.duration=0.01)

cat >"$TMP/validate.py" <<'PY'
import json, sys
import jsonschema
schema = json.load(open(sys.argv[1]))
s = dict(schema)
s["$ref"] = "#/$defs/" + sys.argv[2]
cls = jsonschema.validators.validator_for(s)
cls.check_schema(s)
errors = sorted(cls(s).iter_errors(json.load(open(sys.argv[3]))), key=lambda e: list(e.path))
for e in errors[:5]:
    print("/".join(map(str, e.path)) or "(top)", ":", e.message[:300])
sys.exit(1 if errors else 0)
PY

# run DESCRIPTION COMMAND JSON COMMAND-LINE... : run, then validate JSON as
# COMMAND's output; exit 0 required (ALLOW_EXIT=1: also exit 1, with its JSON)
run() {
  local desc=$1 cmd=$2 json=$3
  shift 3
  local out why="" rc=0
  out=$("$@" 2>&1 >/dev/null) || rc=$?
  if [ "$rc" -ne 0 ] && ! { [ "$rc" -eq 1 ] && [ "${ALLOW_EXIT:-0}" -eq 1 ]; }; then why="exit $rc: $out"; fi
  if [ -z "$why" ]; then
    if [ ! -s "$json" ]; then why="no $json written"; else why=$(python3 "$TMP/validate.py" "$SCHEMA" "$cmd" "$json" 2>&1); fi
  fi
  verdict "$desc" "$why"
}

run "simulate JSON" simulate sim.json \
  "$BIN" simulate "$P/paper.ini" "${SHORT[@]}" --json sim.json
run "optimise JSON" optimise opt.json \
  "$BIN" optimise "$P/min-overcut.ini" "${SHORT[@]}" --max-evaluations 8 --jobs 1 -q --json opt.json
# an 8-evaluation optimum need not verify (exit 1), but its JSON is written
ALLOW_EXIT=1 run "verify JSON" verify ver.json \
  "$BIN" verify opt.json --json ver.json
run "pareto JSON" pareto front.json \
  "$BIN" pareto "$P/pareto-overcut-vs-clearance.ini" "${SHORT[@]}" --points 3 --max-evaluations 6 --jobs 1 -q --json front.json
run "sweep JSON (grid)" sweep sweep.json \
  "$BIN" sweep "$P/paper.ini" "${SHORT[@]}" --grid "operation.wob=15 kN:45 kN:2" --grid "operation.speed=2:6:2" --jobs 1 -q --json sweep.json
# a failed point (a window mill wider than the casing) has metrics null
printf 'tool.window_mill_diameter\n180 mm\n250 mm\n' >designs.csv
run "sweep JSON (--designs, one failed point)" sweep designs.json \
  "$BIN" sweep "$P/paper.ini" "${SHORT[@]}" --designs designs.csv --jobs 1 -q --json designs.json
run "sensitivity JSON (Morris)" sensitivity morris.json \
  "$BIN" sensitivity "$P/min-overcut.ini" "${SHORT[@]}" --trajectories 2 --jobs 1 -q --json morris.json
run "sensitivity JSON (Sobol')" sensitivity sobol.json \
  "$BIN" sensitivity "$P/min-overcut.ini" "${SHORT[@]}" --method sobol --samples 4 --jobs 1 -q --json sobol.json
run "uq JSON" uq uq.json \
  "$BIN" uq "$P/robust-min-overcut.ini" "${SHORT[@]}" --samples 4 --jobs 1 -q --json uq.json
# the calibration data were made at 0.2 s stages; at 0.01 s the fit is a poor
# one, but it converges and writes every field
run "calibrate JSON" calibrate cal.json \
  "$BIN" calibrate "$P/calibrate-damping.ini" "${SHORT[@]}" --jobs 1 -q --json cal.json

# the validator must reject a spoiled output: a required field removed
python3 -c 'import json; d = json.load(open("sim.json")); del d["metrics"]["overcut_mm"]; json.dump(d, open("bad.json", "w"))' 2>/dev/null
if [ ! -s bad.json ]; then
  verdict "a simulate JSON without metrics.overcut_mm is rejected" "no simulate JSON to spoil"
elif python3 "$TMP/validate.py" "$SCHEMA" simulate bad.json >/dev/null 2>&1; then
  verdict "a simulate JSON without metrics.overcut_mm is rejected" "validated although spoiled"
else
  verdict "a simulate JSON without metrics.overcut_mm is rejected" ""
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
