#!/usr/bin/env bash
# memory_flat.sh SIDETRACK PROJECT_ROOT -- a long optimisation does not grow
# per evaluation. The peak resident set of sidetrack itself (maximum RSS of
# the child, /usr/bin/time -f %M, package `time`) after 500 evaluations may
# exceed the peak after 50 by at most the growth of the journal file (SQLite
# keeps the pages it wrote in its page cache, up to 2 MiB) plus 512 KiB.
# Measured here: 50 evaluations 8.1-8.3 MiB, 500 evaluations 8.6-8.8 MiB,
# growth 500 KiB of which the journal is 308 KiB: an excess of ~200 KiB.
# A leak of 4 KiB per evaluation adds 1800 KiB over the 450 evaluations and
# fails (demonstrated in docs/notes/tests.md); the limit catches leaks above
# about 1.2 KiB per evaluation. Stages are shortened to 2 ms so the test is
# quick; the code paths per evaluation are the same.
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
    --set simulation.duration=0.002 --algorithm isres --max-evaluations "$1" --journal "$j" --quiet \
    >/dev/null 2>"$TMP/e$1"; then
    echo "$(tail -n 1 "$TMP/t$1") $(($(stat -c %s "$j") / 1024))"
  else
    echo "-1 0"
  fi
}
read -r a ja <<<"$(peak 50)"
read -r b jb <<<"$(peak 500)"
limit=$((jb - ja + 512))
echo "# peak RSS of sidetrack: 50 evaluations $a KiB, 500 evaluations $b KiB (+$((b - a)) KiB);" \
  "journal $ja -> $jb KiB; limit +$limit KiB"
if [ "$a" -gt 0 ] && [ "$b" -gt 0 ] && [ $((b - a)) -le "$limit" ]; then
  echo "ok 1 - memory flat over 450 more evaluations (+$((b - a)) KiB <= journal growth + 512 KiB = $limit KiB)"
  echo "1 passed, 0 failed"
else
  echo "not ok 1 - memory grew or a run failed ($a -> $b KiB, limit +$limit KiB)"
  cat "$TMP/e50" "$TMP/e500" 2>/dev/null | head -n 4 | sed 's/^/# /'
  echo "0 passed, 1 failed"
  exit 1
fi
