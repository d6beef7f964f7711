#!/usr/bin/env bash
# mutate.sh [LIST] [-k PATTERN] -- mutation check of the test suite.
#
# Applies each mutation of LIST (default tests/mutations.txt; format in its
# header) to a scratch copy of the tree (the committed files, git ls-files;
# the working tree is never touched), rebuilds, and runs a fast subset of
# the suite, stopping at the first failing test. A mutation that no test
# kills is a SURVIVOR; a mutation whose code fragment no longer matches (or
# matches more than once) is an ERROR, never a pass. Exit 0 only when every
# mutation was applied and killed.
#   -k PATTERN   only the mutations whose "FILE: description" contains PATTERN
#   MUTATE_JOBS  build parallelism (default 2)
#   MUTATE_KEEP=1  keep the scratch tree (its path is printed)
#   MUTATE_ALL=1   run every test of the subset on each mutation and list
#                  all the tests that kill it (slower; shows which tests
#                  see which wrong line)
# Takes about 15-25 min for the whole list on 2 cores.
set -u
ROOT=$(cd "$(dirname "$0")/.." && pwd)
LIST=$ROOT/tests/mutations.txt
FILTER=""
while [ $# -gt 0 ]; do
  case $1 in
    -k) FILTER=$2; shift 2 ;;
    -h | --help) sed -n '2,16p' "$0"; exit 0 ;;
    *) LIST=$(cd "$(dirname "$1")" && pwd)/$(basename "$1"); shift ;;
  esac
done
JOBS=${MUTATE_JOBS:-2}
[ -r "$LIST" ] || { echo "mutate.sh: $LIST: cannot read" >&2; exit 2; }

# fast subset, cheapest first (cli_documented only matters for the journal)
TESTS=(test_milling test_physics test_baseline)
TARGETS=(sidetrack "${TESTS[@]}")
CLI_TESTS=(cli_documented)

SCRATCH=$(mktemp -d /tmp/sidetrack-mutate.XXXXXX)
[ "${MUTATE_KEEP:-0}" = 1 ] || trap 'rm -rf "$SCRATCH"' EXIT
TREE=$SCRATCH/tree
mkdir -p "$TREE"
(cd "$ROOT" && git ls-files -z | xargs -0 tar -cf - --) | tar -xf - -C "$TREE" || exit 2
echo "# scratch tree $TREE"

build() { cmake --build "$TREE/build" -j"$JOBS" --target "${TARGETS[@]}" >"$SCRATCH/build.log" 2>&1; }

# run the subset; prints the first failing test and returns 1, or returns 0
run_suite() {
  local t killers=""
  for t in "${TESTS[@]}"; do
    if ! (cd "$TREE" && timeout 300 "build/tests/$t" >"$SCRATCH/$t.log" 2>&1); then
      killers="$killers${killers:+,}$t"
      [ "${MUTATE_ALL:-0}" = 1 ] || break
    fi
  done
  if [ -z "$killers" ] || [ "${MUTATE_ALL:-0}" = 1 ]; then
    for t in "${CLI_TESTS[@]}"; do
      if ! (cd "$TREE" && timeout 300 bash "tests/$t.sh" "$TREE/build/sidetrack" "$TREE" >"$SCRATCH/$t.log" 2>&1); then
        killers="$killers${killers:+,}$t"
      fi
    done
  fi
  [ -z "$killers" ] && return 0
  echo "$killers"
  return 1
}

cmake -S "$TREE" -B "$TREE/build" -DCMAKE_BUILD_TYPE=Release >"$SCRATCH/cmake.log" 2>&1 || {
  cat "$SCRATCH/cmake.log"
  exit 2
}
if ! build; then
  tail -n 30 "$SCRATCH/build.log"
  echo "mutate.sh: the unmutated tree does not build" >&2
  exit 2
fi
if failed=$(run_suite); then
  echo "# unmutated tree: the fast suite passes"
else
  echo "mutate.sh: the unmutated tree fails $failed; fix that first" >&2
  tail -n 20 "$SCRATCH/${failed%%,*}.log" >&2
  exit 2
fi

# apply.py FILE PATTERN REPLACEMENT: exit 0 applied, 3 no match, 4 ambiguous
cat >"$SCRATCH/apply.py" <<'PY'
import re, sys
path, pat, rep = sys.argv[1:4]
src = open(path).read()
# whitespace in the fragment matches any run of whitespace, so a
# re-formatted line still matches
rx = re.compile(r"\s+".join(re.escape(tok) for tok in pat.split()))
hits = list(rx.finditer(src))
if len(hits) != 1:
    sys.exit(3 if not hits else 4)
m = hits[0]
open(path, "w").write(src[:m.start()] + rep + src[m.end():])
PY

total=0 killed=0 survived=0 errors=0
declare -a SURVIVORS ERRORS
mutate() { # FILE DESC PATTERN REPLACEMENT
  local file=$1 desc=$2 pat=$3 rep=$4
  [ -n "$FILTER" ] && [[ "$file: $desc" != *"$FILTER"* ]] && return
  total=$((total + 1))
  local f=$TREE/$file
  if [ ! -f "$f" ]; then
    errors=$((errors + 1)); ERRORS+=("$file: $desc: no such file")
    echo "ERROR    $file: $desc: no such file"
    return
  fi
  cp -p "$f" "$SCRATCH/orig"
  python3 "$SCRATCH/apply.py" "$f" "$pat" "$rep"
  local rc=$?
  if [ $rc -ne 0 ]; then
    local why="pattern not found"
    [ $rc -eq 4 ] && why="pattern matches more than once"
    errors=$((errors + 1)); ERRORS+=("$file: $desc: $why: $pat")
    echo "ERROR    $file: $desc: $why"
    return
  fi
  local t0=$SECONDS verdict
  if ! build; then
    verdict="killed   (does not compile)"
    killed=$((killed + 1))
  elif failed=$(run_suite); then
    verdict="SURVIVED"
    survived=$((survived + 1)); SURVIVORS+=("$file: $desc")
  else
    verdict="killed   by $failed"
    killed=$((killed + 1))
  fi
  printf '%-50s %4ds  %s: %s\n' "$verdict" $((SECONDS - t0)) "$file" "$desc"
  cp -p "$SCRATCH/orig" "$f"
  touch "$f" # rebuild the original next time
}

file="" desc="" pat="" have_pat=0
while IFS= read -r line || [ -n "$line" ]; do
  case $line in
    "@ "*)
      file=${line#@ }
      desc=${file#*: }
      file=${file%%: *}
      have_pat=0
      ;;
    "- "*)
      pat=${line#- }
      have_pat=1
      ;;
    "+ "* | "+")
      if [ -z "$file" ] || [ $have_pat -eq 0 ]; then
        echo "mutate.sh: $LIST: '+' line without '@' and '-' lines: $line" >&2
        exit 2
      fi
      rep=${line#+}
      rep=${rep# }
      mutate "$file" "$desc" "$pat" "$rep"
      have_pat=0
      ;;
  esac
done <"$LIST"
# leave the scratch tree as the unmutated build
build || true

echo
echo "mutations: $total, killed: $killed, survived: $survived, errors: $errors"
for s in "${SURVIVORS[@]+"${SURVIVORS[@]}"}"; do echo "  survivor: $s"; done
for e in "${ERRORS[@]+"${ERRORS[@]}"}"; do echo "  error: $e"; done
[ "$survived" -eq 0 ] && [ "$errors" -eq 0 ] && [ "$total" -gt 0 ]
