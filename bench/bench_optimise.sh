#!/usr/bin/env bash
# bench_optimise.sh [SIDETRACK] -- wall times of the optimisation workloads
# quoted in the README (run on an otherwise idle machine):
#   1. problems/min-overcut.ini with COBYLA to convergence: evaluations, wall
#      time, evaluations per second;
#   2. --starts 2 (30 evaluations each) on 1 and on 2 threads: speed-up;
#   3. problems/pareto-overcut-vs-clearance.ini, 8 points: serial, --jobs 2
#      and mpirun -n 2 (one thread per rank).
set -euo pipefail
BIN=${1:-build/sidetrack}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
now() { date +%s.%N; }
elapsed() { python3 -c "print(f'{$2 - $1:.2f}')"; }

t0=$(now)
"$BIN" optimise problems/min-overcut.ini --journal "$TMP/a.sqlite" --json "$TMP/a.json" --quiet >/dev/null
t1=$(now)
ev=$(python3 -c "import json; print(json.load(open('$TMP/a.json'))['evaluations'])")
st=$(python3 -c "import json; print(json.load(open('$TMP/a.json'))['status'])")
w=$(elapsed "$t0" "$t1")
echo "min-overcut COBYLA: $ev evaluations ($st) in $w s = $(python3 -c "print(f'{$ev / $w:.2f}')") evaluations/s"

for j in 1 2; do
  t0=$(now)
  "$BIN" optimise problems/min-overcut.ini --starts 2 --jobs $j --max-evaluations 30 \
    --journal "$TMP/s$j.sqlite" --json "$TMP/s$j.json" --quiet >/dev/null
  t1=$(now)
  eval "ms$j=$(elapsed "$t0" "$t1")"
done
echo "--starts 2: 1 thread $ms1 s, 2 threads $ms2 s, speed-up $(python3 -c "print(f'{$ms1 / $ms2:.2f}')")x"

P=problems/pareto-overcut-vs-clearance.ini
t0=$(now); "$BIN" pareto $P --points 8 --jobs 1 --journal "$TMP/p1.sqlite" --json "$TMP/p1.json" --quiet >/dev/null; t1=$(now)
p1=$(elapsed "$t0" "$t1")
t0=$(now); "$BIN" pareto $P --points 8 --jobs 2 --journal "$TMP/p2.sqlite" --json "$TMP/p2.json" --quiet >/dev/null; t1=$(now)
p2=$(elapsed "$t0" "$t1")
line="pareto 8 points: serial $p1 s, --jobs 2 $p2 s (speed-up $(python3 -c "print(f'{$p1 / $p2:.2f}')")x)"
if command -v mpirun >/dev/null; then
  t0=$(now)
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 mpirun -n 2 "$BIN" pareto $P --points 8 --jobs 1 \
    --journal "$TMP/pm.sqlite" --json "$TMP/pm.json" --quiet >/dev/null
  t1=$(now)
  pm=$(elapsed "$t0" "$t1")
  line="$line, mpirun -n 2 $pm s (speed-up $(python3 -c "print(f'{$p1 / $pm:.2f}')")x)"
fi
echo "$line"
python3 - "$TMP" <<'PY'
import json, sys
d = sys.argv[1]
a, b = (json.load(open(f"{d}/{n}.json"))["front"] for n in ("p1", "p2"))
print("fronts identical (serial, --jobs 2%s): %s" % (", mpi" if __import__("os").path.exists(f"{d}/pm.json") else "",
      a == b and (not __import__("os").path.exists(f"{d}/pm.json") or a == json.load(open(f"{d}/pm.json"))["front"])))
PY
