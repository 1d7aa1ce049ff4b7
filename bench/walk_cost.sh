#!/bin/sh
# walk_cost.sh — the isosurface walk's cost as a count, not a time, for a
# machine too loaded to time (issue 12 round 8): callgrind with its cache
# and branch simulation over volume_intersect + volume_occluded only, one
# thread, the 3-frame run less the 1-frame run (so two frames, without the
# load and set-up). Prints instructions, L1 and LL misses, mispredicted
# branches and est. = Ir + 10 L1m + 60 LLm + 15 Bm, for each build given.
# Usage: sh bench/walk_cost.sh BUILD_DIR_OR_RTRT...   (env: SCENE=mri|engine|mip SIZE=256x256)
# SCENE=mip: the MRI's exact MIP over the full window (issue 12 round 11).
# Needs valgrind (Debian: valgrind); about 25 s a run.
set -eu
command -v valgrind >/dev/null || { echo "walk_cost.sh: needs valgrind (Debian: valgrind)" >&2; exit 1; }
D=/usr/share/doc/tachyon/examples/scenes/vol
case ${SCENE:-mri} in
mri) A="$D/brain.256x256x109 --dims 256x256x109 --iso 50.5" ;;
engine) A="$D/engine.256x256x110 --dims 256x256x110 --iso 130" ;;
mip) A="$D/brain.256x256x109 --dims 256x256x109 --mip --window 0,255" ;;
*) echo "walk_cost.sh: SCENE is mri, engine or mip" >&2; exit 1 ;;
esac
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
for b in "$@"; do
    [ -d "$b" ] && b="$b/rtrt"
    for f in 1 3; do
        # shellcheck disable=SC2086
        valgrind --tool=callgrind --cache-sim=yes --branch-sim=yes --toggle-collect=volume_intersect \
            --toggle-collect=volume_occluded --callgrind-out-file="$T/out.$f" "$b" bench $A --size "${SIZE:-256x256}" \
            --threads 1 --frames $f --json >/dev/null 2>"$T/err"
        callgrind_annotate "$T/out.$f" 2>/dev/null | grep -m1 "PROGRAM TOTALS" > "$T/tot.$f"
    done
    python3 - "$b" "$T/tot.1" "$T/tot.3" <<'PY'
import re, sys
def totals(p):  # Ir Dr Dw I1mr D1mr D1mw ILmr DLmr DLmw Bc Bcm Bi Bim
    return [int(x.replace(",", "")) for x in open(p).read().split() if re.match(r"^[0-9,]+$", x)][:13]
d = [b - a for a, b in zip(totals(sys.argv[2]), totals(sys.argv[3]))]
ir, l1, ll, bm = d[0], d[3] + d[4] + d[5], d[6] + d[7] + d[8], d[10] + d[12]
print("%s: per 2 frames Ir %.1fM L1m %.3fM LLm %.3fM Bm %.3fM est. %.1fM" % (sys.argv[1], ir / 1e6, l1 / 1e6, ll / 1e6, bm / 1e6, (ir + 10 * l1 + 60 * ll + 15 * bm) / 1e6))
PY
done
