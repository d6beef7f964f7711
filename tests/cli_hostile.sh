#!/usr/bin/env bash
# cli_hostile.sh SIDETRACK_BINARY PROJECT_ROOT
#
# Hostile paths, shared journals and resource limits (issue 10), as root and
# always inside this test's own mktemp -d directory (device nodes made with
# mknod, FIFOs with mkfifo; never the system's /dev):
#   - outputs: a character device is written directly and stays a device
#     (the /dev/null and /dev/full cases), a symbolic link is followed (the
#     link stays, its target is replaced), a hard link to an input is refused
#     and the input is unchanged;
#   - signals: SIGINT stops a running evaluation within a second (exit 130),
#     the journal keeps only finished evaluations and passes
#     integrity_check, --resume continues; SIGTERM (143) and SIGHUP (129);
#     two SIGINTs exit at once; SIGXFSZ (RLIMIT_FSIZE) leaves no temporary;
#   - simulation.max_wall_time stops a simulation (exit 1 naming the key);
#   - a second writer on a journal is refused with the holder's PID;
#   - reproducibility: --set overrides and the file hashes are in the result
#     and verify applies them (same-settings checks pass); a changed problem
#     file is refused;
#   - a read-only journal and a new journal in a read-only directory (as
#     user nobody via setpriv) are refused before computing;
#   - a full standard output (a mknod'ed full device) fails simulate, keys,
#     journal and optimise --json - with one clean line, exit 2;
#   - control characters of a path are escaped: one stderr line.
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

