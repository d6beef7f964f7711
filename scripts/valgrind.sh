#!/usr/bin/env bash
# valgrind memcheck of one `simulate` and one short `optimise`: no invalid
# access, no definite or indirect leak (errors make the script fail).
set -euo pipefail
BIN=${1:-build-ci/sidetrack}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
VG=(valgrind --quiet --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect
    --show-leak-kinds=definite,indirect)
"${VG[@]}" "$BIN" simulate problems/paper.ini --set simulation.duration=0.02 --json "$TMP/s.json" >/dev/null
"${VG[@]}" "$BIN" optimise problems/min-overcut.ini --set simulation.duration=0.01 --max-evaluations 4 \
  --journal "$TMP/j.sqlite" --json "$TMP/o.json" --quiet >/dev/null
echo "valgrind memcheck: simulate and optimise clean"
