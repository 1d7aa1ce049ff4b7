#!/bin/sh
# mpi_speedup.sh — 2 ranks x 1 thread against 1 rank x 1 thread on the room
# at 1024x1024, alternated PAIRS times (default 5) so both see the same
# machine load; prints each pair's medians and ratio, then the least, median
# and largest ratio. Each pair also runs 1 rank x 2 threads: the same two
# cores without MPI, the ceiling the ranks can reach on this machine (the
# second core's own speed, shared caches and the host's load all land in
# it), so 2x1 against 1x2 is what the distributed exchange costs.
# Usage: sh bench/mpi_speedup.sh [RTRT] [PAIRS]
set -eu
RTRT=${1:-build/rtrt}
PAIRS=${2:-5}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# each run's JSON is captured before python3 reads it: a python3 starting on
# the pipe while the frames render takes a core from them (the 2-core runs lost most)
med() { python3 -c 'import json,sys; print(json.load(sys.stdin)["frame_ms"]["median"])'; }
run() { o=$("$@"); echo "$o" | med; }
ratios=""
all=""
for i in $(seq 1 "$PAIRS"); do
    a=$(run "$RTRT" bench --size 1024x1024 --threads 1 --frames 3 --warmup 1 --json)
    b=$(run mpirun --oversubscribe -np 2 "$RTRT" bench --size 1024x1024 --threads 1 --frames 3 --warmup 1 --json)
    c=$(run "$RTRT" bench --size 1024x1024 --threads 2 --frames 3 --warmup 1 --json)
    r=$(echo "$a $b" | awk '{printf "%.3f", $1 / $2}')
    echo "pair $i: 1x1 $a ms, 2x1 $b ms, ratio $r (1x2 threads $c ms: 2x1 / 1x2 $(echo "$b $c" | awk '{printf "%.3f", $1 / $2}'))"
    ratios="$ratios $r"
    all="$all $a:$b:$c"
done
# the least frame of each side: what each gets when the machine leaves it alone
echo "$all" | tr ' ' '\n' | grep . | awk -F: 'NR == 1 || $1 < a {a = $1} NR == 1 || $2 < b {b = $2} NR == 1 || $3 < c {c = $3}
    END {printf "least frames: 1x1 %.1f ms, 2x1 %.1f ms, ratio %.3f; 1x2 threads %.1f ms (ratio %.3f), 2x1 / 1x2 %.3f\n", a, b, a / b, c, a / c, b / c}'
echo "$ratios" | tr ' ' '\n' | grep . | sort -n | awk '{v[NR] = $1} END {printf "ratio: least %.3f, median %.3f, largest %.3f (%d pairs)\n", v[1], v[int((NR + 1) / 2)], v[NR], NR}'