TMP=$(mktemp -d "${TMPDIR:-/tmp}/sidetrack_hostile.XXXXXX") || exit 2
trap 'rm -rf "$TMP"' EXIT
chmod 755 "$TMP"
cp problems/*.ini "$TMP/"
cd "$TMP" || exit 2

TAP_WHY_LINES=12
. "$ROOT/tests/tap.sh"

OC=min-overcut.ini
ROOTUSER=0
[ "$(id -u)" -eq 0 ] && ROOTUSER=1
if [ $ROOTUSER -eq 1 ]; then
  mknod null c 1 3 && mknod full c 1 7 || ROOTUSER=0
fi
# one_line FILE: empty when FILE is exactly one line "sidetrack: ..."
one_line() {
  if [ "$(wc -l <"$1")" -ne 1 ] || ! head -n 1 "$1" | grep -q '^sidetrack: '; then
    printf 'stderr is not one "sidetrack: " line:\n%s' "$(head -c 600 "$1")"
  fi
}
tmp_left() { find "$TMP" -name '*.tmp.*' | head -n 3; }
rows() { python3 -c 'import sqlite3, sys
c = sqlite3.connect(sys.argv[1]); print(c.execute("select count(*) from evaluations").fetchone()[0])' "$1"; }
integrity() { python3 -c 'import sqlite3, sys
c = sqlite3.connect(sys.argv[1]); print(c.execute("pragma integrity_check").fetchone()[0])' "$1"; }
now() { date +%s.%N; }

# ---- outputs: devices, links, inputs
if [ $ROOTUSER -eq 1 ]; then
  why=""
  "$BIN" simulate paper.ini --json null >o.out 2>o.err || why="simulate --json NULLDEV exit $?: $(cat o.err)"
  [ -c null ] || why="$why; the null device node is no longer a character device"
  verdict "--json to a character device (made like /dev/null) writes it directly, the node stays" "$why"

  why=""
  "$BIN" simulate paper.ini --json full >o.out 2>o.err
  rc=$?
  [ $rc -eq 2 ] || why="exit $rc, want 2"
  grep -q 'full: cannot write: No space left on device' o.err || why="$why; message: $(cat o.err)"
  [ -c full ] || why="$why; the full device node was replaced"
  [ -z "$(tmp_left)" ] || why="$why; temporaries left: $(tmp_left)"
  verdict "--json to a full device (made like /dev/full): exit 2 'No space left', the node stays" "$why"
else
  verdict "# SKIP device nodes need root (mknod)" ""
fi

why=""
echo old >target.json
ln -s target.json link.json
"$BIN" simulate paper.ini --json link.json >o.out 2>o.err || why="exit $?: $(cat o.err)"
[ -L link.json ] || why="$why; link.json is no longer a symbolic link"
python3 -c 'import json; json.load(open("target.json"))["metrics"]["overcut_mm"]' 2>/dev/null ||
  why="$why; the link's target does not hold the result"
verdict "--json to a symbolic link: the link stays, its target gets the result" "$why"

why=""
cp paper.ini p2.ini
ln p2.ini hard.json
sum=$(cksum <p2.ini)
"$BIN" simulate p2.ini --json hard.json >o.out 2>o.err
rc=$?
[ $rc -eq 2 ] || why="exit $rc, want 2"
grep -q 'hard.json: cannot write: it is the same file as the input p2.ini' o.err || why="$why; message: $(cat o.err)"
[ "$(cksum <p2.ini)" = "$sum" ] || why="$why; the problem file changed"
verdict "--json naming a hard link of the problem file is refused, the input unchanged" "$why"

# ---- signals
why=""
"$BIN" optimise "$OC" --max-evaluations 30 --journal sig.sqlite --json sig.json --quiet \
  --set simulation.duration=10 >s.out 2>s.err &
pid=$!
sleep 3
t0=$(now)
kill -INT $pid
wait $pid
rc=$?
t1=$(now)
dt=$(python3 -c "print(round($t1 - $t0, 3))")
[ $rc -eq 130 ] || why="exit $rc, want 130"
python3 -c "import sys; sys.exit(0 if $dt < 1.5 else 1)" || why="$why; took $dt s after SIGINT (want < 1.5 s)"
[ ! -e sig.json ] || why="$why; an interrupted run wrote its JSON"
[ "$(integrity sig.sqlite)" = ok ] || why="$why; integrity_check: $(integrity sig.sqlite)"
n1=$(rows sig.sqlite)
grep -q interrupted s.err || why="$why; stderr: $(cat s.err)"
"$BIN" journal sig.sqlite --csv - 2>/dev/null | grep -q 'interrupted' && why="$why; an interrupted evaluation was journaled"
verdict "SIGINT during an evaluation: exit 130 in $dt s, $n1 finished evaluations journaled, none cut short" "$why"

why=""
"$BIN" optimise "$OC" --max-evaluations 2 --journal sig.sqlite --json sig.json --resume --quiet \
  --set simulation.duration=10 >s.out 2>s.err || why="resume exit $?: $(cat s.err)"
[ -s sig.json ] || why="$why; no JSON after the resumed run"
verdict "--resume after the interruption completes" "$why"

for sig in TERM HUP; do
  why=""
  # 100 s of stage time: about 4.7 s of computing on an idle machine (the
  # damped transients die out and the steps grow: 20 s took only 1.2 s and
  # sometimes ended before the signal)
  "$BIN" simulate paper.ini --set simulation.duration=100 --json t.json >t.out 2>t.err &
  pid=$!
  sleep 1
  kill -$sig $pid
  wait $pid
  rc=$?
  want=$((128 + $(kill -l $sig)))
  [ $rc -eq $want ] || why="exit $rc, want $want"
  [ -z "$(one_line t.err)" ] || why="$why; $(one_line t.err)"
  grep -q 'interrupted at t = ' t.err || why="$why; message: $(cat t.err)"
  [ ! -e t.json ] && [ -z "$(tmp_left)" ] || why="$why; output or temporary left"
  verdict "SIG$sig stops simulate within a step: exit $want, one line, nothing written" "$why"
done

why=""
"$BIN" optimise "$OC" --max-evaluations 30 --journal two.sqlite --quiet --set simulation.duration=10 \
  >s.out 2>s.err &
pid=$!
sleep 2
t0=$(now)
kill -INT $pid
sleep 0.05 # two signals sent back to back would merge into one
kill -INT $pid 2>/dev/null # (usually gone already)
wait $pid
rc=$?
dt=$(python3 -c "print(round($(now) - $t0, 3))")
[ $rc -eq 130 ] || why="exit $rc, want 130"
python3 -c "import sys; sys.exit(0 if $dt < 1.0 else 1)" || why="$why; took $dt s"
[ "$(integrity two.sqlite)" = ok ] || why="$why; integrity_check failed"
verdict "two SIGINTs: exit 130 at once ($dt s), the journal passes integrity_check" "$why"

# Ctrl-C while the figures are drawn (PLplot cannot be stopped inside one):
# the first stops between figures, a second one at once; either way no
# temporary is left
why=""
"$BIN" simulate paper.ini --plot plots >p.out 2>p.err &
pid=$!
seen=""
for _ in $(seq 1 3000); do
  seen=$(find plots -name '*.tmp.*' 2>/dev/null | head -n 1)
  [ -n "$seen" ] && break
  kill -0 $pid 2>/dev/null || break
  sleep 0.01
done
kill -INT $pid
sleep 0.05
kill -INT $pid 2>/dev/null
wait $pid
rc=$?
[ -n "$seen" ] || why="never saw a temporary figure file"
[ $rc -eq 130 ] || why="$why; exit $rc, want 130"
[ -z "$(tmp_left)" ] || why="$why; temporaries left: $(tmp_left)"
verdict "SIGINT while drawing: exit 130, no temporary figure left" "$why"

why=""
(ulimit -f 64 && exec "$BIN" simulate paper.ini --csv big) >x.out 2>x.err
rc=$?
[ $rc -eq 2 ] || why="exit $rc, want 2"
grep -q 'cannot write: File too large' x.err || why="$why; message: $(cat x.err)"
[ -z "$(tmp_left)" ] || why="$why; temporaries left: $(tmp_left)"
[ -z "$(one_line x.err)" ] || why="$why; $(one_line x.err)"
verdict "RLIMIT_FSIZE (SIGXFSZ): --csv fails with 'File too large', exit 2, no temporary left" "$why"

# ---- limits
why=""
t0=$(now)
# a run of seconds against a 0.05 s budget (the default 0.2 s stages take
# about 44 ms on an idle machine: under the budget)
"$BIN" simulate paper.ini --set simulation.duration=100 --set simulation.max_wall_time=0.05 --json w.json \
  >w.out 2>w.err
rc=$?
dt=$(python3 -c "print(round($(now) - $t0, 3))")
[ $rc -eq 1 ] || why="exit $rc, want 1"
grep -q 'wall-clock budget simulation.max_wall_time = 0.05 s exhausted' w.err || why="$why; message: $(cat w.err)"
[ ! -e w.json ] || why="$why; JSON written"
# issue 20: every stage thread stops at the deadline (test_budget holds the
# library to 0.5 s past it); here process start and loading come on top,
# 0.1 s idle, up to 0.6 s with two suites at once: 2 s, where a stage
# thread ignoring the budget runs for 8 s or more
python3 -c "import sys; sys.exit(0 if $dt < 2.0 else 1)" || why="$why; took $dt s (want < 2 s)"
verdict "simulation.max_wall_time = 0.05 s: exit 1 after $dt s (< 2 s) naming the key" "$why"

# SIGINT to a single long simulation (its stages on every core) stops it
why=""
"$BIN" simulate paper.ini --set simulation.duration=100 --json wi.json >wi.out 2>wi.err &
pid=$!
# the signal once the stages run (a stage thread exists; on one core, 1 s)
for _ in $(seq 1 100); do
  [ "$(ls /proc/$pid/task 2>/dev/null | wc -l)" -ge 2 ] && break
  sleep 0.01
done
sleep 0.2
t0=$(now)
kill -INT $pid
wait $pid
rc=$?
dt=$(python3 -c "print(round($(now) - $t0, 3))")
[ $rc -eq 130 ] || why="exit $rc, want 130"
# (0.05 s idle, up to 0.22 s with two suites at once; unstopped: seconds)
python3 -c "import sys; sys.exit(0 if $dt < 1.0 else 1)" || why="$why; took $dt s after SIGINT (want < 1 s)"
grep -q 'interrupted at t = ' wi.err || why="$why; message: $(cat wi.err)"
[ ! -e wi.json ] || why="$why; JSON written"
verdict "SIGINT during simulate (stage threads): exit 130 $dt s after the signal (< 1 s)" "$why"

# ---- one writer per journal
why=""
"$BIN" optimise "$OC" --max-evaluations 30 --journal lock.sqlite --quiet --set simulation.duration=10 \
  >l.out 2>l.err &
pid=$!
sleep 1.5
"$BIN" optimise "$OC" --max-evaluations 30 --journal lock.sqlite --resume --quiet >l2.out 2>l2.err
rc=$?
kill -INT $pid
wait $pid
[ $rc -eq 2 ] || why="second writer exit $rc, want 2"
grep -q "lock.sqlite: journal is in use by another writer (process $pid)" l2.err || why="$why; message: $(cat l2.err)"
[ -z "$(one_line l2.err)" ] || why="$why; $(one_line l2.err)"
verdict "a second writer on a journal is refused (exit 2) naming the holder's PID" "$why"

# ---- reproducibility
why=""
"$BIN" optimise "$OC" --max-evaluations 3 --journal rep.sqlite --json rep.json --quiet \
  --set damping.lateral=4000 --set "tool.L1=600 mm" --set simulation.duration=0.05 >r.out 2>r.err || why="optimise exit $?: $(cat r.err)"
python3 - rep.json "$(sha256sum <min-overcut.ini | cut -c1-64)" <<'EOF' || why="$why; JSON lacks the overrides or hashes"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["overrides"] == ["damping.lateral=4000", "tool.L1=600 mm", "simulation.duration=0.05"], d["overrides"]
assert d["problem_files"][0]["path"] == "min-overcut.ini" and d["problem_files"][0]["sha256"] == sys.argv[2]
assert d["problem_files"][1]["path"].endswith("paper.ini")
EOF
python3 - rep.sqlite <<'EOF' || why="$why; the journal lacks its source or definitions"
import json, sqlite3, sys
meta = dict(sqlite3.connect(sys.argv[1]).execute("select key, value from meta"))
src = json.loads(meta["source"])
assert src["overrides"][0] == "damping.lateral=4000" and len(src["problem_files"]) == 2
assert meta["definitions"].startswith("minimize overcut_mm; clearance_mm >= 10")
EOF
"$BIN" verify rep.json >v.out 2>v.err
grep -q 'same-settings' v.out || why="$why; no same-settings rows: $(head -c 300 v.err)"
grep 'same-settings' v.out | grep -q FAIL && why="$why; a same-settings check failed"
verdict "--set overrides and file SHA-256s are in the result and the journal; verify applies them (same settings reproduced)" "$why"

why=""
echo '; edited' >>min-overcut.ini
"$BIN" verify rep.json >v.out 2>v.err
rc=$?
[ $rc -eq 2 ] || why="exit $rc, want 2"
grep -q 'problem file min-overcut.ini changed since the result was written' v.err || why="$why; message: $(cat v.err)"
cp "$ROOT/problems/min-overcut.ini" min-overcut.ini
verdict "verify refuses a result whose problem file changed since" "$why"

# ---- read-only journal and directory (as user nobody: root writes anything)
if [ $ROOTUSER -eq 1 ] && command -v setpriv >/dev/null; then
  NOBODY="setpriv --reuid=65534 --regid=65534 --clear-groups"
  "$BIN" optimise "$OC" --max-evaluations 2 --journal ro.sqlite --quiet >/dev/null 2>&1
  chmod 444 ro.sqlite
  mkdir rodir && chmod 555 rodir
  chmod 777 "$TMP"
  why=""
  t0=$(now)
  $NOBODY "$BIN" optimise "$OC" --max-evaluations 4 --journal ro.sqlite --resume --quiet >r.out 2>r.err
  rc=$?
  dt=$(python3 -c "print(round($(now) - $t0, 3))")
  [ $rc -eq 2 ] || why="exit $rc, want 2"
  grep -q 'ro.sqlite: cannot write journal: Permission denied' r.err || why="$why; message: $(cat r.err)"
  python3 -c "import sys; sys.exit(0 if $dt < 1.0 else 1)" || why="$why; took $dt s (computed first?)"
  verdict "a read-only journal: exit 2 before computing ($dt s)" "$why"
  why=""
  $NOBODY "$BIN" optimise "$OC" --max-evaluations 2 --journal rodir/new.sqlite --quiet >r.out 2>r.err
  rc=$?
  [ $rc -eq 2 ] || why="exit $rc, want 2"
  grep -q 'rodir/new.sqlite: cannot open journal: cannot create it in rodir: Permission denied' r.err ||
    why="$why; message: $(cat r.err)"
  [ -z "$(ls rodir)" ] || why="$why; files in rodir"
  verdict "a new journal in a read-only directory: exit 2, 'Permission denied'" "$why"
  chmod 755 "$TMP"
else
  verdict "# SKIP read-only journal needs root and setpriv" ""
fi

# ---- a full standard output
if [ $ROOTUSER -eq 1 ]; then
  for c in "simulate paper.ini" "keys" "journal sig.sqlite" \
    "optimise $OC --max-evaluations 2 --journal full-o.sqlite --json - --quiet" \
    "pareto pareto-overcut-vs-clearance.ini --points 2 --max-evaluations 2 --jobs 1 --journal full-p.sqlite --json - --quiet"; do
    why=""
    # shellcheck disable=SC2086
    "$BIN" $c >full 2>f.err
    rc=$?
    [ $rc -eq 2 ] || why="exit $rc, want 2"
    grep -q '^sidetrack: standard output: write error: No space left on device$' f.err || why="$why; message: $(cat -v f.err)"
    [ -z "$(one_line f.err)" ] || why="$why; $(one_line f.err)"
    verdict "sidetrack ${c%% *} to a full standard output: exit 2, one clean line" "$why"
  done
fi

# ---- control characters
why=""
"$BIN" simulate "$(printf 'a\nb\033[31mc.ini')" >c.out 2>c.err
rc=$?
[ $rc -eq 2 ] || why="exit $rc, want 2"
[ -z "$(one_line c.err)" ] || why="$why; $(one_line c.err)"
grep -qF 'a\nb\x1b[31mc.ini: cannot open' c.err || why="$why; message: $(cat -v c.err)"
verdict "a newline and an escape sequence in a path are escaped: one stderr line" "$why"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
