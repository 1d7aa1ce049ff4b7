#!/bin/sh
# test_mip_step.sh — the sampled MIP from the command line and scene files:
# --mip-step and "mip_step" reach the style (info says so), bad values give
# one message and a non-zero exit, and the option and the key render the
# same image. Usage: test_mip_step.sh RTRT
set -u
RTRT=$1
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
check() { # check DESCRIPTION COMMAND...
    d=$1; shift
    if "$@"; then :; else echo "FAIL: $d"; fail=$((fail + 1)); fi
}
V="$MRI --dims 256x256x109"
scene() { # scene FILE STEP
    printf '{"objects": [{"type": "volume", "file": "%s", "dims": [256, 256, 109], "mip": true,\n "window": [0, 255], "mip_step": %s}]}\n' "$MRI" "$2" >"$1"
}
check "info shows --mip-step" sh -c "'$RTRT' info $V --mip --mip-step 0.5 | grep -q 'sampled every 0.5 voxels'"
"$RTRT" render $V --mip --mip-step 0.001 -o "$T/bad.png" 2>"$T/err"
check "--mip-step 0.001 exits 2" test $? = 2
check "--mip-step 0.001 names the option" grep -q -- "--mip-step" "$T/err"
check "no half-written output" test ! -e "$T/bad.png"
scene "$T/s.json" 0.5
check "scene key shown by info" sh -c "'$RTRT' info '$T/s.json' | grep -q 'sampled every 0.5 voxels'"
scene "$T/bad.json" 0.001
"$RTRT" render "$T/bad.json" -o "$T/bad.png" 2>"$T/err"
check "mip_step 0.001 fails" test $? = 1
check "mip_step 0.001 says the range" grep -q "'mip_step': 0 (exact) or 0.01..1e6 voxels" "$T/err"
scene "$T/bad.json" -1
"$RTRT" render "$T/bad.json" -o "$T/bad.png" 2>"$T/err"
check "mip_step -1 fails" test $? = 1
check "mip_step -1 names the key and line" sh -c "grep -q 'mip_step' '$T/err' && grep -q 'bad.json:[0-9]' '$T/err'"
"$RTRT" render "$T/s.json" --size 64x64 --eye 300,90,250 --look 128,128,54 --up 0,0,1 -o "$T/a.ppm" --quiet
"$RTRT" render $V --mip --window 0,255 --mip-step 0.5 --size 64x64 --eye 300,90,250 --look 128,128,54 --up 0,0,1 -o "$T/b.ppm" --quiet
"$RTRT" render $V --mip --window 0,255 --size 64x64 --eye 300,90,250 --look 128,128,54 --up 0,0,1 -o "$T/c.ppm" --quiet
check "scene key and option render the same" cmp -s "$T/a.ppm" "$T/b.ppm"
check "sampled differs from exact somewhere" sh -c "! cmp -s '$T/b.ppm' '$T/c.ppm'"
check "image not empty" test -s "$T/b.ppm"
[ "$fail" = 0 ] && echo "test_mip_step: ok" || exit 1
