#!/bin/sh
# scaling.sh — the scaling study: real traces and Gantt charts, tile costs,
# the simulator's predictions to 128 processors, validated against frames
# measured at 1 and 2 threads in the same run. Writes docs/*.png and
# bench/scaling-*.txt. Usage: sh bench/scaling.sh [BUILD_DIR]
set -eu
B=${1:-build}
R="$B/rtrt"
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
median() { sed 's/.*"median": \([0-9.]*\).*/\1/'; }

study() { # study NAME SIZE ARGS...
    name=$1; size=$2; shift 2
    "$R" bench "$@" --size "$size" --threads 2 --frames 3 --warmup 1 --trace "$T/$name-trace.json" \
        --tile-costs "$T/$name-costs.json" >/dev/null
    "$R" plot "$T/$name-trace.json" -o "docs/gantt-$name.png"
    m1=$("$R" bench "$@" --size "$size" --threads 1 --frames 5 --json | median)
    m2=$("$R" bench "$@" --size "$size" --threads 2 --frames 5 --json | median)
    {
        echo "# $name at $size: measured median frame 1 thread $m1 ms, 2 threads $m2 ms"
        "$R" simulate "$T/$name-costs.json" --tune --measured "1:$m1,2:$m2" -o "$T/$name-scaling.json"
        echo "# the same with a many-socket machine's costs (claim and counter 100 ns, barrier 300 ns x P)"
        "$R" simulate "$T/$name-costs.json" --tune --claim-ns 100 --serial-ns 100 --barrier-ns 300
    } | tee "bench/scaling-$name.txt"
    "$R" plot "$T/$name-scaling.json" -o "docs/speedup-$name.png"
}

study room 1024x1024
study mri 512x512 "$MRI" --dims 256x256x109 --iso 50.5
