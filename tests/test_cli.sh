#!/bin/sh
# test_cli.sh — the command line as a script sees it: exit statuses, one-line
# messages, outputs that exist only when complete. Usage: test_cli.sh RTRT CASE
set -u
RTRT=$1
CASE=$2
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
check() { # check "what" STATUS EXPECTED
    if [ "$2" = "$3" ]; then pass=$((pass + 1)); else echo "FAIL: $1 (status $2, expected $3)"; fail=$((fail + 1)); fi
}
expect_status() { # expect_status STATUS "message part" args...
    want=$1; msg=$2; shift 2
    "$RTRT" "$@" >"$T/out" 2>"$T/err"
    st=$?
    check "rtrt $*" "$st" "$want"
    if [ -n "$msg" ] && ! grep -q -- "$msg" "$T/err"; then
        echo "FAIL: rtrt $*: stderr lacks '$msg':"; cat "$T/err"; fail=$((fail + 1))
    fi
    if [ "$want" != 0 ] && [ "$(wc -l <"$T/err")" -gt 1 ]; then
        echo "FAIL: rtrt $*: message is more than one line:"; cat "$T/err"; fail=$((fail + 1))
    fi
}
# The reference tolerance, used for every "same picture" comparison here: a
# render matches when the mean absolute RGB difference (tests/png_diff.c,
# alpha apart) is below 0.5 of 255 and at most 0.5 % of its pixels differ by
# more than 16 in some channel. That leaves room for last-bit float
# differences of another compiler or CPU (an edge pixel flipping), none for a
# changed view: a 0.1 nudge of the eye moves thousands of pixels.
matches() { # matches A.png B.png
    "$PNG_DIFF" "$1" "$2" >"$T/pngdiff" || return 2
    awk '{ for (i = 1; i < NF; i++) v[$i] = $(i + 1); split(v["size"], wh, "x")
           exit !(v["diff"] + 0 < 0.5 && v["over16"] + 0 <= wh[1] * wh[2] / 200) }' "$T/pngdiff"
}
# bench_json WHAT W H THREADS FRAMES RAYS: checks the values of the
# `bench --json` object in $T/out; RAYS empty means at least W*H rays a frame
bench_json() {
    if ! python3 - "$@" "$T/out" >"$T/bj" 2>&1 <<'PY'
import json, math, sys
what, w, h, threads, frames, rays = sys.argv[1], *map(int, sys.argv[2:6]), sys.argv[6]
try:
    with open(sys.argv[7]) as f:
        j = json.load(f)
except ValueError as e:
    sys.exit(f"not valid JSON: {e}")
bad = []
def num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
for k, want in (("width", w), ("height", h), ("threads", threads), ("frames", frames)):
    if j.get(k) != want:
        bad.append(f"{k} is {j.get(k)!r}, asked for {want}")
fm = j.get("frame_ms", {})
ms = [fm.get(k) for k in ("min", "median", "max")] if isinstance(fm, dict) else [None]
if not all(num(x) and x > 0 for x in ms):
    bad.append(f"frame_ms not finite and positive: {fm!r}")
elif not ms[0] <= ms[1] <= ms[2]:
    bad.append(f"frame_ms not min <= median <= max: {fm!r}")
for k in ("fps", "mrays_per_s"):
    if not (num(j.get(k)) and j[k] > 0):
        bad.append(f"{k} is {j.get(k)!r}, not a positive number")
if num(j.get("fps")) and all(num(x) and x > 0 for x in ms) and not 1000 / ms[2] * 0.999 <= j["fps"] <= 1000 / ms[0] * 1.001:
    bad.append(f"fps {j['fps']} outside 1000/max..1000/min frame_ms")
r = j.get("rays_per_frame")
if rays:
    if r != int(rays):
        bad.append(f"rays_per_frame is {r!r}, expected exactly {rays} (one primary ray a sample)")
elif not (isinstance(r, int) and r >= w * h):
    bad.append(f"rays_per_frame is {r!r}, fewer than the {w * h} pixels")
busy = j.get("busy_ms_mean")
if not (isinstance(busy, list) and len(busy) == threads and all(num(x) and x >= 0 for x in busy) and sum(busy) > 0):
    bad.append(f"busy_ms_mean is {busy!r}, not {threads} non-negative figures")
if not (num(j.get("imbalance_median")) and j["imbalance_median"] >= 0):
    bad.append(f"imbalance_median is {j.get('imbalance_median')!r}")
if bad:
    sys.exit("; ".join(bad))
PY
    then
        echo "FAIL: $1: bench --json: $(cat "$T/bj")"
        fail=$((fail + 1))
    else
        pass=$((pass + 1))
    fi
}
png_size() { # prints "W H" of a PNG from its IHDR
    od -An -tu1 -j16 -N8 "$1" | awk '{print $1*16777216+$2*65536+$3*256+$4, $5*16777216+$6*65536+$7*256+$8}'
}

case $CASE in
usage)
    expect_status 2 "unknown option '--bogus'" render --bogus
    expect_status 2 "invalid value '0x5'" render --size 0x5
    expect_status 2 "invalid value 'abc'" render --size abc
    expect_status 2 "invalid value '0'" render --threads 0
    expect_status 2 "invalid value '2000'" render --threads 2000
    expect_status 2 "invalid value 'fixed:0'" render --schedule fixed:0
    expect_status 2 "invalid value 'sometimes'" bench --schedule sometimes
    expect_status 2 "invalid value '200'" render --fov 200
    expect_status 2 "invalid value '1,2'" render --eye 1,2
    expect_status 2 "needs a value" render --size
    expect_status 2 "unknown command" frobnicate
    "$RTRT" >"$T/out" 2>"$T/err"; check "rtrt with no command" $? 2
    grep -q "usage: rtrt COMMAND" "$T/err" || { echo "FAIL: no usage text"; fail=$((fail + 1)); }
    expect_status 2 "must end in .png, .ppm or .exr" render -o out.jpg
    expect_status 2 "unknown option '--frames'" info --frames 3
    expect_status 2 "--frames and --fps go with --camera-path" render --frames 3
    expect_status 2 "need --dims" render x.raw --type u16
    expect_status 2 "exclude each other" render --iso 3 --mip
    expect_status 2 "invalid value 'u12'" render x.raw --dims 2x2x2 --type u12
    expect_status 2 "unexpected argument" render a.nrrd b.nrrd
    expect_status 0 "" render --help
    grep -q -- "--schedule" "$T/out" || { echo "FAIL: render --help lists no --schedule"; fail=$((fail + 1)); }
    expect_status 0 "" bench --help
    expect_status 0 "" bench barrier --help
    expect_status 0 "" help
    ;;
