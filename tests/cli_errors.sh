#!/usr/bin/env bash
# cli_errors.sh SIDETRACK_BINARY PROJECT_ROOT
#
# Bad input to `sidetrack simulate`: for every case the command must exit
# with status 2, print exactly one line "sidetrack: MESSAGE" on stderr that
# names the file, the line and the key where they apply, and leave no output
# file behind (each case asks for --json out.json; neither out.json nor
# out.json.tmp.* may exist afterwards).
# Prints "ok N - ..." / "not ok N - ..." lines and "P passed, F failed";
# exits non-zero if any case failed.
set -u

if [ $# -ne 2 ]; then
  echo "usage: $0 SIDETRACK_BINARY PROJECT_ROOT" >&2
  exit 2
fi
BIN=$1
ROOT=$2
cd "$ROOT" || exit 2
if [ ! -x "$BIN" ]; then
  echo "not ok 1 - $BIN is not an executable"
  echo "0 passed, 1 failed"
  exit 1
fi

TMP=$(mktemp -d "${TMPDIR:-/tmp}/sidetrack_cli_errors.XXXXXX") || exit 2
trap 'rm -rf "$TMP"' EXIT
OUT=$TMP/out.json
PAPER=$ROOT/problems/paper.ini

n=0
passed=0
failed=0

# expect_error DESCRIPTION [NEEDLE]... -- ARG...
# Runs BIN ARG... and checks status 2, one stderr line starting with
# "sidetrack: " and containing every NEEDLE, and no $OUT / $OUT.tmp.*.
expect_error() {
  local desc=$1
  shift
  local -a needles=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do
    needles+=("$1")
    shift
  done
  shift
  rm -f "$OUT" "$OUT".tmp.*
  "$BIN" "$@" >"$TMP/stdout" 2>"$TMP/stderr"
  local rc=$?
  local why=""
  local err
  err=$(cat "$TMP/stderr")
  if [ "$rc" -ne 2 ]; then
    why="exit status $rc, want 2"
  elif [ "$(wc -l <"$TMP/stderr")" -ne 1 ] || [ -n "$(tail -c 1 "$TMP/stderr")" ]; then
    why="stderr is not exactly one line"
  elif [ "${err#sidetrack: }" = "$err" ]; then
    why="stderr does not start with 'sidetrack: '"
  else
    local nd
    for nd in "${needles[@]}"; do
      case "$err" in
        *"$nd"*) ;;
        *) why="stderr does not contain '$nd'"; break ;;
      esac
    done
  fi
  if [ -z "$why" ]; then
    local left
    left=$(ls "$OUT" "$OUT".tmp.* 2>/dev/null)
    if [ -n "$left" ]; then why="output left behind: $left"; fi
  fi
  n=$((n + 1))
  if [ -z "$why" ]; then
    passed=$((passed + 1))
    echo "ok $n - $desc"
  else
    failed=$((failed + 1))
    echo "not ok $n - $desc"
    echo "#   $why"
    echo "#   command: sidetrack $*"
    sed 's/^/#   stderr: /' "$TMP/stderr" | head -n 5
  fi
}

# bad FILE CONTENT: write a problem file into $TMP (printf format, no args)
bad() { printf "$2" >"$TMP/$1"; }
# with_base FILE CONTENT: the same, inheriting the paper case (two lines)
with_base() { printf '[problem]\nbase = %s\n' "$PAPER" >"$TMP/$1"; printf "$2" >>"$TMP/$1"; }

# ---- problem-file errors: "FILE:LINE: KEY: reason"
with_base ukey.ini '[tool]\nL11 = 640 mm\n'
expect_error "unknown key" "$TMP/ukey.ini:4: tool.L11: unknown key 'L11' in [tool]" "did you mean 'L1'" \
  -- simulate "$TMP/ukey.ini" --json "$OUT"

# a transposition is one edit, as for a mistyped option (--jsno)
with_base tkey.ini '[tool]\n3L = 300 mm\n'
expect_error "transposed key" "$TMP/tkey.ini:4: tool.3L: unknown key '3L' in [tool]" "did you mean 'L3'" \
  -- simulate "$TMP/tkey.ini" --json "$OUT"

with_base usec.ini '[tol]\nL1 = 640 mm\n'
expect_error "unknown section" "$TMP/usec.ini:3: unknown section [tol]" \
  -- simulate "$TMP/usec.ini" --json "$OUT"

bad msec.ini '[tool]\n[material]\n[casing]\n[whipstock]\n[operation]\n[contact]\n[bit]\n[stage3]\n[simulation]\n'
expect_error "missing section" "$TMP/msec.ini: missing section [damping]" \
  -- simulate "$TMP/msec.ini" --json "$OUT"

with_base dup.ini '[tool]\nL1 = 640 mm\nL1 = 700 mm\n'
expect_error "duplicate key" "$TMP/dup.ini:5: tool.L1: duplicate key, first set on line 4" \
  -- simulate "$TMP/dup.ini" --json "$OUT"

with_base noeq.ini '[tool]\nL1 640 mm\n'
expect_error "line without '='" "$TMP/noeq.ini:4: tool.L1: missing '='" \
  -- simulate "$TMP/noeq.ini" --json "$OUT"

with_base long.ini "[tool]\nL1 = 0.$(printf '%0250d' 1)\n"
expect_error "over-long line" "$TMP/long.ini:4: tool.L1: line is longer than" \
  -- simulate "$TMP/long.ini" --json "$OUT"

