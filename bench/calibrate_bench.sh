#!/usr/bin/env bash
# calibrate_bench.sh SIDETRACK [JOBS] -- the README's calibration benchmark:
# regenerate problems/calibrate-damping.csv (five jobs simulated at
# damping.torsional = 150 N m s/rad, damping.lateral = 7000 N s/m,
# bit.decay = 0.6 s/rad; measurements rounded to 4 significant digits like
# a field report) and time `sidetrack calibrate problems/calibrate-damping.ini`.
set -eu
BIN=$1
JOBS=${2:-2}
cd "$(dirname "$0")/.."
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
TRUTH=(--set damping.torsional=150 --set damping.lateral=7000 --set bit.decay=0.6)
ROWS=("20 kN,2.0" "30 kN,3.14" "40 kN,4.0" "50 kN,2.5" "25 kN,5.0")
i=0
for r in "${ROWS[@]}"; do
  w=${r%%,*} s=${r#*,}
  "$BIN" simulate problems/paper.ini "${TRUTH[@]}" --set "operation.wob=$w" --set "operation.speed=$s" \
    --json "$TMP/$i.json" >/dev/null
  i=$((i + 1))
done
python3 - "$TMP" "${ROWS[@]}" >problems/calibrate-damping.csv <<'PY'
import json, sys
t, rows = sys.argv[1], sys.argv[2:]
metrics = ["overcut_mm", "clearance_mm", "peak_bit_torque_Nm", "stick_slip"]
print("# calibrate-damping.csv -- five jobs SIMULATED at damping.torsional = 150 N m s/rad,")
print("# damping.lateral = 7000 N s/m, bit.decay = 0.6 s/rad (bench/calibrate_bench.sh),")
print("# measurements rounded to 4 significant digits; no sigma: residuals scaled by each")
print("# metric's RMS")
print("operation.wob,operation.speed," + ",".join(metrics))
for i, r in enumerate(rows):
    m = json.load(open("%s/%d.json" % (t, i)))["metrics"]
    print(r.replace(",", ", ") + ", " + ", ".join("%.4g" % m[k] for k in metrics))
PY
/usr/bin/time -f "wall %e s, user %U s" "$BIN" calibrate problems/calibrate-damping.ini --jobs "$JOBS" \
  --journal "$TMP/c.sqlite" --json "$TMP/c.json" --quiet