render)
    expect_status 0 "" render -o "$T/a.png" --size 64x48 --threads 2
    [ "$(png_size "$T/a.png")" = "64 48" ] || { echo "FAIL: a.png is not 64x48: $(png_size "$T/a.png")"; fail=$((fail + 1)); }
    grep -q "Mrays/s" "$T/out" && grep -q "2 threads" "$T/out" || { echo "FAIL: summary line"; cat "$T/out"; fail=$((fail + 1)); }
    expect_status 0 "" render -o "$T/b.ppm" --size 33x7 --quiet
    [ "$(head -c 2 "$T/b.ppm")" = "P6" ] || { echo "FAIL: ppm"; fail=$((fail + 1)); }
    [ ! -s "$T/out" ] || { echo "FAIL: --quiet printed"; fail=$((fail + 1)); }
    # failures leave nothing behind
    expect_status 1 "cannot create" render -o "$T/missing/dir/c.png" --size 16x16
    [ -z "$(ls "$T" | grep -v -e '^a.png$' -e '^b.ppm$' -e '^out$' -e '^err$')" ] || { echo "FAIL: stray files: $(ls "$T")"; fail=$((fail + 1)); }
    printf 'garbage' >"$T/bad.raw"
    expect_status 1 "bad.raw: file has 7 bytes" render "$T/bad.raw" --dims 4x4x4 -o "$T/bad.png"
    [ ! -e "$T/bad.png" ] || { echo "FAIL: bad.png written after a failed load"; fail=$((fail + 1)); }
    expect_status 2 "needs --dims" render "$T/bad.raw" -o "$T/bad.png"
    printf 'x' >"$T/what.xyz123"
    expect_status 1 "unknown input type" render "$T/what.xyz123" -o "$T/bad.png"
    expect_status 1 "cannot open" render "$T/none.nii" -o "$T/bad.png"
    # every schedule on 1 and 3 threads finishes and writes the same complete
    # image (a hang fails here through timeout, not through ctest's limit)
    expect_status 0 "" render -o "$T/sched-ref.png" --size 64x48 --threads 1 --quiet
    for sch in linear linear:3 fixed:1 fixed:8 static; do
        for th in 1 3; do
            rm -f "$T/sched.png"
            timeout -k 5 60 "$RTRT" render -o "$T/sched.png" --size 64x48 --threads $th --schedule $sch >"$T/out" 2>"$T/err"
            st=$?
            if [ "$st" = 124 ] || [ "$st" = 137 ]; then
                echo "FAIL: render --schedule $sch --threads $th did not finish in 60 s"; fail=$((fail + 1)); continue
            fi
            check "render --schedule $sch --threads $th: $(cat "$T/err")" "$st" 0
            [ "$(png_size "$T/sched.png")" = "64 48" ] && cmp -s "$T/sched.png" "$T/sched-ref.png" ||
                { echo "FAIL: render --schedule $sch --threads $th: image missing or not the 1-thread image"; fail=$((fail + 1)); }
            grep -q "$th threads\|$th thread" "$T/out" || { echo "FAIL: render --schedule $sch: summary line: $(cat "$T/out")"; fail=$((fail + 1)); }
        done
    done
    ;;
bench)
    # the --json figures checked for their values, not only their names
    expect_status 0 "" bench --size 64x48 --frames 3 --warmup 1 --json --threads 2
    bench_json "default room, 64x48, 2 threads, 3 frames" 64 48 2 3 ""
    # a scene whose every ray is a primary one (an emitter and the
    # background: no lights, no mirrors): exactly width * height * spp rays
    printf '{"camera": {"eye": [0, 0, 4], "look": [0, 0, 0], "fov": 40},\n "materials": {"e": {"type": "emissive", "color": [1, 0.5, 0.2]}},\n "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "e"}]}\n' >"$T/primary.json"
    expect_status 0 "" bench "$T/primary.json" --size 40x30 --spp 3 --frames 4 --warmup 0 --json --threads 3 --schedule fixed:2
    bench_json "primary-only scene, 40x30, spp 3" 40 30 3 4 3600
    grep -q '"schedule": "fixed:2"' "$T/out" || { echo "FAIL: bench --json does not name the schedule fixed:2: $(cat "$T/out")"; fail=$((fail + 1)); }
    # every schedule finishes (a hang fails here through timeout, not through ctest's limit)
    for sch in linear linear:3 fixed:1 fixed:8 static; do
        for th in 1 3; do
            timeout -k 5 60 "$RTRT" bench --size 48x40 --frames 2 --warmup 1 --json --threads $th --schedule $sch >"$T/out" 2>"$T/err"
            st=$?
            [ "$st" = 124 ] || [ "$st" = 137 ] && { echo "FAIL: bench --schedule $sch --threads $th did not finish in 60 s"; fail=$((fail + 1)); continue; }
            check "bench --schedule $sch --threads $th" "$st" 0
            bench_json "bench --schedule $sch --threads $th" 48 40 $th 2 ""
        done
    done
    expect_status 0 "" bench barrier --threads 3 --episodes 500 --json
    grep -q '"rtrt"' "$T/out" && grep -q '"pthread"' "$T/out" || { echo "FAIL: barrier json"; cat "$T/out"; fail=$((fail + 1)); }
    expect_status 0 "" bench --size 64x32 --frames 2 --warmup 0 --trace "$T/t.json" --tile-costs "$T/c.json"
    grep -q '"jobs"' "$T/t.json" && grep -q '"costs_ns"' "$T/c.json" || { echo "FAIL: trace files"; fail=$((fail + 1)); }
    ;;
