#!/usr/bin/env bash
# bench_optimise.sh [NEW_BUILD] [OLD_BUILD] [REPEATS] -- wall times of the
# study workloads of the README, the new build against an old one in the
# same run (interleaved, medians of REPEATS runs; default build, none, 3):
#   1. optimise problems/min-overcut.ini (COBYLA to convergence; --jobs =
#      cores, i.e. the stages of each evaluation on 2 threads here) and the
#      same with --jobs 1 (strictly serial): evaluations, status, optimum;
#   2. --starts 2 --max-evaluations 30 on --jobs 1 and --jobs 2;
#   3. pareto problems/pareto-overcut-vs-clearance.ini --points 8 --jobs 2
#      (one run each: it is the longest);
#   4. a 16 x 16 batch of evaluations (WOB x speed) through the library,
#      bench_batch on 2 threads (OLD_BUILD/bench_batch_old if present: the
#      same program built against the old library, see the README).
# A build directory holds the sidetrack binary (and bench_batch); each build
# runs in the source tree above it (BUILD/..), with that tree's problem
# files, so an old build runs at its own defaults (e.g. rtol 1e-8).
set -euo pipefail
NEW=$(cd "${1:-build}" && pwd)
OLD=${2:+$(cd "$2" && pwd)}
R=${3:-3}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
now() { date +%s.%N; }
median() { python3 -c "import sys, statistics; print(f'{statistics.median(float(x) for x in sys.argv[1:]):.2f}')" "$@"; }
field() { python3 -c "import json, sys; d = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
builds=("$NEW")
[ -n "$OLD" ] && builds+=("$OLD")
label() { [ "$1" = "$NEW" ] && echo new || echo old; }

declare -A T
timed() { # key, build, command... (run in the build's source tree)
  local key=$1 root
  root=$(cd "$2/.." && pwd)
  shift 2
  local t0 t1
  t0=$(now)
  (cd "$root" && "$@" >/dev/null)
  t1=$(now)
  T[$key]="${T[$key]:-} $(python3 -c "print($t1 - $t0)")"
}

for r in $(seq "$R"); do
  for b in "${builds[@]}"; do
    for j in 0 1; do
      jarg=()
      [ $j = 1 ] && jarg=(--jobs 1)
      rm -f "$TMP/oc.sqlite"*
      timed "oc $b $j" "$b" "$b/sidetrack" optimise problems/min-overcut.ini "${jarg[@]}" --journal "$TMP/oc.sqlite" \
        --json "$TMP/oc-$j.json" --quiet
      cp "$TMP/oc-$j.json" "$TMP/oc-$j-$(label "$b").json"
    done
    for j in 1 2; do
      rm -f "$TMP/s.sqlite"*
      timed "st $b $j" "$b" "$b/sidetrack" optimise problems/min-overcut.ini --starts 2 --jobs $j --max-evaluations 30 \
        --journal "$TMP/s.sqlite" --json "$TMP/s$j.json" --quiet
    done
    if [ -x "$b/bench_batch" ]; then timed "batch $b" "$b" "$b/bench_batch" problems/paper.ini 2 16; fi
    if [ -x "$b/bench_batch_old" ]; then timed "batch $b" "$b" "$b/bench_batch_old" problems/paper.ini 2 16; fi
  done
done
for b in "${builds[@]}"; do
  rm -f "$TMP/p.sqlite"*
  timed "pareto $b" "$b" "$b/sidetrack" pareto problems/pareto-overcut-vs-clearance.ini --points 8 --jobs 2 \
    --journal "$TMP/p.sqlite" --json "$TMP/p-$(label "$b").json" --quiet
done

echo "| workload | $(for b in "${builds[@]}"; do printf '%s (%s) | ' "$(label "$b")" "$b"; done)"
echo "|---|$(for b in "${builds[@]}"; do printf -- '---|'; done)"
row() { # label, key prefix
  local line="| $1 |"
  for b in "${builds[@]}"; do
    local key="$2 $b${3:-}"
    # shellcheck disable=SC2086
    if [ -n "${T[$key]:-}" ]; then line="$line $(median ${T[$key]}) s |"; else line="$line - |"; fi
  done
  echo "$line"
}
row "optimise min-overcut.ini (--jobs = cores)" oc " 0"
row "optimise min-overcut.ini --jobs 1" oc " 1"
row "--starts 2 --max-evaluations 30, --jobs 1" st " 1"
row "--starts 2 --max-evaluations 30, --jobs 2" st " 2"
row "pareto 8 points --jobs 2 (one run)" pareto
row "16 x 16 batch of evaluations, 2 threads" batch
for b in "${builds[@]}"; do
  n=$(label "$b")
  echo "$b: min-overcut $(field "$TMP/oc-0-$n.json" "d['evaluations'], d['status'], d['best']['objective']['value']")," \
    "--jobs 1 identical: $(python3 -c "import json; a, b = (json.load(open(f)) for f in ('$TMP/oc-0-$n.json', '$TMP/oc-1-$n.json')); print(a['best'] == b['best'] and a['evaluations'] == b['evaluations'])")," \
    "pareto: $(field "$TMP/p-$n.json" "len(d['front']), d['evaluations']")"
done
