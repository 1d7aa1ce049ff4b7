#!/bin/sh
# viewer.sh — the viewer's frame rate in a real window (Xvfb) against
# `rtrt bench` for the same view and size, and input latency framed against
# frameless. Usage: sh bench/viewer.sh [BUILD_DIR]
set -eu
B=${1:-build}
R="$B/rtrt"
. "$(dirname "$0")/../scripts/data_paths.sh"
MRI="$MRI --dims 256x256x109 --iso 50.5"
if [ -z "${DISPLAY:-}" ]; then
    Xvfb :93 -screen 0 1280x1024x24 -nolisten tcp >/dev/null 2>&1 &
    XPID=$!
    trap 'kill $XPID' EXIT
    export DISPLAY=:93
    sleep 1
fi
field() { sed "s/.*\"$1\": \([0-9.]*\).*/\1/"; }
for size in 512x512 1024x768; do
    for scene in room mri; do
        args=""; [ $scene = mri ] && args=$MRI
        v=$("$R" view $args --size $size --threads 2 --frames 40 --json)
        b=$("$R" bench $args --size $size --threads 2 --frames 20 --json)
        echo "$scene $size: viewer $(echo "$v" | field fps_wall) frames/s shown (render $(echo "$v" | field frame_ms_median) ms), bench $(echo "$b" | field fps) fps"
    done
done
for mode in "" --frameless; do
    v=$("$R" view --size 512x512 --threads 2 --benchmark-camera --frames 60 --json $mode | tail -1)
    echo "latency ${mode:-framed}: mean $(echo "$v" | field latency_ms_mean) ms from input to $( [ -n "$mode" ] && echo "first updated pixels" || echo "the frame on screen")"
done
