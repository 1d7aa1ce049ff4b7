#!/bin/sh
# test_models.sh — the mesh path against models from the wild.
#
#   test_models.sh RTRT suite             every model of Debian's assimp-testmodels
#   test_models.sh RTRT missing_texture   a model whose texture is missing; --strict
#   test_models.sh RTRT transforms        node transforms applied by rtrt itself
#   test_models.sh RTRT hostile           files that crashed, hung or ate memory
#   test_models.sh RTRT polygons          concave polygons triangulated by rtrt
#
# suite: renders every model file the package ships (many malformed on
# purpose) as a user would, tiny, one thread each, two at a time, each under
# `timeout`. A model either renders (exit 0, an image written) or is refused
# (exit 1 or 2 with exactly one line on stderr, "rtrt render: ..."). Anything
# else fails the test: a signal (abort, crash), a timeout, a sanitizer report,
# a refusal without a message or with more than one line. The counts are
# printed; MODELS_TIMEOUT (seconds, default 20) and MODELS_JOBS (default 2)
# may be set, e.g. for a sanitizer build. Skipped (77) without the package.
set -u
RTRT=$1
CASE=$2
T=${MODELS_TIMEOUT:-20}
fail() { printf 'FAIL: %s\n' "$*" >&2; exit 1; }

