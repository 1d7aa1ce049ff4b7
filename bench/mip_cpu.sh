#!/bin/sh
# mip_cpu.sh — CPU time a frame of the MRI's exact MIP over the full window
# (issue 12 round 11), for a machine too loaded for wall-clock ratios: the
# task-clock of --frames 4 less that of --frames 1, over 3 (so no load or
# set-up), 1 thread, 512x512; the builds alternate, ROUNDS rounds.
# Usage: sh bench/mip_cpu.sh RTRT...   (env: ROUNDS=3; needs perf and bc, Debian linux-perf, bc)
set -eu
command -v perf >/dev/null || { echo "mip_cpu.sh: needs perf (Debian: linux-perf)" >&2; exit 1; }
MRI=/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109
T=$(mktemp)
trap 'rm -f "$T"' EXIT
tc() { perf stat -x, -e task-clock "$@" >/dev/null 2>"$T"; grep task-clock "$T" | cut -d, -f1; }
for r in $(seq "${ROUNDS:-3}"); do
    for b in "$@"; do
        a=$(tc "$b" bench $MRI --dims 256x256x109 --mip --window 0,255 --size 512x512 --threads 1 --frames 4 --json)
        c=$(tc "$b" bench $MRI --dims 256x256x109 --mip --window 0,255 --size 512x512 --threads 1 --frames 1 --json)
        echo "round $r $b: $(echo "($a - $c) / 3" | bc -l | cut -c1-6) ms CPU a frame"
    done
done
