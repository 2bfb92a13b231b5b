#!/usr/bin/env bash
# ctest "consumer: add_subdirectory(boundcheck) configures without the tests or
# Catch2": configures tests/consumer/subproject/ (which adds SOURCE_DIR with
# add_subdirectory) in a fresh folder with find_package(Catch2) disabled, so that a
# Catch2 looked for outside the tests fails it. Configure only: nothing is compiled
# but CMake's probes.
# Usage: subproject.sh SOURCE_DIR
set -euo pipefail
src=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if ! cmake -S "$src/tests/consumer/subproject" -B "$work/build" \
    -DBOUNDCHECK_SOURCE_DIR="$src" -DCMAKE_DISABLE_FIND_PACKAGE_Catch2=ON \
    -DCMAKE_BUILD_TYPE=Release >"$work/configure.log" 2>&1; then
  cat "$work/configure.log" >&2
  echo "subproject: boundcheck does not configure as a subproject without Catch2" >&2
  exit 1
fi
echo "subproject: configured; boundcheck::boundcheck and the floor targets exist, no test target"
