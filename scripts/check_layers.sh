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
# One awk pass over every source (a shell loop forking per include took
# 18 s of the suite on a loaded machine).
# Usage: sh scripts/check_layers.sh [SOURCE_ROOT]
set -eu
cd "${1:-$(dirname "$0")/..}"
# shellcheck disable=SC2046 # source paths have no spaces
awk '
function rank(l) {
    if (l == "core") return 0
    if (l == "par" || l == "geom") return 1
    if (l == "accel" || l == "volume" || l == "sim") return 2
    if (l == "scene") return 3
    if (l == "render" || l == "io") return 4
    if (l == "dist") return 5
    if (l == "app") return 6
    return 99
}
# dir/inc with "." and ".." resolved: a path from the source root
function resolve(dir, inc,    parts, n, i, out, k, j) {
    n = split(dir "/" inc, parts, "/")
    k = 0
    for (i = 1; i <= n; i++) {
        if (parts[i] == "" || parts[i] == ".") continue
        if (parts[i] == "..") { if (k > 0) k--; else out[++k] = ".."; continue }
        out[++k] = parts[i]
    }
    s = ""
    for (j = 1; j <= k; j++) s = s (j > 1 ? "/" : "") out[j]
    return s
}
function layer_of(path,    p) {
    split(path, p, "/")
    if (p[1] == "app") return "app"
    if (p[1] == "src") return p[2]
    return "outside"
}
/^#include "/ {
    inc = $0
    sub(/^#include "/, "", inc)
    sub(/".*/, "", inc)
    if (inc == "rtrt.h") next
    f = FILENAME
    dir = f
    sub(/\/[^\/]*$/, "", dir)
    from = layer_of(f)
    to = layer_of(resolve(dir, inc))
    if (from == "app") {
        if (to != "app") { print f ": includes " inc ": the tool uses only include/rtrt.h"; bad++ }
        next
    }
    if (to == from) next
    if (rank(to) >= rank(from)) {
        print f ": includes " inc ": " from " (layer " rank(from) ") may not include " to " (layer " rank(to) ")"
        bad++
    }
}
END {
    print "check_layers.sh: " bad + 0 " includes break the layer rule"
    exit bad > 0
}' $(find src app -name '*.[ch]' -o -name '*.cpp' | sort)
