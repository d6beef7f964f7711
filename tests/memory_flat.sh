#!/usr/bin/env bash
# memory_flat.sh SIDETRACK PROJECT_ROOT -- a long optimisation does not grow
# per evaluation beyond what it keeps by design. The peak resident set of
# sidetrack itself (maximum RSS of the child, /usr/bin/time -f %M, package
# `time`) after 2000 evaluations may exceed the peak after 200 by at most
#   the growth of the journal file (SQLite keeps the pages it wrote in its
#   page cache, up to 2 MiB)
# + 0.5 KiB per extra evaluation: the journal's in-memory lookup table
#   (journal.c) holds one entry per row by design -- its key of 17 bytes per
#   design value, the metrics and constraints, the entry and two hash slots,
#   with malloc's overhead about 0.35-0.45 KiB for min-overcut's 6 keys
# + 512 KiB of run-to-run noise (peaks of identical runs differ by up to
#   ~300 KiB here, with or without threads; each peak is the smaller of two
#   runs).
# Measured here: growth 1.7-2.3 MiB, of which the journal file is 1.25 MiB;
# limit 2.6 MiB. A leak of 2 KiB per evaluation (a malloc(2048) at the top
# of optimise.c's evaluate) measured +5.4 MiB and fails. (With 50 and 500 evaluations the noise was as large
# as the allowance, and the test failed now and then on a correct build.)
# Stages are shortened to 2 ms so the test is quick (7 s); the code paths
# per evaluation are the same.
set -u
BIN=$1
cd "$2" || exit 2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
if [ ! -x /usr/bin/time ]; then
  echo "not ok 1 - /usr/bin/time missing (package time, scripts/install-deps.sh)"
  echo "0 passed, 1 failed"
  exit 1
fi
peak() { # N: "PEAK_KiB JOURNAL_KiB" of one optimise run with N evaluations
  local j=$TMP/j$1.sqlite
  if /usr/bin/time -f '%M' -o "$TMP/t$1" "$BIN" optimise problems/min-overcut.ini \
    --set simulation.duration=0.002 --algorithm isres --max-evaluations "$1" --jobs 2 --journal "$j" --quiet \
    >/dev/null 2>"$TMP/e$1"; then
    echo "$(tail -n 1 "$TMP/t$1") $(($(stat -c %s "$j") / 1024))"
  else
    echo "-1 0"
  fi
}
# the smaller peak of two identical runs: run-to-run noise only adds
least() { # N: "PEAK JOURNAL" of the run of N evaluations with the smaller peak
  local p1 j1 p2 j2
  read -r p1 j1 <<<"$(peak "$1")"
  rm -f "$TMP/j$1.sqlite"*
  read -r p2 j2 <<<"$(peak "$1")"
  if [ "$p1" -lt 0 ] || [ "$p2" -lt 0 ]; then echo "-1 0"; elif [ "$p1" -le "$p2" ]; then echo "$p1 $j1"; else echo "$p2 $j2"; fi
}
read -r a ja <<<"$(least 200)"
read -r b jb <<<"$(least 2000)"
limit=$((jb - ja + 1800 / 2 + 512))
echo "# peak RSS of sidetrack: 200 evaluations $a KiB, 2000 evaluations $b KiB (+$((b - a)) KiB);" \
  "journal $ja -> $jb KiB; limit +$limit KiB"
if [ "$a" -gt 0 ] && [ "$b" -gt 0 ] && [ $((b - a)) -le "$limit" ]; then
  echo "ok 1 - memory flat over 1800 more evaluations (+$((b - a)) KiB <= journal growth + 0.5 KiB/evaluation + 512 KiB = $limit KiB)"
  echo "1 passed, 0 failed"
else
  echo "not ok 1 - memory grew or a run failed ($a -> $b KiB, limit +$limit KiB)"
  cat "$TMP/e50" "$TMP/e500" 2>/dev/null | head -n 4 | sed 's/^/# /'
  echo "0 passed, 1 failed"
  exit 1
fi
