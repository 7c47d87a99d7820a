#!/bin/sh
# Installs what forcesense's build, tests, benchmarks and examples need on Debian 12, and only
# what is missing (safe to run again). Run as root, or with sudo available.
set -eu
# libclang-rt-14-dev holds Clang's sanitizer runtimes (clang only recommends it); liburdfdom-dev
# is for tools/urdf_to_header only (no forcesense header needs it).
packages="cmake make g++ clang libclang-rt-14-dev libeigen3-dev catch2 libbenchmark-dev liborocos-kdl-dev liburdfdom-dev gnuplot-nox clang-format"
missing=""
for p in $packages; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -z "$missing" ]; then
  echo "forcesense setup: all dependencies present"
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "forcesense setup: installing$missing"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $missing >/dev/null
echo "forcesense setup: done"
