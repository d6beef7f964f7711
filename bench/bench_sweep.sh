#!/usr/bin/env bash
# bench_sweep.sh SIDETRACK [REPEATS] -- wall time and evaluations/s of the
# 16 x 16 map (problems/map-wob-speed.ini, 256 full evaluations): serial
# (--jobs 1), --jobs 2 and mpirun -n 2 (--jobs 1 per rank), each REPEATS
# times (default 3) with a fresh journal, interleaved; prints every run and
# the medians. Run it from the project root.
set -u
BIN=$1
REP=${2:-3}
P=problems/map-wob-speed.ini
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
run() { # NAME ARGS...
  local name=$1; shift
  rm -f "$TMP"/j.sqlite*
  local t0 t1
  t0=$(date +%s.%N)
  "$@" --journal "$TMP/j.sqlite" --json "$TMP/$name.json" --quiet >/dev/null 2>"$TMP/err" || { cat "$TMP/err"; return 1; }
  t1=$(date +%s.%N)
  echo "$name $(echo "$t1 - $t0" | bc)" >>"$TMP/times"
  echo "$name $(echo "$t1 - $t0" | bc) s"
}
for r in $(seq "$REP"); do
  run serial "$BIN" sweep "$P" --jobs 1
  run jobs2 "$BIN" sweep "$P" --jobs 2
  run mpi2 mpirun -n 2 "$BIN" sweep "$P" --jobs 1
done
python3 - "$TMP/times" <<'PY'
import sys, statistics
t = {}
for line in open(sys.argv[1]):
    k, v = line.split(); t.setdefault(k, []).append(float(v))
print("%-8s %8s %10s %s" % ("config", "median s", "eval/s", "runs"))
for k in ("serial", "jobs2", "mpi2"):
    if k in t:
        m = statistics.median(t[k])
        print("%-8s %8.1f %10.2f %s" % (k, m, 256 / m, " ".join("%.1f" % x for x in t[k])))
PY
cmp -s <(jq -S 'del(.journal)' "$TMP/serial.json") <(jq -S 'del(.journal)' "$TMP/mpi2.json") && echo "mpi2 JSON equals serial" || echo "mpi2 JSON DIFFERS from serial"
cmp -s <(jq -S 'del(.journal)' "$TMP/serial.json") <(jq -S 'del(.journal)' "$TMP/jobs2.json") && echo "jobs2 JSON equals serial" || echo "jobs2 JSON DIFFERS from serial"
