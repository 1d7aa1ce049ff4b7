#!/bin/sh
# speedup.sh — 1- against 2-thread frame time, alternating runs so that
# both see the same machine; the least frame time of each (the run least
# disturbed by the other tenants of a shared machine).
# Usage: sh bench/speedup.sh [BUILD_DIR] [extra bench args...]
set -eu
B=${1:-build}
[ $# -gt 0 ] && shift
for size in 512x512 1024x1024; do
    best1=; best2=
    for round in 1 2 3 4 5; do
        a=$("$B/rtrt" bench --size $size --threads 1 --frames 5 --warmup 1 --json "$@" | sed 's/.*"min": \([0-9.]*\).*/\1/')
        b=$("$B/rtrt" bench --size $size --threads 2 --frames 5 --warmup 1 --json "$@" | sed 's/.*"min": \([0-9.]*\).*/\1/')
        best1=$(echo "$a ${best1:-$a}" | awk '{print ($1 < $2) ? $1 : $2}')
        best2=$(echo "$b ${best2:-$b}" | awk '{print ($1 < $2) ? $1 : $2}')
    done
    echo "$size: 1 thread $best1 ms, 2 threads $best2 ms, speedup $(echo "$best1 $best2" | awk '{printf "%.3f", $1 / $2}')"
done
