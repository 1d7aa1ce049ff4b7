#!/bin/sh
# check_layers.sh — the layer rule of docs/ARCHITECTURE.md, checked on the
# sources: a file includes only headers of its own folder or of a lower
# layer, and the tool (app/) reaches the library only through include/rtrt.h.
# Layers, lowest first (folders on one line are peers and must not include
# each other):
#   0 core        vectors, clocks, cpu facts, memory
#   1 par geom    threads, queue, barrier, context | rays and shapes
#   2 accel volume sim   BVH | voxels, macrocells, volume traversal | schedule model
#   3 scene       scene arrays, textures, traversal of the whole scene
#   4 render io   frame state, tile kernel, drivers, shading | file readers and writers
#   5 dist        the MPI driver: ranks rendering one frame together
#   6 app         the rtrt command (include/rtrt.h only)
# Prints each include that breaks the rule; exits 1 if there is any.
# Usage: sh scripts/check_layers.sh [SOURCE_ROOT]
set -eu
cd "${1:-$(dirname "$0")/..}"
rank() {
    case $1 in
    core) echo 0 ;; par | geom) echo 1 ;; accel | volume | sim) echo 2 ;; scene) echo 3 ;;
    render | io) echo 4 ;; dist) echo 5 ;; app) echo 6 ;; *) echo 99 ;;
    esac
}
bad=0
for f in $(find src app -name '*.[ch]' | sort); do
    case $f in app/*) from=app ;; *) from=$(echo "$f" | cut -d/ -f2) ;; esac
    rf=$(rank "$from")
    dir=$(dirname "$f")
    for inc in $(sed -n 's/^#include "\([^"]*\)".*/\1/p' "$f"); do
        [ "$inc" = rtrt.h ] && continue
        # resolve relative to the including file's folder
        path=$(cd "$dir" && realpath -m --relative-to="$OLDPWD" "$inc")
        case $path in
        app/*) to=app ;; src/*) to=$(echo "$path" | cut -d/ -f2) ;; *) to=outside ;;
        esac
        if [ "$from" = app ]; then
            [ "$to" = app ] && continue
            echo "$f: includes $inc: the tool uses only include/rtrt.h"
            bad=$((bad + 1))
            continue
        fi
        [ "$to" = "$from" ] && continue
        rt=$(rank "$to")
        if [ "$rt" -ge "$rf" ]; then
            echo "$f: includes $inc: $from (layer $rf) may not include $to (layer $rt)"
            bad=$((bad + 1))
        fi
    done
done
echo "check_layers.sh: $bad includes break the layer rule"
[ "$bad" -eq 0 ]
