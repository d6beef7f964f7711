#!/usr/bin/env bash
# Installs what sidetrack needs to build and test, from Debian 12 packages.
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
pkgs=(build-essential cmake pkg-config
      libsundials-dev libnlopt-dev libinih-dev libjansson-dev libgsl-dev
      libplplot-dev plplot-driver-cairo libsqlite3-dev sqlite3 nettle-dev
      libcmocka-dev python3 python3-jsonschema python3-numpy python3-scipy python3-mpmath valgrind libopenmpi-dev openmpi-bin clang libclang-rt-14-dev
      clang-format cppcheck groff-base strace time)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