# One model: prints "STATUS<TAB>FILE<TAB>seconds<TAB>detail". Run by xargs.
# In shell builtins but for timeout, rtrt and two dates: the suite runs
# this some 700 times, and each process started costs this VM about a
# millisecond (the ten a model that cksum, awk, wc, head, cut and grep
# took were a third of the suite's time).
if [ "$CASE" = one ]; then
    dir=$3
    f=$4
    out=$dir/m$$.png # this shell's own number: unique among the runs at once
    err=$dir/m$$.err
    t0=$(date +%s%N)
    timeout -k 5 "$T" "$RTRT" render "$f" -o "$out" --size 16x12 --threads 1 --quiet 2>"$err" >/dev/null
    rc=$?
    t1=$(date +%s%N)
    cs=$(((t1 - t0) / 10000000))
    secs=$((cs / 100)).$((cs / 10 % 10))$((cs % 10))
    # the stderr lines: their count, the first, the last, the first a
    # sanitizer wrote, how many are rtrt's own message, all of them joined
    lines=0 first="" last="" san="" ours=0 joined=""
    while IFS= read -r l || [ -n "$l" ]; do
        lines=$((lines + 1))
        [ $lines -eq 1 ] && first=$l
        last=$l
        case $l in *Sanitizer* | *'runtime error:'*) [ -z "$san" ] && san=$l ;; esac
        case $l in 'rtrt render: '?*) ours=$((ours + 1)) ;; esac
        joined="$joined$l|"
    done <"$err"
    # cut300 TEXT: TEXT's first 300 characters into c (a subshell only for a longer one)
    cut300() { c=$1; [ ${#c} -le 300 ] || c=$(printf '%.300s' "$c"); }
    if [ -n "$san" ]; then
        st=SANITIZER
        first=$san
    elif [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
        st=TIMEOUT
    elif [ $rc -ge 128 ]; then
        st=SIGNAL$((rc - 128))
    elif [ $rc -eq 0 ]; then
        if [ -s "$out" ]; then st=RENDERED; else st=NOIMAGE; fi
    elif [ $rc -eq 1 ] || [ $rc -eq 2 ]; then
        # one line naming the problem, the last; a refusal never leaves an
        # image behind. Lines a library prints itself before it (assimp's
        # OpenDDL parser does) are tolerated and counted as NOISE.
        case $last in 'rtrt render: '?*) last_ours=1 ;; *) last_ours=0 ;; esac
        if [ "$ours" -ne 1 ] || [ $last_ours -ne 1 ]; then
            st=BADMESSAGE
            first="$lines lines: $joined"
        elif [ -e "$out" ]; then
            st=LEFTIMAGE
        else
            st=REFUSED
            cut300 "$last"
            first=$c
            [ "$lines" -eq 1 ] || first="NOISE $((lines - 1)) lines; $first"
        fi
    else
        st=EXIT$rc
    fi
    cut300 "$first"
    # gone before the next run: a later shell may have this one's number
    rm -f "$out" "$err"
    printf '%s\t%s\t%s\t%s\n' "$st" "$f" "$secs" "$c"
    exit 0
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/rtrt-models.XXXXXX") || fail "cannot make a scratch folder"
trap 'rm -rf "$work"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

case "$CASE" in
suite)
    command -v dpkg >/dev/null 2>&1 && dpkg -L assimp-testmodels >/dev/null 2>&1 || {
        echo "assimp-testmodels is not installed (apt-get install assimp-testmodels); skipped"
        exit 77
    }
    # model files: everything the package ships except the textures, shaders,
    # notes and side files the models refer to (MTL, glTF buffers); files of
    # a type rtrt does not know are kept: refusing them is part of the test
    dpkg -L assimp-testmodels | while IFS= read -r f; do [ -f "$f" ] && printf '%s\n' "$f"; done |
        grep -v -i -E '\.(png|jpe?g|tga|bmp|dds|gif|tif|txt|md|mtl|bin|glsl|vert|frag|material|gz|skeleton)$' |
        grep -v -i -E '/(readme|license|copying)[^/]*$' | grep -E '/[^/]+\.[^/.]+$' | sort >"$work/list"
    total=$(wc -l <"$work/list")
    [ "$total" -gt 300 ] || fail "only $total model files found in assimp-testmodels"
    # file names with spaces are passed whole (one a line)
    tr '\n' '\0' <"$work/list" | xargs -0 -n 1 -P "${MODELS_JOBS:-2}" sh "$0" "$RTRT" one "$work" >"$work/results"
    if [ -n "${MODELS_RESULTS:-}" ]; then cp "$work/results" "$MODELS_RESULTS"; fi
    cut -f2 "$work/results" | sort >"$work/done"
    missing=$(sort "$work/list" | comm -23 - "$work/done" | tr '\n' ' ')
    [ -z "$missing" ] || fail "no result (the per-model run itself died) for: $missing"
    rendered=$(grep -c '^RENDERED' "$work/results")
    refused=$(grep -c '^REFUSED' "$work/results")
    slow=$(sort -t "$(printf '\t')" -k3,3 -g -r "$work/results" | head -n 3 | awk -F '\t' '{printf "%s %ss; ", $2, $3}')
    noisy=$(grep -c '	NOISE ' "$work/results")
    echo "$total models: $rendered rendered, $refused refused ($noisy with library output before the message; slowest: $slow)"
    bad=$(grep -v -e '^RENDERED' -e '^REFUSED' "$work/results")
    if [ -n "$bad" ]; then
        printf '%s\n' "$bad" >&2
        fail "$(printf '%s\n' "$bad" | wc -l) models crashed, hung, or were refused without a one-line message"
    fi
    # the package's well-formed staples must render, or the counts mean little
    for good in OBJ/box.obj PLY/cube.ply STL/Spider_ascii.stl glTF2/BoxTextured-glTF/BoxTextured.gltf; do
        grep -q "^RENDERED	.*/$good	" "$work/results" || fail "$good did not render"
    done
    [ "$rendered" -ge 200 ] || fail "only $rendered models rendered"
    ;;
missing_texture)
    cd "$work" || fail "cd"
    # a 2x2 red texture, an uncompressed 24-bit TGA (stb_image reads it),
    # written byte by byte so that the test needs no image tool
    printf '\000\000\002\000\000\000\000\000\000\000\000\000\002\000\002\000\030\000' >red.tga
    printf '\000\000\377\000\000\377\000\000\377\000\000\377' >>red.tga
    quad='v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n'
    quad="${quad}usemtl m\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    printf "mtllib lost.mtl\n$quad" >lost.obj
    printf 'newmtl m\nKd 1 1 1\nmap_Kd C:\\Users\\artist\\textures\\wood.png\n' >lost.mtl
    printf "mtllib found.mtl\n$quad" >found.obj
    printf 'newmtl m\nKd 1 1 1\nmap_Kd red.tga\n' >found.mtl
    # lenient (default): renders, one line on stderr naming the model and the file
    "$RTRT" render lost.obj -o lost.png --size 32x32 --quiet 2>lost.err >/dev/null || fail "lost.obj: exit $?: $(cat lost.err)"
    [ -s lost.png ] || fail "lost.obj: no image"
    [ "$(wc -l <lost.err)" -eq 1 ] || fail "lost.obj: expected one warning line, got: $(cat lost.err)"
    grep -q 'lost.obj' lost.err && grep -q 'wood.png' lost.err && grep -q -i 'texture' lost.err ||
        fail "lost.obj: the warning names neither the model nor the texture: $(cat lost.err)"
    # strict: an error naming both, no image
    "$RTRT" render lost.obj -o strict.png --size 32x32 --quiet --strict 2>strict.err >/dev/null
    rc=$?
    [ $rc -eq 1 ] || fail "lost.obj --strict: exit $rc, expected 1: $(cat strict.err)"
    [ ! -e strict.png ] || fail "lost.obj --strict: an image was written"
    [ "$(wc -l <strict.err)" -eq 1 ] && grep -q 'lost.obj' strict.err && grep -q 'wood.png' strict.err ||
        fail "lost.obj --strict: $(cat strict.err)"
    # a texture that is there: no warning, strict or not, and it is used
    "$RTRT" render found.obj -o found.png --size 32x32 --quiet --strict 2>found.err >/dev/null ||
        fail "found.obj --strict: $(cat found.err)"
    [ ! -s found.err ] || fail "found.obj: unexpected output on stderr: $(cat found.err)"
    # the lost texture renders as the material's white, the found one red:
    # the centre pixel of rtrt's PPM output, header "P6\n32 32\n255\n" (13 bytes)
    "$RTRT" render found.obj -o found.ppm --size 32x32 --quiet 2>/dev/null || fail "found.obj: ppm"
    "$RTRT" render lost.obj -o lost.ppm --size 32x32 --quiet 2>/dev/null || fail "lost.obj: ppm"
    px() { od -A n -t u1 -j $((13 + (16 * 32 + 16) * 3)) -N 3 "$1" | tr -s ' ' | sed 's/^ //'; }
    [ "$(head -c 13 found.ppm | tr '\n' ' ')" = "P6 32 32 255 " ] || fail "unexpected PPM header: $(head -c 13 found.ppm | od -c)"
    set -- $(px found.ppm)
    [ "$1" -gt 60 ] && [ "$2" -lt 20 ] && [ "$3" -lt 20 ] || fail "found.obj centre pixel $* is not red"
    set -- $(px lost.ppm)
    [ "$1" -gt 60 ] && [ "$2" -gt 60 ] && [ "$3" -gt 60 ] && [ $(($1 - $2)) -lt 20 ] ||
        fail "lost.obj centre pixel $* is not the untextured grey-white"
    # the same model named by a scene file: the same warning as the
    # command's own line, and --strict reaches it too
    printf '{"camera": {"eye": [0, 0, 4], "look": [0, 0, 0]},\n "objects": [{"type": "mesh", "file": "lost.obj"}]}\n' >lost.json
    "$RTRT" render lost.json -o scene.png --size 32x32 --quiet 2>scene.err >/dev/null || fail "lost.json: exit $?: $(cat scene.err)"
    [ "$(wc -l <scene.err)" -eq 1 ] && grep -q '^rtrt render: warning: .*wood.png' scene.err ||
        fail "lost.json: expected one 'rtrt render: warning:' line naming wood.png, got: $(cat scene.err)"
    "$RTRT" render lost.json -o scene-strict.png --size 32x32 --quiet --strict 2>scene-strict.err >/dev/null
    rc=$?
    [ $rc -eq 1 ] && [ ! -e scene-strict.png ] && grep -q 'wood.png' scene-strict.err ||
        fail "lost.json --strict: exit $rc, $(cat scene-strict.err)"
    ;;