printf '\177ELF\002\001\001\000\000\000junk\n' >"$TMP/junk.ini"
expect_error "binary junk" "$TMP/junk.ini:1: binary data" \
  -- simulate "$TMP/junk.ini" --json "$OUT"

: >"$TMP/empty.ini"
expect_error "empty file" "$TMP/empty.ini: empty file" \
  -- simulate "$TMP/empty.ini" --json "$OUT"

expect_error "nonexistent file" "$TMP/nope.ini: cannot open" \
  -- simulate "$TMP/nope.ini" --json "$OUT"

with_base unit.ini '[tool]\nL1 = 30 kN\n'
expect_error "wrong-dimension unit" "$TMP/unit.ini:4: tool.L1: unit 'kN' measures force, this key takes length" \
  -- simulate "$TMP/unit.ini" --json "$OUT"

with_base uunit.ini '[operation]\nwob = 3 elephants\n'
expect_error "unknown unit" "$TMP/uunit.ini:4: operation.wob: unknown unit 'elephants'" \
  -- simulate "$TMP/uunit.ini" --json "$OUT"

with_base nan.ini '[tool]\nL1 = 640 mm\nL2 = nan\n'
expect_error "NaN value" "$TMP/nan.ini:5: tool.L2: 'nan' is not a finite number" \
  -- simulate "$TMP/nan.ini" --json "$OUT"

with_base inf.ini '[operation]\nwob = inf kN\n'
expect_error "infinite value" "$TMP/inf.ini:4: operation.wob:" "not a finite number" \
  -- simulate "$TMP/inf.ini" --json "$OUT"

with_base neg.ini '[tool]\nouter_diameter = -215.9 mm\n'
expect_error "negative diameter" "$TMP/neg.ini:4: tool.outer_diameter: must be positive" \
  -- simulate "$TMP/neg.ini" --json "$OUT"

with_base zero.ini '[tool]\nL2 = 0 mm\n'
expect_error "zero length" "$TMP/zero.ini:4: tool.L2: must be positive" \
  -- simulate "$TMP/zero.ini" --json "$OUT"

# ---- geometry, found by validation: still names the line
with_base wide.ini '[tool]\nouter_diameter = 250 mm\n'
expect_error "tool wider than casing" \
  "$TMP/wide.ini:4: tool.outer_diameter: tool (250 mm) is not narrower than casing.inner_diameter" \
  -- simulate "$TMP/wide.ini" --json "$OUT"

with_base hollow.ini '[tool]\ninner_diameter = 220 mm\n'
expect_error "inner diameter not below outer" "$TMP/hollow.ini:4: tool.inner_diameter:" "is not smaller than" \
  -- simulate "$TMP/hollow.ini" --json "$OUT"

with_base mill.ini '[tool]\nwindow_mill_diameter = 250 mm\n'
expect_error "mill wider than casing" "$TMP/mill.ini:4: tool.window_mill_diameter: mill (250 mm)" \
  -- simulate "$TMP/mill.ini" --json "$OUT"

with_base tall.ini '[tool]\nL3 = 19.5 m\n'
expect_error "tool longer than 20 m" "$TMP/tall.ini:4: tool.L3:" "20 m model limit" \
  -- simulate "$TMP/tall.ini" --json "$OUT"

bad cyc-a.ini '[problem]\nbase = cyc-b.ini\n'
bad cyc-b.ini '[problem]\nbase = cyc-a.ini\n'
expect_error "base file cycle" "$TMP/cyc-b.ini:2: problem.base: base file cycle" \
  -- simulate "$TMP/cyc-a.ini" --json "$OUT"

# ---- --set: "--set KEY=VALUE: KEY: reason"
expect_error "--set with a wrong unit" "--set tool.L1=3 kN: tool.L1: unit 'kN' measures force" \
  -- simulate problems/paper.ini --set "tool.L1=3 kN" --json "$OUT"

expect_error "--set of an unknown key" "--set operation.wobb=3 kN: operation.wobb: unknown key" \
  "did you mean 'operation.wob'" \
  -- simulate problems/paper.ini --json "$OUT" --set "operation.wobb=3 kN"

expect_error "--set without '='" "--set tool.L1: expected KEY=VALUE" \
  -- simulate problems/paper.ini --set tool.L1 --json "$OUT"

expect_error "--set NaN" "--set operation.wob=nan: operation.wob:" "not a finite number" \
  -- simulate problems/paper.ini --set operation.wob=nan --json "$OUT"

expect_error "--set making the tool wider than the casing" \
  "--set tool.outer_diameter=10 in: tool.outer_diameter: tool (254 mm) is not narrower" \
  -- simulate problems/paper.ini --set "tool.outer_diameter=10 in" --json "$OUT"

# ---- command line
expect_error "unknown option" "--frobnicate" "unknown option" \
  -- simulate problems/paper.ini --frobnicate --json "$OUT"

expect_error "missing argument of --set" "--set" "missing argument" \
  -- simulate problems/paper.ini --json "$OUT" --set

expect_error "missing PROBLEM" "PROBLEM" \
  -- simulate --json "$OUT"

expect_error "unknown command" "simulant" \
  -- simulant problems/paper.ini --json "$OUT"

expect_error "unwritable --json path" "$TMP/no/such/dir/out.json" \
  -- simulate problems/paper.ini --json "$TMP/no/such/dir/out.json"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
