#!/bin/sh
# quiet_figures.sh — the headline figures against the issues' targets in one
# run, each pair alternating old and new round by round. Its output on the
# idle 2-core VM (2026-12-14) is bench/quiet-2core.txt. OLD is a build of
# 72f8d25, the issues' "today's build" (git worktree add /tmp/base72 72f8d25,
# then cmake there); the comparisons with other tools need python3-vtk9,
# xvfb, tachyon-bin-nox and embree-tools.
#   OLD=/tmp/base72/build/rtrt sh bench/quiet_figures.sh
cd "$(dirname "$0")/.."
MRI=/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109
OLD=${OLD:-/tmp/base72/build/rtrt} NEW=${NEW:-build/rtrt}
# j CMD...: runs CMD, then prints its frame_ms; the JSON is captured before
# python3 reads it, since a python3 starting on a pipe while the frames render
# takes a core from them (on 2 cores a frame 1.5-2.5x slower)
j() { o=$("$@" 2>/dev/null); echo "$o" | python3 -c 'import json,sys; d=json.load(sys.stdin); f=d["frame_ms"]; print("min %.1f median %.1f" % (f["min"], f["median"]))'; }
echo "== room 1024 full, 2 threads, 4 frames"
for r in 1 2 3 4; do for b in $OLD $NEW; do printf "%s: " $b; j $b bench --size 1024x1024 --threads 2 --frames 4 --json; done; done
echo "== MRI iso 50.5 512, 2 threads, 10 frames"
for r in 1 2 3; do for b in $OLD $NEW; do printf "%s: " $b; j $b bench $MRI --dims 256x256x109 --iso 50.5 --size 512x512 --threads 2 --frames 10 --json; done; done
echo "== MRI MIP window 0,255 512, 2 threads, 3 frames"
for r in 1 2 3; do for b in $OLD $NEW; do printf "%s: " $b; j $b bench $MRI --dims 256x256x109 --mip --window 0,255 --size 512x512 --threads 2 --frames 3 --json; done; done
echo "== MRI MIP window 0,255 --mip-step 1 (sampled, new only; old = exact above)"
for r in 1 2; do printf "new step 1: "; j $NEW bench $MRI --dims 256x256x109 --mip --window 0,255 --mip-step 1 --size 512x512 --threads 2 --frames 3 --json; done
echo "== slice viridis 200 frames"
for r in 1 2; do printf "new: "; j $NEW bench $MRI --dims 256x256x109 --slice z=0.5 --colormap viridis --view axial --ortho --threads 2 --frames 200 --json; printf "new grey: "; j $NEW bench $MRI --dims 256x256x109 --slice z=0.5 --colormap grey --view axial --ortho --threads 2 --frames 200 --json; done
echo "== 1M knot info whole process"
for r in 1 2 3; do for b in $OLD $NEW; do printf "%s: " $b; /usr/bin/time -f "%e s wall %U+%S cpu" $b info scenes/large-mesh.json >/dev/null 2>${TMPDIR:-/tmp}/quiet_figures.err; tail -1 ${TMPDIR:-/tmp}/quiet_figures.err; done; done
echo "== iso_change"
ROUNDS=2 STEPS=10 sh bench/iso_change.sh 2>&1 | tail -12
echo "== vtk_dvr"
xvfb-run -a /usr/bin/python3 bench/vtk_dvr.py build/rtrt 3 4 2>&1 | tail -12
echo "== tachyon"
sh bench/tachyon_compare.sh build 5 2 2>&1 | tail -12
echo "== mpi speedup"
sh bench/mpi_speedup.sh build/rtrt 4 2>&1 | tail -8
echo "== embree compare"
sh bench/embree_compare.sh build 3 4 2>&1 | tail -25
echo "== 1 GiB phantom"
sh bench/big_volume.sh build 2>&1 | tail -8
echo done
