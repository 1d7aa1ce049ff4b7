#!/bin/sh
# compare_images.sh — renders the same set of images with two rtrt builds and
# compares them byte for byte: the check that a refactor changed no pixel.
# Every scene in scenes/, the built-in room (1 and 4 samples, AOVs, every
# schedule, 1 and 2 threads), a mesh, and the MRI and ch2 volumes
# (isosurfaces, MIP, clipping). Prints one line per image; exits 1 if any
# differs.
# Usage: sh scripts/compare_images.sh OLD_RTRT NEW_RTRT
# e.g.   git worktree add /tmp/old COMMIT && (cd /tmp/old && make) &&
#        sh scripts/compare_images.sh /tmp/old/build/rtrt build/rtrt
set -eu
[ $# -eq 2 ] && [ -x "$1" ] && [ -x "$2" ] || { echo "usage: compare_images.sh OLD_RTRT NEW_RTRT" >&2; exit 2; }
OLD=$1 NEW=$2
. "$(dirname "$0")/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
n=0 bad=0
# case NAME ARGS...: render ARGS with both, compare the image (and AOVs if any)
case_() {
    name=$1
    shift
    n=$((n + 1))
    "$OLD" render "$@" -o "$T/old-$name.png" --quiet
    "$NEW" render "$@" -o "$T/new-$name.png" --quiet
    for f in "$T"/old-"$name"*; do
        g=$(echo "$f" | sed "s|/old-|/new-|")
        if cmp -s "$f" "$g"; then
            echo "same     $(basename "$g" | sed 's/^new-//')"
        else
            echo "DIFFERS  $(basename "$g" | sed 's/^new-//')"
            bad=$((bad + 1))
        fi
    done
}
case_ room --size 160x120
case_ room-spp4 --size 160x120 --spp 4
case_ room-aov --size 96x72 --aov depth,normal
case_ room-static --size 160x120 --schedule static --threads 2
case_ room-fixed --size 160x120 --schedule fixed:3 --threads 1
case_ room-noshadow --size 96x72 --no-shadows --depth 2
for s in scenes/*.json; do
    case_ "scene-$(basename "$s" .json)" "$s" --size 120x90 --spp 1
done
case_ mesh scenes/meshes/trefoil.obj --size 120x90
case_ mri-iso "$MRI" --dims 256x256x109 --iso 50.5 --size 96x96
case_ mri-iso2 "$MRI" --dims 256x256x109 --iso 40,90 --iso-opacity 0.4,1 --size 96x96
case_ mri-mip "$MRI" --dims 256x256x109 --mip --window 12,200 --size 96x96
case_ mri-clip "$MRI" --dims 256x256x109 --iso 50.5 --clip 0,0,0,128,256,109 --size 96x96
case_ ch2 "$CH2" --size 96x96
case_ ch2-mip "$CH2" --mip --size 96x96
echo "compare_images.sh: $n cases, $bad images differ"
[ "$bad" -eq 0 ]
