#!/bin/sh
# big_volume.sh — the 1 GiB 16-bit figure (issue 12): builds bench/make_ct.c,
# writes a 1024x1024x512 u16 CT-like phantom (nested shells, a thin skull,
# blobs, an airway, air with noise) to OUT, times isosurfaces and MIP at
# 512x512 on 2 threads with `rtrt bench`, reports peak resident memory
# (/usr/bin/time -v) against the raw size, and deletes OUT (KEEP=1 keeps it).
# Usage: sh bench/big_volume.sh [BUILD_DIR] [OUT.raw]   (OUT outside the repo)
# The seed (1999): isosurfaces of the 1 GB Visible Female at about 10 fps
# on 128 processors.
set -eu
B=${1:-build}
OUT=${2:-/tmp/rtrt_ct1g.raw}
R="$B/rtrt"
DIMS=${DIMS:-1024x1024x512}
FRAMES=${FRAMES:-10}
nx=${DIMS%%x*} rest=${DIMS#*x} ny=${rest%%x*} nz=${rest#*x}
raw=$((nx * ny * nz * 2))
free_kb=$(df -Pk "$(dirname "$OUT")" | awk 'NR==2 {print $4}')
[ "$free_kb" -gt $((raw / 1024 + 65536)) ] || { echo "big_volume.sh: not enough room for $raw bytes in $(dirname "$OUT")" >&2; exit 1; }
cc -O2 -o "$B/make_ct" bench/make_ct.c -lm -pthread
[ "${KEEP:-0}" = 1 ] || trap 'rm -f "$OUT"' EXIT
s=$(date +%s.%N)
"$B/make_ct" "$nx" "$ny" "$nz" "$OUT"
e=$(date +%s.%N)
echo "volume: $DIMS u16, $raw bytes, generated in $(echo "$e - $s" | bc) s ($(nproc) threads) -> $OUT"
"$R" info "$OUT" --dims "$DIMS" --type u16 | sed 's/^/  /'
run() {
    label=$1
    shift
    log=$(mktemp)
    /usr/bin/time -v "$R" bench "$OUT" --dims "$DIMS" --type u16 --size 512x512 --threads 2 --frames "$FRAMES" "$@" >"$log.out" 2>"$log"
    ms=$(grep 'frame ms' "$log.out" | sed 's/.*median \([0-9.]*\).*/\1/')
    fps=$(grep '^  fps' "$log.out" | awk '{print $2}')
    rss=$(grep 'Maximum resident' "$log" | awk '{print $NF}')
    wall=$(grep 'Elapsed (wall' "$log" | awk '{print $NF}')
    printf '%-28s median %8s ms  %6s fps  peak RSS %5d MiB (%.2fx raw)  whole run %s\n' "$label" "$ms" "$fps" \
        $((rss / 1024)) "$(echo "$rss * 1024 / $raw" | bc -l)" "$wall"
    rm -f "$log" "$log.out"
}
echo "512x512, 2 threads, $FRAMES frames each (median):"
run "iso 1600.5 (skull)" --iso 1600.5
run "iso 600.5 (skin)" --iso 600.5
run "iso 600.5,1600.5 (0.4,1)" --iso 600.5,1600.5 --iso-opacity 0.4,1
run "iso sweep 500:1700" --iso-sweep 500:1700
run "MIP default window" --mip
run "MIP full window 0,3000" --mip --window 0,3000
echo "seed (1999): 1 GB Visible Female isosurfaces at ~10 fps on 128 processors"
