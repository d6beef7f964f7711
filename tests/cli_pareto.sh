#!/usr/bin/env bash
# cli_pareto.sh SIDETRACK PROJECT_ROOT -- `sidetrack pareto` end to end:
# serial, threaded and MPI (2 ranks) runs give the same front; JSON, CSV and
# plot outputs; verify on a front point; bad input.
set -u
BIN=$1
ROOT=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cd "$ROOT" || exit 2
pass=0 failn=0 n=0
ok() { n=$((n + 1)); pass=$((pass + 1)); echo "ok $n - $1"; }
bad() { n=$((n + 1)); failn=$((failn + 1)); echo "not ok $n - $1"; }
check() { if eval "$2"; then ok "$1"; else bad "$1"; fi; }

P=problems/pareto-overcut-vs-clearance.ini
ARGS=(--points 4 --max-evaluations 8 --quiet)
"$BIN" pareto "$P" "${ARGS[@]}" --jobs 1 --journal "$TMP/s.sqlite" --json "$TMP/s.json" \
  --csv "$TMP/s.csv" --plot "$TMP/front" >"$TMP/s.out" 2>"$TMP/s.err"
check "serial run exits 0" "[ $? -eq 0 ]"
check "the summary's front table gives each point's design (the keys as columns, values in mm)" "python3 - '$TMP/s.out' '$TMP/s.json' <<'PY'
import json, sys
out = open(sys.argv[1]).read().splitlines()
d = json.load(open(sys.argv[2]))
keys = list(d['front'][0]['design'])
head = [l for l in out if l.strip().startswith('point ')][0]
assert all(k in head for k in keys), (head, keys)
rows = [l.split() for l in out if l.strip() and l.split()[0].isdigit()]
assert len(rows) == len(d['front']), rows
for r, pt in zip(rows, d['front']):
    k = keys[0]
    assert 'mm' in r and abs(float(r[3]) - pt['design'][k] * 1e3) <= 1e-3 * abs(pt['design'][k] * 1e3), (r, pt['design'])
PY"
"$BIN" pareto "$P" "${ARGS[@]}" --jobs 2 --journal "$TMP/t.sqlite" --json "$TMP/t.json" >/dev/null 2>&1
check "threaded run exits 0" "[ $? -eq 0 ]"

front_equal() {
  python3 - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
sys.exit(0 if a["front"] == b["front"] and a["objectives"] == b["objectives"] else 1)
PY
}
check "JSON shape" "python3 -c '
import json,sys; d=json.load(open(\"$TMP/s.json\"))
assert d[\"objectives\"]==[\"overcut_mm\",\"clearance_mm\"] and d[\"senses\"]==[\"min\",\"max\"]
assert d[\"method\"]==\"epsilon\" and d[\"evaluations\"]>0 and len(d[\"front\"])>=2
f=[p[\"metrics\"][\"overcut_mm\"] for p in d[\"front\"]]; assert f==sorted(f)
c=[p[\"metrics\"][\"clearance_mm\"] for p in d[\"front\"]]
assert all(c[i]<c[i+1] for i in range(len(c)-1))   # non-dominated: more overcut buys clearance
assert all(set(p[\"design\"])=={\"tool.L2\",\"tool.L3\",\"tool.outer_diameter\"} for p in d[\"front\"])
'"
check "threaded front equals serial" "front_equal '$TMP/s.json' '$TMP/t.json'"
check "plot PNG and SVG written" "head -c 8 '$TMP/front.png' | od -An -tx1 | grep -q '89 50 4e 47' && grep -q '<svg' '$TMP/front.svg'"
check "CSV has a header and one row per front point" "[ \$((\$(wc -l <'$TMP/s.csv') - 1)) -eq \$(python3 -c 'import json;print(len(json.load(open(\"$TMP/s.json\"))[\"front\"]))') ]"

if command -v mpirun >/dev/null 2>&1; then
  # OpenMPI's own allocations (and its dlopen'ed plugins, which LSan cannot
  # name) are never freed: leak checking is left to the serial runs above,
  # which go through the same sidetrack code
  ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" \
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 \
    mpirun -n 2 "$BIN" pareto "$P" "${ARGS[@]}" --jobs 1 --journal "$TMP/m.sqlite" \
    --json "$TMP/m.json" >"$TMP/m.out" 2>"$TMP/m.err"
  check "mpirun -n 2 exits 0" "[ $? -eq 0 ]"
  check "MPI front equals serial" "front_equal '$TMP/s.json' '$TMP/m.json'"
  check "rank journals merged into one" "[ ! -e '$TMP/m.sqlite.rank1' ] && [ \"\$('$BIN' journal '$TMP/m.sqlite' --csv - | wc -l)\" = \"\$('$BIN' journal '$TMP/s.sqlite' --csv - | wc -l)\" ]"
else
  bad "mpirun not installed"
fi

# verify one front point (the first) re-simulates it
"$BIN" verify "$TMP/s.json" --point 0 --json "$TMP/v.json" >/dev/null 2>&1
rc=$?
check "verify --point 0 runs (exit 0 or 1)" "[ $rc -eq 0 ] || [ $rc -eq 1 ]"
check "verify JSON has same-settings checks that pass" "python3 -c '
import json; d=json.load(open(\"$TMP/v.json\"))
s=[c for c in d[\"checks\"] if c[\"check\"]==\"same-settings\"]; assert s and all(c[\"pass\"] for c in s)'"
"$BIN" verify "$TMP/s.json" --point 99 >/dev/null 2>"$TMP/v.err"
check "verify --point out of range exits 2" "[ $? -eq 2 ] && grep -q 'front has' '$TMP/v.err'"

# bad input
"$BIN" pareto problems/min-overcut.ini --points 3 --journal "$TMP/x.sqlite" --json "$TMP/x.json" 2>"$TMP/e.err" >/dev/null
check "single-objective problem refused with exit 2" "[ $? -eq 2 ] && [ \$(wc -l <'$TMP/e.err') -eq 1 ] && [ ! -e '$TMP/x.json' ]"
"$BIN" pareto "$P" --points 1 2>"$TMP/e.err" >/dev/null
check "--points 1 refused" "[ $? -eq 2 ]"
"$BIN" pareto "$P" --method pareto 2>"$TMP/e.err" >/dev/null
check "unknown method refused" "[ $? -eq 2 ] && grep -q 'epsilon or weighted' '$TMP/e.err'"

echo "$pass passed, $failn failed"
[ "$failn" -eq 0 ]