transforms)
    cd "$work" || fail "cd"
    # a COLLADA file whose one triangle sits under two nested nodes: the outer
    # moves by (10, 0, 0), the inner scales by 2 along x; rtrt (not assimp's
    # PreTransformVertices) composes them: outer * inner, so x = 10 + 2 * x0
    cat >nested.dae <<'EOF'
<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="tri-pos"><float_array id="tri-pos-a" count="9">0 0 0 1 0 0 0 1 0</float_array>
        <technique_common><accessor source="#tri-pos-a" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="tri-v"><input semantic="POSITION" source="#tri-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#tri-v" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="s">
      <node id="outer"><translate>10 0 0</translate>
        <node id="inner"><scale>2 1 1</scale><instance_geometry url="#tri"/></node>
        <node id="twin"><translate>0 5 0</translate><instance_geometry url="#tri"/></node>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
EOF
    "$RTRT" info nested.dae --json >info.json 2>info.err || fail "info nested.dae: $(cat info.err)"
    python3 - info.json <<'EOF' || fail "nested node transforms: $(cat info.json)"
import json, sys
d = json.load(open(sys.argv[1]))
# the scaled triangle spans x 10..12, y 0..1; its translated twin x 10..11, y 5..6
lo, hi = d["bounds"]
want_lo, want_hi = [10, 0, 0], [12, 6, 0]
ok = d["triangles"] == 2 and all(abs(a - b) < 1e-4 for a, b in zip(lo + hi, want_lo + want_hi))
print("triangles", d["triangles"], "bounds", lo, hi)
sys.exit(0 if ok else 1)
EOF
    # normals by the inverse transpose: a normal (1,1,1)/sqrt3 under a scale of
    # (2,1,1) becomes (1,2,2)/3, not the (2,1,1)/sqrt6 the plain matrix gives;
    # the normal AOV of a pixel inside the triangle tells which
    cat >scaled.dae <<'EOF'
