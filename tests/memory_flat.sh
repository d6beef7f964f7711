#!/usr/bin/env bash
# memory_flat.sh SIDETRACK PROJECT_ROOT -- a long optimisation does not grow
# per evaluation: peak RSS after 500 evaluations is within 2 MiB of the peak
# after 50 (simulation shortened to 10 ms per stage so the test is quick;
# the code paths per evaluation are the same).
set -u
BIN=$1
cd "$2" || exit 2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
peak() { # peak RSS in KiB of one optimise run with N evaluations
  python3 - "$BIN" "$1" "$TMP/j$1.sqlite" <<'PY'
import resource, subprocess, sys
b, n, j = sys.argv[1:4]
r = subprocess.run([b, "optimise", "problems/min-overcut.ini", "--set", "simulation.duration=0.01",
                    "--algorithm", "isres", "--max-evaluations", n, "--journal", j, "--quiet"],
                   stdout=subprocess.DEVNULL)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss if r.returncode == 0 else -1)
PY
}
a=$(peak 50)
b=$(peak 500)
echo "peak RSS: 50 evaluations $a KiB, 500 evaluations $b KiB"
if [ "$a" -gt 0 ] && [ "$b" -gt 0 ] && [ $((b - a)) -le 2048 ]; then
  echo "ok 1 - memory flat over 450 more evaluations (+$((b - a)) KiB)"
  echo "1 passed, 0 failed"
else
  echo "not ok 1 - memory grew or a run failed ($a -> $b KiB)"
  echo "0 passed, 1 failed"
  exit 1
fi
