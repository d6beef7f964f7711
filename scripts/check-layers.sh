#!/usr/bin/env bash
# check-layers.sh [BUILD_DIR] -- the layers of src/ call only downwards.
#
# The library's layers, lowest first, one folder of src/ each:
#   base < model < solve < spec < store < study < report < cli
# A file of a layer may use its own layer and the layers below it, never a
# layer above; cli/ is a pure client of include/sidetrack.h, and report/
# uses of the layers model .. study only what include/sidetrack.h declares
# (base/'s helpers besides): its writers are what any client could write.
#
# 1. Includes (no build needed): every src/LAYER/*.c includes its own
#    layer's header (LAYER.h); no file includes a header of a layer above
#    its own ("LAYER/NAME.h" names the layer, a bare "NAME.h" is the file's
#    own folder or include/); cli/ includes no header of another layer,
#    report/ none but base/'s.
# 2. Symbols (with BUILD_DIR, after a build): nm on the object files of
#    libsidetrack and sidetrack; a symbol an object file uses must be
#    defined in its own layer or one below (or outside the project), cli/
#    may use no st_* internal, and report/ no st_* internal of model, solve,
#    spec, store or study.
# Prints one line per violation and exits 1 if there is any.
set -euo pipefail
cd "$(dirname "$0")/.."
layers=(base model solve spec store study report cli)
declare -A rank
for i in "${!layers[@]}"; do rank[${layers[$i]}]=$i; done
bad=0
fail() {
  echo "check-layers: $*"
  bad=1
}

# ---- 1. includes
for f in src/*/*.c src/*/*.h; do
  layer=${f#src/}
  layer=${layer%%/*}
  [ -n "${rank[$layer]:-}" ] || { fail "$f: not in a layer folder (${layers[*]})"; continue; }
  if [ "${f%.c}" != "$f" ] && ! grep -q "^#include \"$layer.h\"" "$f"; then
    fail "$f: does not include its layer's header \"$layer.h\""
  fi
done
while IFS=: read -r f inc; do
  layer=${f#src/}
  layer=${layer%%/*}
  r=${rank[$layer]:--1}
  [ "$r" -ge 0 ] || continue
  case $inc in
    */*) il=${inc%%/*} ;;
    *)
      if [ -e "src/$layer/$inc" ]; then
        il=$layer
      elif [ -e "include/$inc" ]; then
        continue
      else
        fail "$f: includes \"$inc\", neither in src/$layer/ nor in include/"
        continue
      fi
      ;;
  esac
  ir=${rank[$il]:--1}
  if [ "$ir" -lt 0 ]; then
    fail "$f: includes \"$inc\" of no layer"
  elif [ "$ir" -gt "$r" ]; then
    fail "$f: includes \"$inc\" of $il, a layer above $layer"
  elif [ "$layer" = cli ] && [ "$il" != cli ]; then
    fail "$f: includes \"$inc\": the CLI uses only sidetrack.h and cli/"
  elif [ "$layer" = report ] && [ "$il" != report ] && [ "$il" != base ]; then
    fail "$f: includes \"$inc\": report/ uses only sidetrack.h, base/ and report/"
  fi
done < <(grep -H '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' src/*/*.c src/*/*.h |
  sed 's/^\([^:]*\):[^"]*"\([^"]*\)".*/\1:\2/')

# ---- 2. symbols of the object files
if [ $# -ge 1 ]; then
  build=$1
  objs=()
  for f in src/*/*.c; do
    target=libsidetrack
    case $f in src/cli/*) target=sidetrack ;; esac
    o=$build/CMakeFiles/$target.dir/$f.o
    if [ -e "$o" ]; then objs+=("$o"); else fail "$f: no object file $o (not built?)"; fi
  done
  # nm -A -P: "OBJECT: NAME TYPE [VALUE SIZE]"; the object's source is src/...c
  violations=$(nm -A -P "${objs[@]}" | awk -v order="${layers[*]}" '
    BEGIN { n = split(order, L, " "); for (i = 1; i <= n; i++) R[L[i]] = i }
    function layer(f) { split(f, p, "/"); return p[2] }
    { o = $1; sub(/:$/, "", o); sub(/^.*\/src\//, "src/", o); sub(/\.o$/, "", o)
      f[NR] = o; s[NR] = $2; t[NR] = $3
      if ($3 ~ /^[TDBRCVW]$/) def[$2] = o }
    END {
      for (i = 1; i <= NR; i++) {
        if (t[i] != "U") continue
        me = layer(f[i])
        if (me == "cli" && s[i] ~ /^st_/ && layer(def[s[i]]) != "cli") { print f[i] ": uses the internal " s[i] " (" def[s[i]] "): the CLI uses only sidetrack.h"; continue }
        if (!(s[i] in def)) continue
        other = layer(def[s[i]])
        if (me == "report" && s[i] ~ /^st_/ && other != "base" && other != "report") { print f[i] ": uses the internal " s[i] " (" def[s[i]] "): report/ uses only sidetrack.h and base/"; continue }
        if (R[other] > R[me]) print f[i] ": uses " s[i] " of " def[s[i]] ", a layer above " me
      }
    }' | sort -u)
  if [ -n "$violations" ]; then
    while IFS= read -r v; do fail "$v"; done <<<"$violations"
  fi
fi

if [ "$bad" = 0 ]; then
  echo "check-layers: ok (${layers[*]}${1:+; includes and symbols})"
fi
exit "$bad"