scaling)
    expect_status 0 "" bench --size 96x64 --frames 2 --warmup 0 --threads 3 --trace "$T/t.json" --tile-costs "$T/c.json"
    expect_status 0 "" plot "$T/t.json" -o "$T/gantt.png"
    [ "$(png_size "$T/gantt.png")" = "1000 228" ] || { echo "FAIL: gantt.png size $(png_size "$T/gantt.png")"; fail=$((fail + 1)); }
    expect_status 0 "" plot "$T/t.json" -o "$T/gantt.svg" --frame 0
    grep -q "worker 2" "$T/gantt.svg" || { echo "FAIL: no row for worker 2"; fail=$((fail + 1)); }
    expect_status 1 "--frame 5 does not exist" plot "$T/t.json" -o "$T/x.svg" --frame 5
    # a trace where one tile is rendered twice must be refused
    sed 's/"jobs": \[\[\([0-9]*\),\([0-9]*\),\([0-9]*\),/"jobs": [[\1,\2,\3,/; s/\],\[\([0-9]*\),[0-9]*,/],[\1,0,/' "$T/t.json" >"$T/bad.json"
    expect_status 1 "exactly once" plot "$T/bad.json" -o "$T/bad.svg"
    [ ! -e "$T/bad.svg" ] || { echo "FAIL: bad.svg written"; fail=$((fail + 1)); }
    expect_status 0 "" simulate "$T/c.json" --procs 1,2,8 --tune --measured 1:5,2:3 -o "$T/s.json"
    grep -q "validation P=2" "$T/out" || { echo "FAIL: validation line"; cat "$T/out"; fail=$((fail + 1)); }
    expect_status 0 "" plot "$T/s.json" -o "$T/speedup.png"
    expect_status 0 "" simulate "$T/c.json" --procs 4 --json
    grep -q '"rtrt-scaling"' "$T/out" || { echo "FAIL: simulate --json"; fail=$((fail + 1)); }
    expect_status 2 "invalid value '0'" simulate "$T/c.json" --procs 0
    expect_status 1 "not a tile-cost file" simulate "$T/t.json"
    printf '{"kind": "rtrt-tile-costs",\n "costs_ns": [1, 2,\n' >"$T/broken.json"
    expect_status 1 "broken.json:3: invalid JSON" simulate "$T/broken.json"
    ;;
scenes)
    S=$(dirname "$0")/../scenes
    # the room as a file renders as the built-in room (the knot's OBJ keeps 6 digits)
    expect_status 0 "" render "$S/room.json" --size 160x120 --spp 1 -o "$T/file.png"
    expect_status 0 "" render --size 160x120 -o "$T/builtin.png"
    matches "$T/file.png" "$T/builtin.png" || { echo "FAIL: room.json differs from the built-in room: $("$PNG_DIFF" "$T/file.png" "$T/builtin.png")"; fail=$((fail + 1)); }
    expect_status 0 "" render "$S/room.json" --size 160x120 --spp 1 --fov 54 -o "$T/file-fov.png"
    matches "$T/file-fov.png" "$T/builtin.png" && { echo "FAIL: room.json at another field of view matched the built-in room"; fail=$((fail + 1)); }
    expect_status 0 "" render "$S/still-life.json" --size 96x72 --spp 1 -o "$T/still.png"
    expect_status 0 "" render "$S/mri-on-table.json" --size 96x72 --spp 1 -o "$T/mri.png"
    for f in still mri; do
        c=$("$PNG_DIFF" "$T/$f.png" | sed 's/.*colours \([0-9]*\).*/\1/')
        [ "$c" -gt 40 ] || { echo "FAIL: $f.png has only $c colours"; fail=$((fail + 1)); }
    done
    expect_status 0 "" info "$S/room.json" --json
    grep -q '"triangles": 6144' "$T/out" && grep -q '"spheres": 4' "$T/out" && grep -q '"cylinders": 5' "$T/out" || { echo "FAIL: info room.json: $(cat "$T/out")"; fail=$((fail + 1)); }
    # the scene's own size is used unless --size is given
    expect_status 0 "" render "$S/still-life.json" --spp 1 -o "$T/own.png" --quiet
    "$PNG_DIFF" "$T/own.png" | grep -q "size 800x600" || { echo "FAIL: scene size not used"; fail=$((fail + 1)); }
    # a mesh alone, and errors with file:line
    printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$T/tri.obj"
    expect_status 0 "" render "$T/tri.obj" --size 64x64 -o "$T/tri.png"
    printf '{"objects": [\n  {"type": "sphere", "center": [0, 0, 0], "radius": 1, "colour": [1, 0, 0]}\n]}\n' >"$T/bad.json"
    expect_status 1 "bad.json:2: unknown key 'colour'" render "$T/bad.json" -o "$T/bad.png"
    [ ! -e "$T/bad.png" ] || { echo "FAIL: bad.png written"; fail=$((fail + 1)); }
    printf 'this is not a mesh\n' >"$T/broken.obj"
    expect_status 1 "broken.obj" render "$T/broken.obj" -o "$T/x.png"
    ;;
