#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# compare.sh A B: byte-compares two snapshots of snapshot.sh. Times (report "seconds", objective.csv's time column, "seconds ="
# return parameters) and the snapshot's own folder name are the only things allowed to differ.
A=$1; B=$2; bad=0
# Source trees named in reports are normalised through TREES (default: the two trees the snapshots were taken of).
export TREES=${TREES:-}
cd "$A"; for f in $(find tmp/host demo -type f | sort); do
  case "$f" in
    *.html|*.log) ;;
    *report.json|*objective.csv|*returnparameters.txt)
      python3 - "$A" "$B" "$f" <<'PY' || { echo "DIFF $f"; bad=1; } ;;
import json,os,sys,re
A,B,f=sys.argv[1:4]
def norm(root):
    t=open(root+'/'+f).read().replace(root,'ROOT')
    for tree in os.environ.get('TREES','').split():
        t=t.replace(tree.rstrip('/')+'/','TREE/')
    if f.endswith('.json'):
        def strip(o):
            if isinstance(o,dict): return {k:strip(v) for k,v in o.items() if 'seconds' not in k.lower()}
            if isinstance(o,list): return [strip(v) for v in o]
            return o
        return strip(json.loads(t))
    if f.endswith('objective.csv'):
        return [l.split(',')[:1]+l.split(',')[2:] for l in t.splitlines()]
    return [l for l in t.splitlines() if not l.split(' = ')[0].endswith('seconds')]
sys.exit(0 if norm(A)==norm(B) else 1)
PY
    *) cmp -s "$A/$f" "$B/$f" || { echo "DIFF $f"; bad=1; } ;;
  esac
done
n=$(find tmp/host demo -type f | wc -l); echo "compared $n files, differences: $bad"
(cd "$B"; find tmp/host demo -type f | sort) > /tmp/cmpB.txt; find tmp/host demo -type f | sort > /tmp/cmpA.txt; diff /tmp/cmpA.txt /tmp/cmpB.txt && echo "same file lists"
