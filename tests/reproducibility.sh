#!/usr/bin/env bash
# reproducibility.sh SIDETRACK_BINARY PROJECT_ROOT
#
# The same problem, seed and build give bit-identical JSON, wall times aside.
# Each JSON is normalised in Python -- keys named "wall_s" dropped at any
# depth, the top-level "journal" path dropped, then dumped with Python's
# shortest round-trip float repr (two doubles print alike only when they
# are the same double) -- and the dumps are byte-compared with cmp:
#   (a) `simulate problems/paper.ini --json -`, twice;
#   (b) `optimise` of a small problem (min-overcut.ini, max_evaluations 12),
#       twice, each with a fresh journal: the whole JSON;
#   (c) `optimise --starts 2 --jobs 1` against `--jobs 2`: the whole JSON;
#   (d) a fresh run (the first of (b)) against one resumed from a journal
#       cut after 5 evaluations (made by a --max-evaluations 5 run, then
#       --resume with the full count). Compared: "problem", "algorithm",
#       "status", "seed", "start" and "best" (design, metrics, objective,
#       constraints, feasible). Not compared: "evaluations" and
#       "failed_evaluations" (they count what the run itself asked for, the
#       journal's answers included; reported, not required), and "journal";
#   (e) `pareto problems/pareto-overcut-vs-clearance.ini --points 3
#       --max-evaluations 12` with --jobs 1 against --jobs 2: the "front"
#       (required), then the rest of the JSON.
# Prints "ok N - ..." / "not ok N - ..." lines and "P passed, F failed";
# exits non-zero if any check failed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 SIDETRACK_BINARY PROJECT_ROOT" >&2
  exit 2