reference)
    # renders against stored references (scripts/update_references.sh), and
    # each reference against a slightly different view of the same thing,
    # which must NOT match: the comparison can fail for every reference
    R=$(dirname "$0")/ref
    S=$(dirname "$0")/../scenes
    B="$MRI"
    render_ref() { # render_ref NAME extra-args...: the reference's own command plus the extra arguments
        name=$1; shift
        case $name in
        room) expect_status 0 "" render --size 96x72 --quiet "$@" ;;
        still-life) expect_status 0 "" render "$S/still-life.json" --size 96x72 --spp 1 --quiet "$@" ;;
        mri-iso) expect_status 0 "" render "$B" --dims 256x256x109 --iso 50.5 --size 64x64 --quiet "$@" ;;
        mri-mip) expect_status 0 "" render "$B" --dims 256x256x109 --mip --window 12,200 --size 64x64 --quiet "$@" ;;
        esac
    }
    for f in room still-life mri-iso mri-mip; do
        render_ref $f -o "$T/$f.png"
        out=$("$PNG_DIFF" "$T/$f.png" "$R/$f.png")
        matches "$T/$f.png" "$R/$f.png" || { echo "FAIL: $f differs from its reference: $out"; fail=$((fail + 1)); }
        c=$(echo "$out" | sed 's/.*colours \([0-9]*\).*/\1/')
        [ "$c" -gt 20 ] || { echo "FAIL: $f is nearly blank ($c colours)"; fail=$((fail + 1)); }
    done
    # a nudged view of each: eye 0.1 to the side, 1 degree of field of
    # view, another isovalue, another MIP window
    near_miss() { # near_miss NAME WHAT extra-args...
        name=$1; what=$2; shift 2
        render_ref "$name" -o "$T/near.png" "$@"
        if matches "$T/near.png" "$R/$name.png"; then
            echo "FAIL: $name with $what matched the reference: $("$PNG_DIFF" "$T/near.png" "$R/$name.png")"; fail=$((fail + 1))
        fi
    }
    near_miss room "the eye moved 0.1" --eye 3.0,2.3,3.3
    near_miss room "the field of view 2 degrees narrower" --fov 53
    near_miss still-life "the field of view 1 degree narrower" --fov 39
    near_miss still-life "the eye moved 0.1" --eye 0.1,1.6,4.2
    near_miss mri-iso "isovalue 55.5" --iso 55.5
    near_miss mri-iso "the field of view 1 degree wider" --fov 41
    near_miss mri-mip "the field of view 1 degree wider" --fov 41
    near_miss mri-mip "window 12,180" --window 12,180
    # the tolerance itself: an image matches itself, not a blank image of its size
    matches "$R/room.png" "$R/room.png" || { echo "FAIL: a reference does not match itself"; fail=$((fail + 1)); }
    expect_status 0 "" render --size 96x72 --quiet --eye 0,50,0 --look 5,60,0 -o "$T/sky.png"
    matches "$T/sky.png" "$R/room.png" && { echo "FAIL: a view of the sky matched the room"; fail=$((fail + 1)); }
    ;;
compare)
    # png_diff itself, on images made here with known pixels (RGBA, 4x2):
    # B = A with one pixel's red 30 higher and every alpha changed; C is 3x2
    python3 - "$T" <<'PY'
import struct, sys, zlib
def png(path, w, h, px):
    raw = b"".join(b"\0" + bytes(px[y * w * 4:(y + 1) * w * 4]) for y in range(h))
    def chunk(k, d):
        return struct.pack(">I", len(d)) + k + d + struct.pack(">I", zlib.crc32(k + d) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
a = [v for i in range(8) for v in (10 * i, 200 - 10 * i, 7, 255)]
b = list(a)
b[4 * 5] += 30
for i in range(8):
    b[4 * i + 3] = 40
png(sys.argv[1] + "/a.png", 4, 2, a)
png(sys.argv[1] + "/b.png", 4, 2, b)
png(sys.argv[1] + "/c.png", 3, 2, a[:24])
PY
    # mean over the 24 R, G, B values: 30 / 24 = 1.25; alpha apart, not diluting it
    out=$("$PNG_DIFF" "$T/a.png" "$T/b.png")
    [ "$out" = "size 4x2 colours 8 diff 1.250 max 30 over16 1 alpha 215" ] || { echo "FAIL: png_diff a b: $out"; fail=$((fail + 1)); }
    out=$("$PNG_DIFF" "$T/a.png" "$T/a.png")
    [ "$out" = "size 4x2 colours 8 diff 0.000 max 0 over16 0 alpha 0" ] || { echo "FAIL: png_diff a a: $out"; fail=$((fail + 1)); }
    matches "$T/a.png" "$T/a.png" || { echo "FAIL: an image does not match itself"; fail=$((fail + 1)); }
    matches "$T/a.png" "$T/b.png" && { echo "FAIL: a changed pixel in 8 matched (over16 1 > 8/200)"; fail=$((fail + 1)); }
    out=$("$PNG_DIFF" "$T/a.png" "$T/c.png")
    case $out in *"diff 255.000 max 255"*) ;; *) echo "FAIL: sizes 4x2 and 3x2 compared: $out"; fail=$((fail + 1)) ;; esac
    matches "$T/a.png" "$T/c.png" && { echo "FAIL: different sizes matched"; fail=$((fail + 1)); }
    "$PNG_DIFF" "$T/a.png" "$T/none.png" >/dev/null 2>&1; check "png_diff of a missing file" $? 1
    "$PNG_DIFF" >/dev/null 2>&1; check "png_diff without arguments" $? 2
    ;;