<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tri" name="tri"><mesh>
      <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
        <technique_common><accessor source="#pa" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <source id="n"><float_array id="na" count="3">0.57735 0.57735 0.57735</float_array>
        <technique_common><accessor source="#na" count="1" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/>
        <input semantic="NORMAL" source="#n" offset="1"/><p>0 0 1 0 2 0</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="s"><node id="scaled"><scale>2 1 1</scale><instance_geometry url="#tri"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
EOF
    "$RTRT" render scaled.dae -o scaled.png --size 16x16 --eye 0.6,0.3,5 --look 0.6,0.3,0 --aov normal --quiet \
        2>scaled.err || fail "render scaled.dae: $(cat scaled.err)"
    python3 - scaled-normal.pfm <<'EOF' || fail "normal under a non-uniform scale"
import struct, sys
d = open(sys.argv[1], "rb").read()
magic, size, scale, data = d.split(b"\n", 3)
w, h = map(int, size.split())
px = struct.unpack("<%df" % (w * h * 3), data[: w * h * 12])
i = (h // 2 * w + w // 2) * 3
n = px[i : i + 3]
print("normal", n)
sys.exit(0 if all(abs(a - b) < 1e-3 for a, b in zip(n, (1 / 3, 2 / 3, 2 / 3))) else 1)
EOF
    ;;
hostile)
    cd "$work" || fail "cd"
    # files that once crashed, hung or ate memory; each must end within
    # HOSTILE_TIMEOUT seconds (default 30) with a one-line refusal or an image
    HT=${HOSTILE_TIMEOUT:-30}
    printf 'OFF\n353535235358 6 0\n0 0 0\n1 0 0\n' >claims.off
    printf 'ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n' >claims.ply
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n' >index.ply
    printf 'v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >nan.obj
    # assimp's PLY header parser loops forever on these two
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header2 3\n0 0 0\n' >endless.ply
    printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n0 0 0\n1 0 0\n' >unended.ply
    mkdir dir.obj
    ln -s /dev/zero zero.ply
    # quadratic in assimp's own steps: one 32000-corner star polygon (assimp's
    # ear clipping: 50 s), 60000 triangles on two points (its angle-limited
    # smoothing: minutes)
    python3 -c "
