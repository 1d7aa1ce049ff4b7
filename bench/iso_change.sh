#!/bin/sh
# iso_change.sh — how soon a new isovalue is on screen, rtrt against VTK
# (issue 12's target: 20x sooner). The industrial CT of Debian's tachyon-doc
# (engine, 256x256x110 u8) at 512x512, the isovalue changing every frame from
# A to B: rtrt's `bench --iso-sweep` frame time against VTK's Flying Edges +
# OpenGL render (bench/vtk_iso.py, Debian python3-vtk9, under Xvfb with
# Mesa's software rasteriser: this machine has no GPU). The two run in turn,
# ROUNDS times, and the ratio of the medians of each round is printed.
# Usage: sh bench/iso_change.sh [BUILD_DIR]   (env: ROUNDS=3 STEPS=20 ISO_A=60 ISO_B=200 VOL=... DIMS=256x256x110)
set -eu
B=${1:-build}
VOL=${VOL:-/usr/share/doc/tachyon/examples/scenes/vol/engine.256x256x110}
DIMS=${DIMS:-256x256x110}
ROUNDS=${ROUNDS:-3} STEPS=${STEPS:-20} ISO_A=${ISO_A:-60} ISO_B=${ISO_B:-200}
[ -r "$VOL" ] || { echo "iso_change.sh: $VOL missing (Debian: tachyon-doc)" >&2; exit 1; }
command -v xvfb-run >/dev/null || { echo "iso_change.sh: needs xvfb-run (Debian: xvfb)" >&2; exit 1; }
/usr/bin/python3 -c 'import vtk' 2>/dev/null || { echo "iso_change.sh: needs python3-vtk9" >&2; exit 1; }
nx=${DIMS%%x*} rest=${DIMS#*x} ny=${rest%%x*} nz=${rest#*x}
echo "$VOL ${DIMS} u8, 512x512, isovalue $ISO_A -> $ISO_B over $STEPS frames, $(nproc) cores"
r=1
while [ $r -le "$ROUNDS" ]; do
    rt=$("$B/rtrt" bench "$VOL" --dims "$DIMS" --size 512x512 --iso-sweep "$ISO_A:$ISO_B" --frames "$STEPS" --json)
    # parsed after the run: a python3 starting on the pipe would take a core from its frames
    rt=$(echo "$rt" | /usr/bin/python3 -c 'import json,sys; print(json.load(sys.stdin)["frame_ms"]["median"])')
    vj=$(xvfb-run -a -s "-screen 0 1024x768x24" /usr/bin/python3 bench/vtk_iso.py "$VOL" "$nx" "$ny" "$nz" u8 "$ISO_A" "$ISO_B" "$STEPS" 512)
    vt=$(echo "$vj" | /usr/bin/python3 -c 'import json,sys; d=json.load(sys.stdin); print(d["step_ms"]["median"], d["contour_ms"]["median"], d["render_ms"]["median"], d["triangles_median"])')
    set -- $vt
    printf 'round %d: rtrt %8.2f ms a new isovalue | VTK %8.2f ms (flying edges %.2f + render %.2f, %d triangles) | rtrt %.1fx sooner\n' \
        "$r" "$rt" "$1" "$2" "$3" "$4" "$(echo "$1 / $rt" | bc -l)"
    r=$((r + 1))
done