volume)
    B="$MRI"
    expect_status 0 "" render "$B" --dims 256x256x109 --iso 50.5 --size 64x64 -o "$T/v.png" --aov depth,normal
    [ -s "$T/v-depth.pfm" ] && [ -s "$T/v-normal.pfm" ] || { echo "FAIL: AOV files missing"; fail=$((fail + 1)); }
    expect_status 0 "" render "$B" --dims 256x256x109 --mip --window 0,200 --size 48x32 -o "$T/m.png"
    expect_status 0 "" render "$CH2" --iso 60.5,100.5 --iso-opacity 0.4,1 --size 48x32 -o "$T/c.png"
    expect_status 0 "" info "$CH2" --json
    grep -q '"dims": \[181, 217, 181\]' "$T/out" || { echo "FAIL: info dims"; cat "$T/out"; fail=$((fail + 1)); }
    expect_status 2 "describes a raw volume" render "$CH2" --spacing 1,1,1
    expect_status 1 "need 7143425" render "$B" --dims 256x256x109 --header 1
    expect_status 0 "" bench "$B" --dims 256x256x109 --iso-sweep 30:60 --frames 3 --warmup 0 --size 48x48
    grep -q "iso sweep" "$T/out" || { echo "FAIL: sweep line"; fail=$((fail + 1)); }
    ;;
accel)
    # --accel and --shade: refused values, the backend this build lacks (a
    # one-line exit 1), the two backends' images of the room, eyelight's rays
    expect_status 2 "invalid value 'kdtree' for --accel (expected A)" render --accel kdtree
    expect_status 2 "invalid value 'flat' for --shade (expected MODE)" bench --shade flat
    room_json="$(dirname "$0")/../scenes/room.json"
    have_embree=$("$RTRT" info "$room_json" --json | grep -q '"accels_available": \[[^]]*"embree"' && echo embree)
    if [ -z "$have_embree" ]; then
        expect_status 1 "--accel embree: not available: rtrt was built without Embree 3" render --accel embree -o "$T/e.png"
        [ ! -e "$T/e.png" ] || { echo "FAIL: an unavailable backend left an image"; fail=$((fail + 1)); }
    else
        expect_status 0 "" render --size 96x64 --quiet --accel bvh -o "$T/b.png"
        expect_status 0 "" render --size 96x64 --quiet --accel embree -o "$T/e.png"
        matches "$T/b.png" "$T/e.png" || { echo "FAIL: the room through embree is not bvh's: $(cat "$T/pngdiff")"; fail=$((fail + 1)); }
        expect_status 0 "" info --accel embree --json "$room_json"
        grep -q '"accel": "embree"' "$T/out" || { echo "FAIL: info --accel embree: $(cat "$T/out")"; fail=$((fail + 1)); }
    fi
    # info --json reports the build alone: a positive wall and CPU time, the
    # wall within the whole load's (the trefoil: 6,144 triangles)
    "$RTRT" info --json "$(dirname "$0")/../scenes/meshes/trefoil.obj" > "$T/info.json" &&
        python3 - "$T/info.json" <<'PY' || { echo "FAIL: info --json build_ms: $(cat "$T/info.json")"; fail=$((fail + 1)); }
import json, sys
d = json.load(open(sys.argv[1]))
b, c, l = d["build_ms"], d["build_cpu_ms"], d["load_seconds"]
sys.exit(0 if 0 < b <= 1e3 * l + 1 and c > 0 else 1)
PY
    # the 8-wide AVX2 traversal (picked when the CPU has AVX2) and the 4-wide
    # SSE one (RTRT_BVH_WIDTH=4): byte-identical images, any thread count
    # and schedule, on the room and the still life (meshes, spheres, glass)
    width=$("$RTRT" info "$room_json" --json | sed -n 's/.*"bvh_width": \([0-9]*\).*/\1/p')
    width4=$(RTRT_BVH_WIDTH=4 "$RTRT" info "$room_json" --json | sed -n 's/.*"bvh_width": \([0-9]*\).*/\1/p')
    want=4
    grep -qw avx2 /proc/cpuinfo 2>/dev/null && want=8
    [ "$width" = "$want" ] && [ "$width4" = 4 ] ||
        { echo "FAIL: bvh_width $width (want $want), $width4 under RTRT_BVH_WIDTH=4"; fail=$((fail + 1)); }
    # lights the packets answer ahead (point lights, the first 8) and those
    # shade_local computes itself (a sphere light drawing random samples, a
    # directional light, the 9th and 10th point lights), rough metal drawing
    # from the same stream after them, with 2 samples a pixel; 15 shapes in
    # the tree, so it has inner nodes and the packets trace it
    cat >"$T/lights.json" <<'JSON'
{"camera": {"eye": [0, 2.5, 6], "look": [0, 0.6, 0], "fov": 50},
 "materials": {"white": {"type": "phong", "color": [0.8, 0.8, 0.8], "specular": [0.3, 0.3, 0.3], "shininess": 40},
               "gold": {"type": "metal", "specular": [1, 0.8, 0.4], "roughness": 0.2},
               "jade": {"type": "polished", "color": [0.1, 0.5, 0.3], "ior": 1.5}},
 "lights": [{"type": "point", "position": [-3, 4, 2], "color": [0.2, 0.2, 0.2]},
            {"type": "point", "position": [3, 4, 2], "color": [0.2, 0.1, 0.1]},
            {"type": "sphere", "position": [-2, 4, 2], "radius": 0.5, "samples": 3, "color": [0.3, 0.3, 0.3]},
            {"type": "point", "position": [0, 5, -2], "color": [0.1, 0.2, 0.1]},
            {"type": "directional", "direction": [-0.3, -1, -0.2], "color": [0.2, 0.2, 0.25]},
            {"type": "point", "position": [1, 3, 3], "color": [0.1, 0.1, 0.2]},
            {"type": "point", "position": [-1, 3, 3], "color": [0.1, 0.1, 0.1]},
            {"type": "point", "position": [2, 2, -1], "color": [0.1, 0.1, 0.1]},
            {"type": "point", "position": [-2, 2, -1], "color": [0.1, 0.1, 0.1]},
            {"type": "point", "position": [0, 1.8, 2.5], "color": [0.1, 0.1, 0.1]}],
 "objects": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "white"},
             {"type": "sphere", "center": [0, 0.7, 0], "radius": 0.7, "material": "gold"},
             {"type": "sphere", "center": [-1.4, 0.4, 0.6], "radius": 0.4, "material": "jade"},
             {"type": "box", "min": [1, 0, 0.5], "max": [1.6, 0.6, 1.1], "material": "white"},
             {"type": "sphere", "center": [-2.8, 0.2, 1.8], "radius": 0.18, "material": "white"},
             {"type": "sphere", "center": [-2.2, 0.2, 1.8], "radius": 0.18, "material": "jade"},
             {"type": "sphere", "center": [-1.8, 0.2, 1.8], "radius": 0.18, "material": "gold"},
             {"type": "sphere", "center": [-1.2, 0.2, 1.8], "radius": 0.18, "material": "white"},
             {"type": "sphere", "center": [-0.8, 0.2, 1.8], "radius": 0.18, "material": "jade"},
             {"type": "sphere", "center": [-0.2, 0.2, 1.8], "radius": 0.18, "material": "gold"},
             {"type": "sphere", "center": [0.2, 0.2, 1.8], "radius": 0.18, "material": "white"},
             {"type": "sphere", "center": [0.8, 0.2, 1.8], "radius": 0.18, "material": "jade"},
             {"type": "sphere", "center": [1.2, 0.2, 1.8], "radius": 0.18, "material": "gold"},
             {"type": "sphere", "center": [1.8, 0.2, 1.8], "radius": 0.18, "material": "white"},
             {"type": "sphere", "center": [2.2, 0.2, 1.8], "radius": 0.18, "material": "jade"},
             {"type": "sphere", "center": [2.8, 0.2, 1.8], "radius": 0.18, "material": "gold"}]}