import math
with open('star.obj', 'w') as f:
    n = 32000
    for i in range(n):
        r = 1.0 if i % 2 == 0 else 0.5
        f.write('v %f %f 0\n' % (r * math.cos(2 * math.pi * i / n), r * math.sin(2 * math.pi * i / n)))
    f.write('f ' + ' '.join(str(i + 1) for i in range(n)) + '\n')
with open('pile.obj', 'w') as f:
    n = 60000
    for i in range(3 * n): f.write('v 0 0 %d\n' % (i % 2))
    for i in range(n): f.write('f %d %d %d\n' % (3 * i + 1, 3 * i + 2, 3 * i + 3))
" || fail "python3"
    for f in claims.off:claims claims.ply:claims index.ply:vertex nan.obj:finite dir.obj:regular zero.ply:regular \
        endless.ply:header unended.ply:header star.obj: pile.obj:; do
        file=${f%%:*}
        want=${f#*:}
        timeout -k 5 "$HT" "$RTRT" render "$file" -o "$file.png" --size 16x12 --threads 1 --quiet 2>"$file.err" >/dev/null
        rc=$?
        [ $rc -lt 124 ] || fail "$file: exit $rc (timeout or signal): $(cat "$file.err")"
        ! grep -q -e Sanitizer -e 'runtime error:' "$file.err" || fail "$file: $(cat "$file.err")"
        if [ -n "$want" ]; then
            [ $rc -eq 1 ] && [ "$(wc -l <"$file.err")" -eq 1 ] && grep -q "$want" "$file.err" && grep -q "$file" "$file.err" ||
                fail "$file: exit $rc, expected a one-line refusal naming it and '$want': $(cat "$file.err")"
        else
            [ $rc -eq 0 ] && [ -s "$file.png" ] || fail "$file: exit $rc: $(cat "$file.err")"
        fi
    done
    # all of the star, n - 2 triangles (its shape: the polygons case)
    "$RTRT" info star.obj --json >star.json 2>/dev/null || fail "info star.obj"
    python3 -c "import json,sys; d=json.load(open('star.json')); sys.exit(0 if d['triangles'] == 31998 else 1)" ||
        fail "star.obj: $(cat star.json)"
    ;;
polygons)
    cd "$work" || fail "cd"
    # a concave C-shaped octagon: cut into ears, its notch (around x 2, y 1.5)
    # stays empty; a fan from the first corner would cover it
    printf 'v 0 0 0\nv 3 0 0\nv 3 1 0\nv 1 1 0\nv 1 2 0\nv 3 2 0\nv 3 3 0\nv 0 3 0\nf 1 2 3 4 5 6 7 8\n' >c.obj
    "$RTRT" render c.obj -o c.png --size 64x64 --eye 1.5,1.5,5 --look 1.5,1.5,0 --fov 40 --aov depth --quiet 2>c.err ||
        fail "render c.obj: $(cat c.err)"
    # 40 degrees from 5 away: 64 pixels span 3.64 units; the centre is (1.5, 1.5)
    python3 - c-depth.pfm <<'EOF' || fail "concave polygon triangulated wrongly"
import struct, sys
d = open(sys.argv[1], "rb").read()
magic, size, scale, data = d.split(b"\n", 3)
w, h = map(int, size.split())
px = struct.unpack("<%df" % (w * h), data[: w * h * 4])
at = lambda x, y: px[y * w + x]
notch, left, lower, upper = at(41, 32), at(14, 32), at(41, 10), at(41, 54)
print("notch", notch, "solid", left, lower, upper)
sys.exit(0 if notch == float("inf") and all(4.9 < v < 5.3 for v in (left, lower, upper)) else 1)
EOF
    ;;
*)
    fail "unknown case $CASE"
    ;;
esac
echo "ok: $CASE"
