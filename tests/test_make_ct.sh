#!/bin/sh
# test_make_ct.sh — bench/make_ct.c, the phantom behind bench/big_volume.sh,
# at a small size: the same bytes for 1 and 3 threads, the size asked for,
# and real structure (air, soft tissue and bone in plausible shares; rtrt
# loads it and finds the skull's isosurface).
# Usage: sh tests/test_make_ct.sh MAKE_CT RTRT
set -eu
MK=$1 R=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
"$MK" 128 112 64 "$T/a.raw" 1
"$MK" 128 112 64 "$T/b.raw" 3
cmp "$T/a.raw" "$T/b.raw" || { echo "FAIL: 1 and 3 threads wrote different bytes"; exit 1; }
n=$(wc -c <"$T/a.raw")
[ "$n" -eq $((128 * 112 * 64 * 2)) ] || { echo "FAIL: $n bytes"; exit 1; }
# shares of air (< 100), soft tissue (900..1200) and bone (> 1500), in per mille
od -An -v -tu2 "$T/a.raw" | awk '{ for (i = 1; i <= NF; i++) { n++; if ($i < 100) a++; else if ($i >= 900 && $i <= 1200) s++; else if ($i > 1500) b++ } }
  END { printf "air %d, soft %d, bone %d per mille\n", 1000 * a / n, 1000 * s / n, 1000 * b / n;
        if (a * 10 < n * 3 || s * 10 < n || b * 1000 < n * 5 || b * 5 > n) { print "FAIL: shares"; exit 1 } }'
# the skull shows: its image is not the empty one of an isovalue above every voxel
"$R" render "$T/a.raw" --dims 128x112x64 --type u16 --iso 1600.5 --size 48x48 -o "$T/iso.png" --quiet
"$R" render "$T/a.raw" --dims 128x112x64 --type u16 --iso 9000.5 --size 48x48 -o "$T/none.png" --quiet
! cmp -s "$T/iso.png" "$T/none.png" || { echo "FAIL: no skull"; exit 1; }
echo "make_ct: ok"
