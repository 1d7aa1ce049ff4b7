#!/bin/sh
# room_pair.sh — the default room at 1024², full shading, 2 threads, builds
# alternating round by round (issue 11's room target): the least and the
# median frame of each run, and at the end each build's least and median of
# those. The JSON is captured before anything reads it (a reader started on
# the pipe would take a core from the frames).
#   sh bench/room_pair.sh ROUNDS RTRT...   e.g. sh bench/room_pair.sh 4 /tmp/base72/build/rtrt build/rtrt
[ $# -ge 2 ] || { echo "usage: room_pair.sh ROUNDS RTRT..." >&2; exit 2; }
R=$1
shift
T=$(mktemp)
trap 'rm -f "$T"' EXIT
for r in $(seq "$R"); do
    for b in "$@"; do
        o=$("$b" bench --size 1024x1024 --threads 2 --frames 10 --json 2>/dev/null)
        m=$(echo "$o" | tr -d '\n ' | sed -n 's/.*"frame_ms":{"min":\([0-9.]*\),"median":\([0-9.]*\).*/\1 \2/p')
        echo "$b $m" | tee -a "$T"
    done
done
echo "== least / median of the runs' least frames (ms)"
for b in "$@"; do
    grep "^$b " "$T" | awk '{print $2}' | sort -n | awk -v b="$b" '{v[NR]=$1} END {printf "%s: least %.1f median %.1f (%d runs)\n", b, v[1], (NR % 2 ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2), NR}'
done
