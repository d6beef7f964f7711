# tap.sh -- shared by the CLI test scripts: TAP-like counters and verdict.
# verdict DESCRIPTION WHY: "ok N - ..." when WHY is empty, else "not ok N -
# ..." followed by the first TAP_WHY_LINES lines of WHY as comments.
n=0
passed=0
failed=0
verdict() {
  n=$((n + 1))
  if [ -z "$2" ]; then
    passed=$((passed + 1)); echo "ok $n - $1"
  else
    failed=$((failed + 1)); echo "not ok $n - $1"
    printf '%s\n' "$2" | head -n "${TAP_WHY_LINES:-15}" | sed 's/^/#   /'
  fi
}
