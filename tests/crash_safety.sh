#!/usr/bin/env bash
# crash_safety.sh SIDETRACK_BINARY PROJECT_ROOT
#
# The journal survives SIGKILL. A small real problem (min-overcut.ini with
# max_evaluations = 30, 2 s per stage so that an evaluation takes long
# enough for several kills on a fast machine) is optimised once uninterrupted (ref.sqlite,
# ref.json), then again with --journal crash.sqlite --resume --json
# crash.json, started in the background and SIGKILLed after a random delay
# (fixed RANDOM seed, 0.3-2.5 s) over and over. Around every kill:
#   - `sqlite3 crash.sqlite 'PRAGMA integrity_check'` is "ok";
#   - the `sidetrack journal crash.sqlite --csv -` dump taken just before the
#     kill (and the one after the previous kill) is a prefix of the dump
#     after it: rows never disappear, so the row count never decreases and
#     every evaluation id seen before a kill is still there, unchanged.
# After at least 4 kills (at most 6) the run is left to finish; its "best"
# object must equal ref.json's exactly (floats bit for bit), and the journal
# must hold as many distinct evaluations (designs) and rows as ref.sqlite.
# Prints "ok N - ..." / "not ok N - ..." lines, the number of kills survived,
# and "P passed, F failed"; exits non-zero if any check failed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 SIDETRACK_BINARY PROJECT_ROOT" >&2
  exit 2
