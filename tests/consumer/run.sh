#!/usr/bin/env bash
# The consumer-project test (ctest "consumer"): installs the build folder into a
# fresh temporary prefix, builds tests/consumer against it with nothing but
# find_package(boundcheck), and checks that the consumer's T_0 for a plant file
# equals `boundcheck bounds --json` of the same file; the installed Python
# module (when built) imports from the prefix. Every installed header compiles on
# its own from the prefix (tests/consumer/CMakeLists.txt), and only the public headers
# (cmake/BoundcheckHeaders.cmake) are installed: no detail/ folder.
# Usage: run.sh BUILD_DIR SOURCE_DIR [PYTHON]   (PYTHON: default python3)
set -euo pipefail
build=$1
src=$2
python=${3:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -f "$work/prefix/include/boundcheck/boundcheck.h"
test -f "$work/prefix/include/boundcheck/bounds/quantities.h"
test -x "$work/prefix/bin/boundcheck"
installed_detail=$(find "$work/prefix/include" -path '*/detail/*')
if [ -n "$installed_detail" ]; then
  echo "consumer: a detail/ header is installed: $installed_detail" >&2
  exit 1
fi
# A consumer's include path is P/include alone: the package adds nothing of boundcheck's
# layout (no P/include/boundcheck), and every installed header names boundcheck's own
# headers with the prefix (cmake/BoundcheckPrefixIncludes.cmake).
if grep -q 'include/boundcheck[";]' "$work"/prefix/lib*/cmake/boundcheck/boundcheckTargets.cmake; then
  echo "consumer: the package puts P/include/boundcheck on the consumer's include path" >&2
  exit 1
fi
unprefixed=$(grep -rlE '#include "(lib|bounds|checks)/' "$work/prefix/include" || true)
if [ -n "$unprefixed" ]; then
  echo "consumer: installed headers include boundcheck's headers without the prefix: $unprefixed" >&2
  exit 1
fi
# The consumer compiles without the project's warnings or -march=native.
if grep -q -- "-march=native\|-Wshadow" "$work"/prefix/lib*/cmake/boundcheck/*.cmake; then
  echo "consumer: the installed package leaks the project's compile options" >&2
  exit 1
fi
cmake -S "$src/tests/consumer" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DBOUNDCHECK_INSTALLED_HEADERS_DIR="$work/prefix/include/boundcheck" >/dev/null
# The compiler's messages, if any, go to the test's output (a header that does not
# compile on its own is named there).
if ! cmake --build "$work/build" >"$work/build.log" 2>&1; then
  grep -E -m 40 "error|Error" "$work/build.log" >&2 || tail -40 "$work/build.log" >&2
  echo "consumer: the consumer project or an installed header does not compile" >&2
  exit 1
fi
plant="$src/reports/plants/example.toml"
out=$("$work/build/consumer" "$plant")
echo "$out"
expected=$("$work/prefix/bin/boundcheck" bounds "$plant" --json |
  "$python" -c 'import json,sys; v=json.load(sys.stdin)["quantities"]["T0"]; print("null" if v is None else v)')
if [ "$(echo "$out" | sed -n 's/^T0 //p')" != "$expected" ]; then
  echo "consumer: T0 differs from boundcheck bounds --json ($expected)" >&2
  exit 1
fi
if [ "$(echo "$out" | sed -n 's/^T0_json //p')" != "$expected" ]; then
  echo "consumer: T0 of ToJson differs from boundcheck bounds --json ($expected)" >&2
  exit 1
fi
# With an override, as the command's --set: the same T_0 as `bounds --set`.
over=$("$work/build/consumer" "$plant" controller.u_max=3.5)
expected_over=$("$work/prefix/bin/boundcheck" bounds "$plant" --set controller.u_max=3.5 --json |
  "$python" -c 'import json,sys; v=json.load(sys.stdin)["quantities"]["T0"]; print("null" if v is None else v)')
if [ "$(echo "$over" | sed -n 's/^T0 //p')" != "$expected_over" ] || [ "$expected_over" = "$expected" ]; then
  echo "consumer: with controller.u_max=3.5, T0 $(echo "$over" | sed -n 's/^T0 //p') (bounds --set: $expected_over, without: $expected)" >&2
  exit 1
fi
if ! echo "$out" | grep -Eq '^max_control [0-9.e+-]+$'; then
  echo "consumer: no simulation result" >&2
  exit 1
fi
if ! echo "$out" | grep -Eq '^checks [1-9][0-9]*$'; then
  echo "consumer: no registered checks" >&2
  exit 1
fi
# The Python module, when built, is installed too and imports from the prefix.
if compgen -G "$build/python/boundcheck/_boundcheck*.so" >/dev/null; then
  pydir=$(echo "$work"/prefix/lib/python3*/dist-packages)
  PYTHONPATH="$pydir" "$python" -c "import boundcheck, sys; sys.exit(boundcheck.bounds('$plant')['quantities']['T0'] != $expected)"
fi
