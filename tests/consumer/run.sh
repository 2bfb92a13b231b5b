#!/usr/bin/env bash
# The consumer-project test (ctest "consumer"): installs the build folder into a
# fresh temporary prefix, builds tests/consumer against it with nothing but
# find_package(boundcheck), and checks that the consumer's T_0 for a plant file
# equals `boundcheck bounds --json` of the same file; the installed Python
# module (when built) imports from the prefix.
# Usage: run.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -f "$work/prefix/include/boundcheck/boundcheck.h"
test -f "$work/prefix/include/boundcheck/bounds/quantities.h"
test -x "$work/prefix/bin/boundcheck"
# The consumer compiles without the project's warnings or -march=native.
if grep -q -- "-march=native\|-Wshadow" "$work"/prefix/lib*/cmake/boundcheck/*.cmake; then
  echo "consumer: the installed package leaks the project's compile options" >&2
  exit 1
fi
cmake -S "$src/tests/consumer" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
plant="$src/reports/plants/example.toml"
out=$("$work/build/consumer" "$plant")
echo "$out"
expected=$("$work/prefix/bin/boundcheck" bounds "$plant" --json |
  /usr/bin/python3 -c 'import json,sys; v=json.load(sys.stdin)["quantities"]["T0"]; print("null" if v is None else v)')
if [ "$(echo "$out" | sed -n 's/^T0 //p')" != "$expected" ]; then
  echo "consumer: T0 differs from boundcheck bounds --json ($expected)" >&2
  exit 1
fi
if ! echo "$out" | grep -Eq '^checks [1-9][0-9]*$'; then
  echo "consumer: no registered checks" >&2
  exit 1
fi
# The Python module, when built, is installed too and imports from the prefix.
if compgen -G "$build/python/boundcheck*.so" >/dev/null; then
  pydir=$(echo "$work"/prefix/lib/python3*/dist-packages)
  PYTHONPATH="$pydir" /usr/bin/python3 -c "import boundcheck, sys; sys.exit(boundcheck.bounds('$plant')['quantities']['T0'] != $expected)"
fi