fi
BIN=$1
ROOT=$(cd "$2" && pwd) || exit 2
cd "$ROOT" || exit 2
case $BIN in /*) ;; *) BIN=$PWD/$BIN ;; esac
for tool in python3 sqlite3; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "not ok 1 - $tool is needed"
    echo "0 passed, 1 failed"
    exit 1
  fi
done
if [ ! -x "$BIN" ]; then
  echo "not ok 1 - $BIN is not an executable"
  echo "0 passed, 1 failed"
  exit 1
fi

TMP=$(mktemp -d "${TMPDIR:-/tmp}/sidetrack_crash_safety.XXXXXX") || exit 2
BGPID=""
cleanup() {
  if [ -n "$BGPID" ]; then kill -KILL "$BGPID" 2>/dev/null; wait "$BGPID" 2>/dev/null; fi
  rm -rf "$TMP"
}
trap cleanup EXIT
cd "$TMP" || exit 2

TAP_WHY_LINES=12
. "$ROOT/tests/tap.sh"

printf '[problem]\nbase = %s/problems/min-overcut.ini\n[simulation]\nduration = 2 s\n[optimiser]\nmax_evaluations = 30\n' "$ROOT" >small.ini

# ---- the uninterrupted reference
t0=$SECONDS
"$BIN" optimise small.ini --journal ref.sqlite --json ref.json --quiet >ref.out 2>ref.err
rc=$?
verdict "uninterrupted run exits 0 ($((SECONDS - t0)) s)" \
  "$([ $rc -eq 0 ] || { echo "exit status $rc"; head -n 5 ref.err; })"

# dump JOURNAL FILE: the journal as CSV into FILE ("" when it does not exist)
dump() {
  if [ -e "$1" ]; then "$BIN" journal "$1" --csv - >"$2" 2>"$2.err" || echo "DUMP FAILED: $(cat "$2.err")" >>"$2"
  else : >"$2"; fi
}
# prefix A B: reason text unless the rows of dump A are a prefix of those of dump B
prefix() {
  python3 - "$1" "$2" <<'EOF'
import sys
a = open(sys.argv[1]).read().splitlines()
b = open(sys.argv[2]).read().splitlines()
if any(l.startswith("DUMP FAILED") for l in a + b):
    print("; ".join(l for l in a + b if l.startswith("DUMP FAILED")))
elif a and b and a[0] != b[0]:
    print("the CSV header changed")
elif len(b) < len(a):
    print("rows went from %d to %d" % (max(len(a) - 1, 0), max(len(b) - 1, 0)))
else:
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            print("row %d changed:\n  before: %s\n  after:  %s" % (i, x[:160], y[:160]))
            break
EOF
}
rowcount() { if [ -s "$1" ]; then echo $(($(wc -l <"$1") - 1)); else echo 0; fi; }

# ---- kill, resume, kill, ...
RANDOM=42
MIN_KILLS=4
MAX_KILLS=6
kills=0
finished=0
attempt=0
: >prev.csv
while [ $kills -lt $MAX_KILLS ] && [ $finished -eq 0 ] && [ $attempt -lt 20 ]; do
  attempt=$((attempt + 1))
  ms=$((300 + RANDOM % 2201))
  delay=$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))
  "$BIN" optimise small.ini --journal crash.sqlite --resume --json crash.json --quiet \
    >"run$attempt.out" 2>"run$attempt.err" &
  BGPID=$!
  sleep "$delay"
  if kill -0 "$BGPID" 2>/dev/null; then
    dump crash.sqlite before.csv
    kill -KILL "$BGPID" 2>/dev/null
  fi
  { wait "$BGPID"; } 2>/dev/null # no "Killed" job notice
  rc=$?
  BGPID=""
  if [ $rc -eq 0 ]; then
    finished=1
    break
  fi
  if [ $rc -ne 137 ]; then
    verdict "run $attempt: killed or finished" "exit status $rc; stderr: $(head -n 3 "run$attempt.err")"
    break
  fi
  kills=$((kills + 1))
  why=""
  if [ -e crash.sqlite ]; then
    integ=$(sqlite3 crash.sqlite 'PRAGMA integrity_check' 2>&1)
    [ "$integ" = ok ] || why="integrity_check: $integ"
  fi
  dump crash.sqlite after.csv
  [ -z "$why" ] && why=$(prefix prev.csv before.csv)
  [ -z "$why" ] && why=$(prefix before.csv after.csv)
  [ -z "$why" ] && why=$(prefix prev.csv after.csv)
  verdict "kill $kills after ${delay} s: integrity ok, rows $(rowcount prev.csv) -> $(rowcount before.csv) (before the kill) -> $(rowcount after.csv), none lost" "$why"
  cp after.csv prev.csv
  : >before.csv
done
verdict "at least $MIN_KILLS kills before the run finished (got $kills)" \
  "$([ $kills -ge $MIN_KILLS ] || echo "the run finished after $kills kills")"

# ---- let it finish
if [ $finished -eq 0 ]; then
  "$BIN" optimise small.ini --journal crash.sqlite --resume --json crash.json --quiet >final.out 2>final.err
  rc=$?
  verdict "the resumed run finishes with exit 0" "$([ $rc -eq 0 ] || { echo "exit status $rc"; head -n 5 final.err; })"
else
  verdict "the resumed run finishes with exit 0" ""
fi
dump crash.sqlite final.csv
verdict "the finished journal keeps every row seen before" "$(prefix prev.csv final.csv)"
integ=$(sqlite3 crash.sqlite 'PRAGMA integrity_check' 2>&1)
verdict "the finished journal passes integrity_check" "$([ "$integ" = ok ] || echo "integrity_check: $integ")"

cmp=$(python3 - ref.json crash.json <<'EOF'
import json, sys
def load(p):
    try:
        with open(p) as f:
            return json.load(f)
    except Exception as e:
        print("%s: %s" % (p, e)); sys.exit(0)
ref, got = load(sys.argv[1]), load(sys.argv[2])
def diff(a, b, path):
    if type(a) != type(b):
        return ["%s: %r vs %r" % (path, a, b)]
    if isinstance(a, dict):
        if list(a) != list(b):
            return ["%s: keys %s vs %s" % (path, list(a), list(b))]
        return [d for k in a for d in diff(a[k], b[k], path + "." + k)]
    if isinstance(a, list):
        if len(a) != len(b):
            return ["%s: %d vs %d items" % (path, len(a), len(b))]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in diff(x, y, "%s[%d]" % (path, i))]
    if isinstance(a, float):
        return [] if a.hex() == b.hex() else ["%s: %r vs %r" % (path, a, b)]
    return [] if a == b else ["%s: %r vs %r" % (path, a, b)]
print("\n".join(diff(ref.get("best"), got.get("best"), "best")))
EOF
)
verdict "crash.json's best (design, metrics, objective, constraints) equals ref.json's exactly" "$cmp"

dump ref.sqlite refj.csv
cnt=$(python3 - ref.json refj.csv final.csv <<'EOF'
import csv, json, sys
keys = list(json.load(open(sys.argv[1]))["best"]["design"])
def count(p):
    rows = list(csv.DictReader(open(p)))
    return len(rows), len({tuple(r[k] for k in keys) for r in rows})
(r1, d1), (r2, d2) = count(sys.argv[2]), count(sys.argv[3])
print("%d %d %d %d" % (r1, d1, r2, d2))
EOF
)
read -r refrows refdist crashrows crashdist <<<"$cnt"
verdict "distinct evaluations: ${crashdist:-?} after the kills, ${refdist:-?} uninterrupted (rows ${crashrows:-?} and ${refrows:-?})" \
  "$([ -n "${refdist:-}" ] && [ "$crashdist" = "$refdist" ] && [ "$crashrows" = "$refrows" ] || echo "counts: $cnt")"

echo "# survived $kills SIGKILLs"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