JSON
    for sc in "$room_json" "$(dirname "$0")/../scenes/still-life.json" "$T/lights.json"; do
        RTRT_BVH_WIDTH=4 "$RTRT" render "$sc" --size 96x64 --spp 2 --quiet --threads 1 -o "$T/w4.png" &&
            "$RTRT" render "$sc" --size 96x64 --spp 2 --quiet --threads 2 -o "$T/w8.png" &&
            "$RTRT" render "$sc" --size 96x64 --spp 2 --quiet --threads 2 --schedule static -o "$T/w8s.png" &&
            cmp -s "$T/w4.png" "$T/w8.png" && cmp -s "$T/w4.png" "$T/w8s.png" ||
            { echo "FAIL: $sc: the $width-wide image is not the 4-wide one"; fail=$((fail + 1)); }
    done
    # tiles whose rays provably reach no leaf box are filled with the miss
    # colour unrendered (tile_kernel.c, 8-wide packets only): the same
    # images as the 4-wide path, which traces every ray, on views where most
    # tiles are skipped (the mesh small in the frame, the eye among its
    # boxes), jittered samples and AOVs included
    knot=$(dirname "$0")/../scenes/meshes/trefoil.obj
    for view in "--eye 0,0,14 --look 2,1,0 --fov 30" "--eye 0.5,0.3,1.5 --look 0,3,0 --fov 90"; do
        # shellcheck disable=SC2086 # the view is words
        RTRT_BVH_WIDTH=4 "$RTRT" render "$knot" $view --size 96x64 --spp 2 --aov depth --quiet --threads 1 -o "$T/c4.png" &&
            "$RTRT" render "$knot" $view --size 96x64 --spp 2 --aov depth --quiet --threads 2 -o "$T/c8.png" &&
            cmp -s "$T/c4.png" "$T/c8.png" && cmp -s "$T/c4-depth.pfm" "$T/c8-depth.pfm" ||
            { echo "FAIL: trefoil $view: the skipped tiles are not the 4-wide image"; fail=$((fail + 1)); }
    done
    for a in bvh $have_embree; do
        expect_status 0 "" bench --size 64x40 --frames 2 --warmup 0 --threads 2 --shade eyelight --accel $a --json
        bench_json "bench --shade eyelight --accel $a" 64 40 2 2 2560
        grep -q "\"accel\": \"$a\", \"shade\": \"eyelight\"" "$T/out" ||
            { echo "FAIL: bench --json lacks accel/shade: $(cat "$T/out")"; fail=$((fail + 1)); }
    done
    ;;
