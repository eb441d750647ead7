#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Used to check that a reshaping keeps every output byte-identical: snapshot before and after, then compare.sh.
# snapshot.sh TREE OUT: every module's host run (Testing/Data fixtures) and the demo session, outputs kept in OUT.
set -u  # snapshot.sh TREE OUT (TREE: a source tree with its build/)
TREE=$1; OUT=$2
rm -rf "$OUT"; mkdir -p "$OUT/tmp"
# The module folder; a tree from before it existed has its modules in build/bin.
MODULES=$TREE/build/lib/Obscura/cli-modules
[ -d "$MODULES" ] || MODULES=$TREE/build/bin
( cd "$TREE/Testing/Python" && OBSCURA_BIN=$MODULES OBSCURA_SOURCE=$TREE OBSCURA_SHARED=$(cd "$TREE/.." && pwd)/shared \
  OBSCURA_TEST_TMP=$OUT/tmp OBSCURA_PYDICOM_DATA=/usr/lib/python3/dist-packages/pydicom/data/test_files \
  OBSCURA_ITK_DATA=/usr/share/doc/insighttoolkit5-examples/examples/Data OBSCURA_MRICRON_DATA=/usr/share/mricron/templates \
  python3 -m unittest test_module_descriptions -k test_host_run > "$OUT/host.log" 2>&1 ) ; tail -1 "$OUT/host.log"
"$MODULES/ObscuraSession" "$TREE/Resources/Scenes/demo.json" --outputDirectory "$OUT/demo" > "$OUT/demo.log" 2>&1; echo "demo rc=$?"
