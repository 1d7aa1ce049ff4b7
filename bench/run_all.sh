#!/bin/sh
# run_all.sh — the benchmark figures quoted in the README, as JSON lines
# (one `rtrt bench` run each). Usage: sh bench/run_all.sh [BUILD_DIR]
# Compare ratios within one run: absolute times depend on the machine.
set -eu
B=${1:-build}
R="$B/rtrt"
. "$(dirname "$0")/../scripts/data_paths.sh"
MRI="$MRI --dims 256x256x109"
run() { printf '%s\t' "$*"; "$R" "$@" --json; }

echo "# core engine: default room"
for size in 512x512 1024x1024; do
    for t in 1 2; do run bench --size $size --threads $t --frames 10; done
done
echo "# schedules, 2 threads, 1024x1024 (three interleaved rounds: the machine is shared)"
for round in 1 2 3; do
    for s in linear static fixed:1 fixed:4 fixed:16 fixed:64 fixed:256; do
        run bench --size 1024x1024 --threads 2 --schedule $s --frames 6
    done
done
echo "# barrier"
for t in 2 4 16; do printf 'barrier %s\t' $t; "$R" bench barrier --threads $t --episodes 20000 --json; done

echo "# volumes: shared MRI, 512x512"
for t in 1 2; do
    for iso in 20.5 50.5 90.5; do run bench $MRI --iso $iso --threads $t --frames 10; done
    run bench $MRI --mip --window 0,255 --threads $t --frames 4
done
run bench $MRI --iso 50.5 --threads 2 --frames 4 --no-macrocells
run bench $MRI --iso 50.5 --threads 2 --frames 10 --no-bricking
for round in 1 2; do
    run bench $MRI --iso-sweep 45.5:55.5 --threads 2 --frames 30
    run bench $MRI --iso 50.5 --threads 2 --frames 30
done
run bench $MRI --iso-sweep 20.5:90.5 --threads 2 --frames 36
run bench "$CH2" --iso 60.5 --threads 2 --frames 10
"$R" info $MRI --json
"$R" info "$CH2" --json

echo "# scene files, 512x512, 2 threads"
for f in room still-life mri-on-table; do run bench scenes/$f.json --size 512x512 --threads 2 --frames 5; done
if [ -f scenes/meshes/knot-1m.ply ]; then
    echo "# 1M-triangle mesh: load + BVH build, memory"
    "$R" info scenes/large-mesh.json --json
    run bench scenes/large-mesh.json --threads 2 --frames 5
fi

echo "# bricking on a volume that does not fit the caches: synthetic 768^3 u8 (453 MB)"
if cc -O2 -o "$B/make_volume" bench/make_volume.c -lm 2>/dev/null; then
    "$B/make_volume" 768 "$B/big768.raw"
    for nb in "" --no-bricking; do run bench "$B/big768.raw" --dims 768x768x768 --iso 128.5 --threads 2 --frames 5 $nb; done
    rm -f "$B/big768.raw"
fi
