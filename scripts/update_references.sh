#!/bin/sh
# update_references.sh — re-renders the reference images the render tests
# compare against (tests/ref/). Run after a deliberate change to the look,
# look at the new images, and commit them with the change.
# Usage: sh scripts/update_references.sh [BUILD_DIR]
set -eu
B=${1:-build}
. "$(dirname "$0")/../scripts/data_paths.sh"
"$B/rtrt" render --size 96x72 -o tests/ref/room.png --quiet
"$B/rtrt" render scenes/still-life.json --size 96x72 --spp 1 -o tests/ref/still-life.png --quiet
"$B/rtrt" render "$MRI" --dims 256x256x109 --iso 50.5 --size 64x64 -o tests/ref/mri-iso.png --quiet
"$B/rtrt" render "$MRI" --dims 256x256x109 --mip --window 12,200 --size 64x64 -o tests/ref/mri-mip.png --quiet
