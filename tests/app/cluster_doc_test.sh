#!/usr/bin/env bash
# Runs the example of docs/cluster.md (between the cluster-example markers) as
# written, in a scratch folder that looks like the repository root after the
# build (build/ and reports/ linked). Usage: cluster_doc_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src="$1"; build="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
ln -s "$build" "$tmp/build"
ln -s "$src/reports" "$tmp/reports"
sed -n '/<!-- cluster-example: begin -->/,/<!-- cluster-example: end -->/p' "$src/docs/cluster.md" |
  sed '1,2d;$d' | sed '$d' > "$tmp/example.sh"
grep -q "boundcheck merge" "$tmp/example.sh" || { echo "FAIL: no example found in docs/cluster.md"; exit 1; }
cd "$tmp"
bash -euo pipefail example.sh
test -s cluster-example/merged/report.md
echo "docs/cluster.md example ran as written"
