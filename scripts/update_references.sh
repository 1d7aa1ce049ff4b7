#!/bin/sh
# update_references.sh — re-renders the reference images the render tests
# compare against (tests/ref/). Run after a deliberate change to the look,
# look at the new images, and commit them with the change. The commands are
# the ones `render_ref` in tests/test_cli.sh (case reference) runs: change
# both together. Prints how far each new image is from the old one.
# Usage: sh scripts/update_references.sh [BUILD_DIR]
set -eu
B=${1:-build}
[ -x "$B/rtrt" ] || { echo "update_references.sh: no $B/rtrt (build first, or name the build folder)" >&2; exit 1; }
. "$(dirname "$0")/../scripts/data_paths.sh"
N=$(mktemp -d)
trap 'rm -rf "$N"' EXIT
"$B/rtrt" render --size 96x72 -o "$N/room.png" --quiet
"$B/rtrt" render scenes/still-life.json --size 96x72 --spp 1 -o "$N/still-life.png" --quiet
"$B/rtrt" render "$MRI" --dims 256x256x109 --iso 50.5 --size 64x64 -o "$N/mri-iso.png" --quiet
"$B/rtrt" render "$MRI" --dims 256x256x109 --mip --window 12,200 --size 64x64 -o "$N/mri-mip.png" --quiet
for f in room still-life mri-iso mri-mip; do
    if [ -x "$B/png_diff" ] && [ -e "tests/ref/$f.png" ]; then
        echo "$f: $("$B/png_diff" "$N/$f.png" "tests/ref/$f.png")"
    fi
    mv "$N/$f.png" "tests/ref/$f.png"
done