fi
BIN=$1
ROOT=$(cd "$2" && pwd) || exit 2
cd "$ROOT" || exit 2
case $BIN in /*) ;; *) BIN=$PWD/$BIN ;; esac
if [ ! -x "$BIN" ] || ! command -v python3 >/dev/null 2>&1; then
  echo "not ok 1 - needs an executable $BIN and python3"
  echo "0 passed, 1 failed"
  exit 1
fi

TMP=$(mktemp -d "${TMPDIR:-/tmp}/sidetrack_reproducibility.XXXXXX") || exit 2
trap 'rm -rf "$TMP"' EXIT

TAP_WHY_LINES=15
. "$ROOT/tests/tap.sh"
# run NAME ARG...: sidetrack ARG... with stdout/stderr in $TMP/NAME.out/.err;
# prints the reason when the exit status is not 0
run() {
  local name=$1; shift
  local t0=$SECONDS
  "$BIN" "$@" >"$TMP/$name.out" 2>"$TMP/$name.err"
  local rc=$?
  echo "# $name: $((SECONDS - t0)) s" >&2
  if [ $rc -ne 0 ]; then
    echo "sidetrack $*: exit status $rc"
    sed 's/^/stderr: /' "$TMP/$name.err" | head -n 5
  fi
}

cat >"$TMP/norm.py" <<'EOF'
# norm.py IN OUT [KEY...]: normalised JSON of IN into OUT; with KEYs, only those
# top-level keys (in the given order; a missing one becomes null)
import json, sys

def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k != "wall_s"}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v

try:
    with open(sys.argv[1]) as f:
        r = json.load(f)
except Exception as e:
    sys.exit("%s: %s" % (sys.argv[1], e))
r = strip(r)
if isinstance(r, dict):
    r.pop("journal", None)
    if len(sys.argv) > 3:
        r = {k: r.get(k) for k in sys.argv[3:]}
with open(sys.argv[2], "w") as f:
    json.dump(r, f, indent=1)
    f.write("\n")
EOF
# same A B [KEY...]: reason text unless the normalised A and B are byte-identical
same() {
  local a=$1 b=$2; shift 2
  python3 "$TMP/norm.py" "$a" "$a.norm" "$@" 2>&1 || return
  python3 "$TMP/norm.py" "$b" "$b.norm" "$@" 2>&1 || return
  if ! cmp -s "$a.norm" "$b.norm"; then
    echo "normalised JSON differs:"
    diff "$a.norm" "$b.norm" | head -n 12
  fi
}
# field FILE KEY: a top-level value of a JSON file
field() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1])).get(sys.argv[2]))' "$1" "$2" 2>/dev/null; }

SMALL=$TMP/small.ini
printf '[problem]\nbase = %s/problems/min-overcut.ini\n[optimiser]\nmax_evaluations = 12\n' "$ROOT" >"$SMALL"
PARETO=problems/pareto-overcut-vs-clearance.ini

# ---- (a) simulate twice
why=$(run a1 simulate problems/paper.ini --json -)
[ -z "$why" ] && why=$(run a2 simulate problems/paper.ini --json -)
[ -z "$why" ] && why=$(same "$TMP/a1.out" "$TMP/a2.out")
[ -z "$why" ] && ! grep -q '"wall_s"' "$TMP/a1.out" && why="no wall_s in the simulate JSON: is the JSON shape still the documented one?"
verdict "(a) simulate paper.ini --json - twice: bit-identical but for wall_s" "$why"

# ---- (b) optimise twice, fresh journals
why=$(run b1 optimise "$SMALL" --journal "$TMP/b1.sqlite" --json "$TMP/b1.json" --quiet)
[ -z "$why" ] && why=$(run b2 optimise "$SMALL" --journal "$TMP/b2.sqlite" --json "$TMP/b2.json" --quiet)
[ -z "$why" ] && why=$(same "$TMP/b1.json" "$TMP/b2.json")
verdict "(b) optimise (max_evaluations 12) twice with fresh journals: bit-identical JSON" "$why"

# ---- (c) two starts on one thread and on two
why=$(run c1 optimise "$SMALL" --starts 2 --jobs 1 --journal "$TMP/c1.sqlite" --json "$TMP/c1.json" --quiet)
[ -z "$why" ] && why=$(run c2 optimise "$SMALL" --starts 2 --jobs 2 --journal "$TMP/c2.sqlite" --json "$TMP/c2.json" --quiet)
[ -z "$why" ] && why=$(same "$TMP/c1.json" "$TMP/c2.json")
verdict "(c) optimise --starts 2: --jobs 1 and --jobs 2 give bit-identical JSON" "$why"

# ---- (d) fresh against resumed from a cut journal
why=$(run d0 optimise "$SMALL" --max-evaluations 5 --journal "$TMP/d.sqlite" --json "$TMP/d0.json" --quiet)
cut=$("$BIN" journal "$TMP/d.sqlite" --csv - 2>/dev/null | wc -l)
cut=$((cut - 1))
[ -z "$why" ] && [ "$cut" -ne 5 ] && why="the cut journal holds $cut evaluations, want 5"
[ -z "$why" ] && why=$(run d1 optimise "$SMALL" --journal "$TMP/d.sqlite" --resume --json "$TMP/d1.json" --quiet)
[ -z "$why" ] && [ ! -s "$TMP/b1.json" ] && why="no fresh run from (b) to compare with"
[ -z "$why" ] && why=$(same "$TMP/b1.json" "$TMP/d1.json" problem algorithm status seed start best)
verdict "(d) resumed from a journal cut after 5 evaluations: the fresh run's problem, algorithm, status, seed, start and best" "$why"
if [ -s "$TMP/d1.json" ] && [ -s "$TMP/b1.json" ]; then
  echo "# (d) evaluations: fresh $(field "$TMP/b1.json" evaluations), resumed $(field "$TMP/d1.json" evaluations)" \
    "($(sed -n 's/.*(\([0-9]*\) from the journal.*/\1/p' "$TMP/d1.out" "$TMP/d1.err" | head -n 1) from the journal)"
fi

# ---- (e) pareto on one thread and on two
why=$(run e1 pareto "$PARETO" --points 3 --max-evaluations 12 --jobs 1 --journal "$TMP/e1.sqlite" --json "$TMP/e1.json" --quiet)
[ -z "$why" ] && why=$(run e2 pareto "$PARETO" --points 3 --max-evaluations 12 --jobs 2 --journal "$TMP/e2.sqlite" --json "$TMP/e2.json" --quiet)
ewhy=$why
[ -z "$why" ] && why=$(same "$TMP/e1.json" "$TMP/e2.json" front)
[ -z "$why" ] && [ "$(python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1]))["front"]))' "$TMP/e1.json" 2>&1)" = 0 ] &&
  why="the front is empty"
verdict "(e) pareto --points 3 --max-evaluations 12: --jobs 1 and --jobs 2 give the identical front" "$why"
[ -z "$ewhy" ] && ewhy=$(same "$TMP/e1.json" "$TMP/e2.json")
verdict "(e) pareto: --jobs 1 and --jobs 2 give bit-identical JSON (journal path aside)" "$ewhy"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
