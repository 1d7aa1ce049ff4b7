#!/bin/sh
# test_startup.sh — the libraries a command does not need are not loaded:
# libembree3 (and the TBB it brings) only for `--accel embree`, as assimp
# only for a mesh it reads. Checked from ld.so's own log (LD_DEBUG=files),
# which names every object it maps.
#   test_startup.sh RTRT [embree]   (embree: the build has the backend)
set -eu
rtrt=$1
have_embree=${2:-}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

loaded() { # loaded LOG: the objects ld.so mapped, one a line
    sed -n 's/.*file=\([^ ]*\) \[0\]; *generating link map.*/\1/p' "$1" | sort -u
}

LD_DEBUG=files "$rtrt" --version >/dev/null 2>"$dir/version.log"
LD_DEBUG=files "$rtrt" render --size 16x16 -o "$dir/room.png" >/dev/null 2>"$dir/room.log"
for c in version room; do
    n=$(loaded "$dir/$c.log" | wc -l)
    [ "$n" -gt 3 ] || fail "$c: ld.so's log names only $n objects (is LD_DEBUG honoured?)"
    if loaded "$dir/$c.log" | grep -E 'libembree|libtbb|libassimp'; then fail "$c loaded the libraries above"; fi
done
[ -s "$dir/room.png" ] || fail "the room was not written"
if [ "$have_embree" = embree ]; then
    LD_DEBUG=files "$rtrt" render --size 16x16 --accel embree -o "$dir/e.png" >/dev/null 2>"$dir/e.log"
    loaded "$dir/e.log" | grep -q libembree3 || fail "--accel embree rendered without loading libembree3"
    [ -s "$dir/e.png" ] || fail "the embree room was not written"
fi
echo "startup: --version and a bvh render load no Embree, TBB or assimp${have_embree:+; --accel embree loads libembree3}"