options)
    # one parser for every command: --opt=value, --, -o -, one-line errors
    colours() { "$PNG_DIFF" "$1" | sed 's/.*colours \([0-9]*\).*/\1/'; }
    expect_status 0 "" render --size=64x48 --threads=2 --quiet -o "$T/eq.png"
    expect_status 0 "" render --size 64x48 --threads 2 --quiet -o "$T/sp.png"
    [ "$(png_size "$T/eq.png")" = "64 48" ] && [ "$(colours "$T/eq.png")" -gt 40 ] && cmp -s "$T/eq.png" "$T/sp.png" ||
        { echo "FAIL: --size=64x48 is not --size 64x48 (or blank): $(png_size "$T/eq.png")"; fail=$((fail + 1)); }
    expect_status 2 "invalid value 'abc' for --size (expected WxH)" render --size=abc
    expect_status 2 "invalid value '' for --size" render --size=
    expect_status 2 "option --size needs a value (WxH)" render --size
    expect_status 2 "invalid value '0' for --procs" simulate x.json --procs=0
    expect_status 2 "option --frame needs a value (N)" plot x.json -o x.svg --frame
    # `--` ends the options: a later -x.json is the input file
    printf '{"camera": {"eye": [0, 0, 4], "look": [0, 0, 0], "fov": 40},\n "materials": {"e": {"type": "emissive", "color": [1, 0.5, 0.2]}},\n "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "e"}]}\n' >"$T/-x.json"
    cp "$T/-x.json" "$T/plain.json"
    (cd "$T" && "$RTRT" render --size 40x30 --quiet -o dash.png -- -x.json >out 2>err)
    check "render -- -x.json: $(cat "$T/err")" $? 0
    expect_status 0 "" render --size 40x30 --quiet -o "$T/plain.png" "$T/plain.json"
    [ "$(colours "$T/dash.png")" -ge 2 ] && cmp -s "$T/dash.png" "$T/plain.png" ||
        { echo "FAIL: render -- -x.json is not the image of the same file"; fail=$((fail + 1)); }
    (cd "$T" && "$RTRT" render --size 40x30 --quiet -o dash.png -x.json >out 2>err)
    check "render -x.json without --" $? 2
    grep -q "unknown option '-x.json'" "$T/err" || { echo "FAIL: -x.json without --: $(cat "$T/err")"; fail=$((fail + 1)); }
    # every command: unknown options (also with =value), a switch given a
    # value, and a help that lists the command's own options
    for spec in "render:--mip:--aov" "bench:--no-shadows:--tile-costs" "bench barrier:--json:--episodes" \
        "info:--json:--dims" "view:--frameless:--screenshot" "simulate:--tune:--procs" "plot:--help:--frame"; do
        cmd=${spec%%:*}; rest=${spec#*:}; switch=${rest%%:*}; own=${rest#*:}
        # shellcheck disable=SC2086
        expect_status 2 "unknown option '--bogus' (see rtrt $cmd --help)" $cmd --bogus
        expect_status 2 "unknown option '--bogus'" $cmd --bogus=3
        expect_status 2 "option $switch takes no value (given '$switch=1')" $cmd $switch=1
        expect_status 0 "" $cmd --help
        grep -q "^usage: rtrt $cmd" "$T/out" && grep -q -- "^  $own " "$T/out" && grep -q -- "^  --help " "$T/out" ||
            { echo "FAIL: rtrt $cmd --help does not list $own:"; cat "$T/out"; fail=$((fail + 1)); }
    done
    # help defaults are what the code does: each number taken from the help
    # text, given explicitly, renders the same bytes as the default
    expect_status 0 "" render --help
    cp "$T/out" "$T/help"
    side=$(sed -n 's/^  --size WxH .*else \([0-9]*\)x\([0-9]*\)).*/\1 \2/p' "$T/help")
    [ "$side" = "512 512" ] || { echo "FAIL: --size default in the help: '$side'"; fail=$((fail + 1)); }
    expect_status 0 "" render --quiet --threads 2 -o "$T/default.png"
    [ "$(png_size "$T/default.png")" = "$side" ] || { echo "FAIL: render without --size is $(png_size "$T/default.png"), help says $side"; fail=$((fail + 1)); }
    help_num() { sed -n "s/^  $1 .*else \([0-9.]*\)[;)].*/\1/p" "$T/help"; }
    spp=$(help_num "--spp N"); depth=$(help_num "--depth N"); fovf=$(sed -n 's/^  --fov DEG .*else \([0-9.]*\) framing.*/\1/p' "$T/help")
    fovr=$(sed -n 's/^  --fov DEG .*built-in room \([0-9.]*\)).*/\1/p' "$T/help")
    [ -n "$spp" ] && [ -n "$depth" ] && [ -n "$fovf" ] && [ -n "$fovr" ] || { echo "FAIL: defaults missing from the help: spp '$spp' depth '$depth' fov '$fovf' '$fovr'"; fail=$((fail + 1)); }
    expect_status 0 "" render --size 64x48 --quiet -o "$T/d0.png"
    expect_status 0 "" render --size 64x48 --quiet -o "$T/d1.png" --spp "$spp" --depth "$depth" --fov "$fovr"
    cmp -s "$T/d0.png" "$T/d1.png" || { echo "FAIL: --spp $spp --depth $depth --fov $fovr (the help's defaults) changed the room"; fail=$((fail + 1)); }
    expect_status 0 "" render --size 64x48 --quiet -o "$T/d2.png" --fov "$(awk -v f="$fovr" 'BEGIN { print f + 2 }')"
    cmp -s "$T/d0.png" "$T/d2.png" && { echo "FAIL: --fov did not change the room"; fail=$((fail + 1)); }
    python3 -c 'import sys; open(sys.argv[1], "wb").write(bytes((x * y * z) % 251 for z in range(12) for y in range(12) for x in range(12)))' "$T/v.raw"
    expect_status 0 "" render "$T/v.raw" --dims 12x12x12 --size 48x48 --quiet -o "$T/v0.png"
    expect_status 0 "" render "$T/v.raw" --dims 12x12x12 --size 48x48 --quiet -o "$T/v1.png" --fov "$fovf"
    [ "$(colours "$T/v0.png")" -gt 10 ] && cmp -s "$T/v0.png" "$T/v1.png" || { echo "FAIL: a volume's default framing is not --fov $fovf"; fail=$((fail + 1)); }
    # bench and bench barrier: the defaults the help states are the ones run
    expect_status 0 "" bench --help
    frames=$(sed -n 's/^  --frames N .*(default: \([0-9]*\)).*/\1/p' "$T/out")
    expect_status 0 "" bench --size 16x8 --warmup 0 --threads 2 --json
    bench_json "bench without --frames" 16 8 2 "${frames:-0}" ""
    expect_status 0 "" bench barrier --help
    eps=$(sed -n 's/^  --episodes N .*(default: \([0-9]*\)).*/\1/p' "$T/out")
    bth=$(sed -n 's/^  --threads N .*(default: \([0-9]*\)).*/\1/p' "$T/out")
    expect_status 0 "" bench barrier --json
    grep -q "\"threads\": ${bth:-x}, \"episodes\": ${eps:-x}," "$T/out" || { echo "FAIL: bench barrier defaults (help: $bth threads, $eps episodes): $(cat "$T/out")"; fail=$((fail + 1)); }
    # -o -: a PPM on standard output (the summary on stderr), byte for byte
    # the -o FILE.ppm; --format png: the PNG that -o FILE.png writes
    "$RTRT" render --size 64x48 --threads 2 -o - >"$T/stdout.ppm" 2>"$T/err"
    check "render -o -" $? 0
    "$RTRT" render --size 64x48 --threads 2 --quiet -o "$T/sp.ppm"
    [ "$(head -c 13 "$T/stdout.ppm" | tr '\n' ' ')" = "P6 64 48 255 " ] && [ "$(wc -c <"$T/stdout.ppm")" -eq $((13 + 64 * 48 * 3)) ] ||
        { echo "FAIL: render -o - is not a 64x48 PPM: $(head -c 20 "$T/stdout.ppm" | od -c | head -2)"; fail=$((fail + 1)); }
    cmp -s "$T/stdout.ppm" "$T/sp.ppm" || { echo "FAIL: render -o - is not the PPM -o FILE.ppm writes"; fail=$((fail + 1)); }
    grep -q "Mrays/s -> standard output" "$T/err" || { echo "FAIL: render -o - summary: $(cat "$T/err")"; fail=$((fail + 1)); }
    "$RTRT" render --size 64x48 --threads 2 --quiet -o - --format png >"$T/stdout.png"
    cmp -s "$T/stdout.png" "$T/sp.png" || { echo "FAIL: render -o - --format png is not the image -o FILE writes"; fail=$((fail + 1)); }
    expect_status 2 "not with -o -" render -o - --aov depth
    expect_status 2 "--format is for -o - only" render -o "$T/x.png" --format png
    expect_status 2 "invalid value 'tiff' for --format" render -o - --format tiff
    expect_status 2 "cannot go with -o -" render -o - --json
    ;;
scene_iso)
    # --iso and friends act on a scene file's volumes too
    S=$(dirname "$0")/../scenes
    colours() { "$PNG_DIFF" "$1" | sed 's/.*colours \([0-9]*\).*/\1/'; }
    differ() { d=$("$PNG_DIFF" "$1" "$2" | sed 's/.*diff \([0-9.]*\).*/\1/'); awk -v d="$d" 'BEGIN { exit !(d > 0.5) }'; }
    r() { expect_status 0 "" render "$S/mri-on-table.json" --size 96x72 --spp 1 --threads 2 --quiet "$@"; }
    r -o "$T/file.png"
    r -o "$T/iso80.png" --iso 80
    r -o "$T/same.png" --iso 40.5 # the file's own isovalue
    r -o "$T/mip.png" --mip
    for f in file iso80 mip; do
        [ "$(colours "$T/$f.png")" -gt 40 ] || { echo "FAIL: $f.png is nearly blank"; fail=$((fail + 1)); }
    done
    differ "$T/file.png" "$T/iso80.png" || { echo "FAIL: --iso 80 did not change the scene's volume: $("$PNG_DIFF" "$T/file.png" "$T/iso80.png")"; fail=$((fail + 1)); }
    differ "$T/file.png" "$T/mip.png" || { echo "FAIL: --mip did not change the scene's volume"; fail=$((fail + 1)); }
    cmp -s "$T/file.png" "$T/same.png" || { echo "FAIL: --iso 40.5 (the file's value) changed the image"; fail=$((fail + 1)); }
    # a scene without volumes: the options change nothing
    expect_status 0 "" render "$S/room.json" --size 64x48 --spp 1 --quiet -o "$T/room.png"
    expect_status 0 "" render "$S/room.json" --size 64x48 --spp 1 --quiet -o "$T/room-iso.png" --iso 80 --window 1,2
    cmp -s "$T/room.png" "$T/room-iso.png" || { echo "FAIL: --iso changed a scene without volumes"; fail=$((fail + 1)); }
    # the figures say so too
    expect_status 0 "" info "$S/mri-on-table.json" --json --iso 80,120.5
    grep -q '"volume_styles": \[{"mode": "isosurface", "iso": \[80, 120.5\]}\]' "$T/out" || { echo "FAIL: info --iso: $(cat "$T/out")"; fail=$((fail + 1)); }
    expect_status 0 "" info "$S/mri-on-table.json" --json
    grep -q '"volume_styles": \[{"mode": "isosurface", "iso": \[40.5\]}\]' "$T/out" || { echo "FAIL: info: $(cat "$T/out")"; fail=$((fail + 1)); }
    expect_status 0 "" info "$S/mri-on-table.json" --mip
    grep -q "volume 0: MIP, window" "$T/out" || { echo "FAIL: info --mip: $(cat "$T/out")"; fail=$((fail + 1)); }
    expect_status 0 "" bench "$S/mri-on-table.json" --size 32x24 --spp 1 --frames 1 --warmup 0 --json --iso 80
    grep -q '"volume_mode": "isosurface", "iso": 80,' "$T/out" || { echo "FAIL: bench --iso on a scene: $(cat "$T/out")"; fail=$((fail + 1)); }
    expect_status 0 "" bench "$S/mri-on-table.json" --size 32x24 --spp 1 --frames 2 --warmup 0 --iso-sweep 30:60
    grep -q "iso sweep   30.00 -> 60.00" "$T/out" || { echo "FAIL: bench --iso-sweep on a scene: $(cat "$T/out")"; fail=$((fail + 1)); }
    ;;
*)
    echo "unknown case $CASE"; exit 2 ;;
esac
echo "cli $CASE: $pass passed, $fail failed"
[ "$fail" = 0 ]
