#!/bin/sh
# test_hostile.sh RTRT — hostile inputs to the rtrt tool: files that claim
# far more data than they hold, sizes whose product overflows, deep nesting,
# /dev/zero and a directory where a file belongs. Each run must end with a
# non-zero exit status (not a signal, not the timeout) and exactly one line
# on stderr, within LIMIT_S seconds (enforced by `timeout`; the issue asks
# for well under a second, the bound leaves room for a sanitizer build on a
# loaded machine), with a peak resident size (/usr/bin/time %M) of at most
# MEM_MB above what the same binary needs to render a 4x4 image of the
# built-in room: the real data of every case is a few bytes, so anything
# near the claimed size (gigabytes to petabytes) fails.
#
# Not covered: a scene that includes itself. rtrt's scene files have no
# include mechanism (a scene names meshes, volumes and images, never
# another scene), so there is nothing that could recurse.
RTRT=${1:?usage: test_hostile.sh RTRT}
LIMIT_S=${LIMIT_S:-3}
MEM_MB=${MEM_MB:-48}
T=$(mktemp -d "${TMPDIR:-/tmp}/rtrt-hostile.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT INT TERM
fail=0
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "test_hostile: needs /usr/bin/time (Debian: time)"; exit 1; }

# peak KB of a run: /usr/bin/time writes it as the last line of its file
peak_kb() { tail -n 1 "$1"; }

"$TIME" -o "$T/base.mem" -f %M timeout 60 "$RTRT" render --size 4x4 --threads 1 -o "$T/base.png" >/dev/null 2>&1 ||
    { echo "FAIL: the baseline render failed"; exit 1; }
base_kb=$(peak_kb "$T/base.mem")
bound_kb=$((base_kb + MEM_MB * 1024))
echo "baseline peak ${base_kb} KB; bound ${bound_kb} KB, ${LIMIT_S} s"

# expect NAME WANT_IN_MESSAGE ARGS... — runs rtrt ARGS and checks all of it
expect() {
    name=$1 want=$2
    shift 2
    t0=$(date +%s%N)
    "$TIME" -o "$T/mem" -f %M timeout -k 2 "$LIMIT_S" "$RTRT" "$@" >"$T/out" 2>"$T/err"
    rc=$?
    t1=$(date +%s%N)
    ms=$(((t1 - t0) / 1000000))
    # /usr/bin/time adds "Command exited with non-zero status N" before %M
    grep -v '^Command exited with non-zero status\|^Command terminated by signal' "$T/mem" > "$T/mem2"
    kb=$(peak_kb "$T/mem2")
    lines=$(wc -l < "$T/err")
    msg=$(head -n 1 "$T/err")
    if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
        echo "FAIL $name: still running after ${LIMIT_S} s (timeout)"
        fail=$((fail + 1))
    elif [ "$rc" = 0 ] || [ "$rc" -ge 128 ]; then
        echo "FAIL $name: exit status $rc (wanted a refusal: 1 or 2)"
        fail=$((fail + 1))
    elif [ "$lines" != 1 ]; then
        echo "FAIL $name: $lines lines on stderr (wanted one):"
        sed 's/^/    /' "$T/err" | head -n 8
        fail=$((fail + 1))
    elif ! grep -q -- "$want" "$T/err"; then
        echo "FAIL $name: message lacks '$want': $msg"
        fail=$((fail + 1))
    elif [ -z "$kb" ] || [ "$kb" -gt "$bound_kb" ]; then
        echo "FAIL $name: peak ${kb} KB is over the bound ${bound_kb} KB"
        fail=$((fail + 1))
    else
        echo "ok   $name: exit $rc, ${ms} ms, ${kb} KB: $msg"
    fi
}

# an image size the machine cannot hold is refused before any buffer is zeroed
expect image-32768-squared "needs" render --size 32768x32768 -o "$T/o.png"
expect image-32768-squared-bench "needs" bench --size 32768x32768 --frames 1

# ---- volumes claiming 100000^3 voxels in a tiny file ----
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\n\nabcd' > "$T/huge.nrrd"
expect nrrd-100000-cubed "huge.nrrd" info "$T/huge.nrrd"
expect nrrd-100000-cubed-render "huge.nrrd" render "$T/huge.nrrd" -o "$T/o.png"
# the largest dims rtrt takes (65536^3 float: 1 PB), in raw and in gzip
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 65536 65536 65536\nendian: little\nencoding: raw\n\nabcd' > "$T/max.nrrd"
expect nrrd-65536-cubed-raw "max.nrrd" info "$T/max.nrrd"
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 65536 65536 65536\nendian: little\nencoding: gzip\n\n' > "$T/maxgz.nrrd"
printf 'abcd' | gzip -c >> "$T/maxgz.nrrd"
expect nrrd-65536-cubed-gzip "maxgz.nrrd" info "$T/maxgz.nrrd"
printf 'NRRD0004\ntype: float\ndimension: 3\nsizes: 2000 2000 2000\nencoding: ascii\n\n1 2 3\n' > "$T/ascii.nrrd"
expect nrrd-2000-cubed-ascii "ascii.nrrd" info "$T/ascii.nrrd"
# detached gzip data that is not gzip, and that is /dev/zero
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\ndata file: plain.raw\n\n' > "$T/det.nhdr"
head -c 64 /dev/zero > "$T/plain.raw"
expect nrrd-detached-not-gzip "not gzip" info "$T/det.nhdr"
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 4 4\nencoding: gzip\ndata file: /dev/zero\n\n' > "$T/zero.nhdr"
expect nrrd-detached-dev-zero "regular file" info "$T/zero.nhdr"

# NIfTI-1 keeps dimensions in 16-bit fields: 32767^3 (35 TB of float) is the
# most it can claim, so that stands for 100000^3. .nii and .nii.gz.
nii_header() {
    # sizeof_hdr 348, dim = {3, 32767, 32767, 32767, 1, 1, 1, 1}, float32, vox_offset 352, "n+1"
    printf '\134\001\000\000'
    head -c 36 /dev/zero
    printf '\003\000\377\177\377\177\377\177\001\000\001\000\001\000\001\000'
    head -c 14 /dev/zero
    printf '\020\000\040\000'
    head -c 2 /dev/zero
    printf '\000\000\200\077\000\000\200\077\000\000\200\077\000\000\200\077'
    head -c 16 /dev/zero
    printf '\000\000\260\103' # vox_offset 352.0
    head -c 232 /dev/zero
    printf 'n+1\000'
    head -c 4 /dev/zero
}
nii_header > "$T/huge.nii"
printf 'abcd' >> "$T/huge.nii"
[ "$(wc -c < "$T/huge.nii")" = 356 ] || { echo "FAIL: test NIfTI header is $(wc -c < "$T/huge.nii") bytes"; fail=$((fail + 1)); }
expect nifti-32767-cubed "huge.nii" info "$T/huge.nii"
gzip -c "$T/huge.nii" > "$T/huge.nii.gz"
expect nifti-gz-32767-cubed "huge.nii.gz" info "$T/huge.nii.gz"

# NIfTI-2 (64-bit dimensions) and 4-D series claiming more than any file
# holds: refused from the header, or by the file's size, before allocating
python3 - "$T" <<'PY'
import struct, sys
t = sys.argv[1]
def n2(path, dims, dt=16, bitpix=32):
    h = bytearray(540)
    struct.pack_into("<i8shh8q", h, 0, 540, b"n+2\0\r\n\x1a\n", dt, bitpix, *dims)
    struct.pack_into("<8d", h, 104, *([1.0] * 8))
    struct.pack_into("<qdd", h, 168, 544, 1.0, 0.0)
    open(path, "wb").write(bytes(h) + b"\0" * 4 + b"abcd")
n2(t + "/huge2.nii", [4, 65536, 65536, 65536, 1000, 1, 1, 1])       # 2^48 x 1000 voxels
n2(t + "/big2.nii", [3, 65536, 65536, 65536, 1, 1, 1, 1])           # 2^48 voxels, 4 bytes of data
n2(t + "/steps2.nii", [4, 64, 64, 64, 65535, 1, 1, 1])              # 65535 steps of 64^3, 4 bytes
n2(t + "/five2.nii", [5, 4, 4, 4, 2, 2, 1, 1])                      # 5-D
PY
expect nifti2-2e48-times-1000 "2^48" info "$T/huge2.nii"
expect nifti2-65536-cubed "big2.nii" info "$T/big2.nii"
expect nifti2-65535-steps "time steps" info "$T/steps2.nii"
expect nifti2-5d "5-D" info "$T/five2.nii"
gzip -c "$T/steps2.nii" > "$T/steps2.nii.gz"
expect nifti2-gz-65535-steps "steps2.nii.gz" info "$T/steps2.nii.gz"
printf 'NRRD0004\ntype: float\ndimension: 4\nsizes: 256 256 256 65536\nendian: little\nencoding: raw\n\nabcd' > "$T/steps.nrrd"
expect nrrd-65536-steps "steps.nrrd" info "$T/steps.nrrd"
# DICOM: a directory with no DICOM image, a .dcm that is /dev/zero, one of junk
mkdir "$T/nodicom"
printf 'hello\n' > "$T/nodicom/a"
head -c 300 /dev/urandom > "$T/nodicom/b"
expect dicom-no-images "DICOM" info "$T/nodicom"
ln -s /dev/zero "$T/zero.dcm"
expect dicom-dev-zero "zero.dcm" info "$T/zero.dcm"
head -c 128 /dev/zero > "$T/junk.dcm"
printf 'DICM\377\377\377\377' >> "$T/junk.dcm"
expect dicom-junk "junk.dcm" info "$T/junk.dcm"

# ---- dims whose product overflows 64 bits ----
printf 'NRRD0004\ntype: double\ndimension: 3\nsizes: 4294967296 4294967296 4294967296\nendian: little\nencoding: raw\n\nabcd' > "$T/wrap.nrrd"
expect nrrd-dims-overflow-64 "wrap.nrrd" info "$T/wrap.nrrd"
printf 'NRRD0004\ntype: uchar\ndimension: 4\nsizes: 65536 65536 65536 65536\nencoding: raw\n\nabcd' > "$T/wrap4.nrrd"
expect nrrd-4d-overflow-64 "wrap4.nrrd" info "$T/wrap4.nrrd"
head -c 64 /dev/zero > "$T/tiny.raw"
expect raw-dims-overflow "--dims" info "$T/tiny.raw" --dims 4294967296x4294967296x4294967296 --type f32
expect raw-dims-65536-cubed "tiny.raw" info "$T/tiny.raw" --dims 65536x65536x65536 --type f32

# ---- a 100000 x 100000 PNG header as a texture and as an environment ----
printf '\211\120\116\107\015\012\032\012\000\000\000\015\111\110\104\122\000\001\206\240\000\001\206\240\010\002\000\000\000\047\060\234\237\000\000\000\013\111\104\101\124\170\234\143\140\200\001\000\000\012\000\001\177\200\164\136\000\000\000\000\111\105\116\104\256\102\140\202' > "$T/huge.png"
cat > "$T/tex.json" <<EOF
{"textures": {"big": {"type": "image", "file": "huge.png"}},
 "materials": {"m": {"texture": "big"}},
 "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "m"}]}
EOF
expect png-100000-texture "100000x100000" render "$T/tex.json" --size 4x4 -o "$T/o.png"
cat > "$T/env.json" <<EOF
{"render": {"environment": "huge.png"}, "objects": []}
EOF
expect png-100000-environment "100000x100000" render "$T/env.json" --size 4x4 -o "$T/o.png"

# ---- 10^5 nested JSON arrays as a scene ----
{
    printf '{"objects": '
    yes '[' | head -n 100000 | tr -d '\n'
    yes ']' | head -n 100000 | tr -d '\n'
    printf '}\n'
} > "$T/deep.json"
expect json-nested-100000 "nested more than" render "$T/deep.json" --size 4x4 -o "$T/o.png"
# and as a trace for rtrt plot (cJSON, in app/)
{
    yes '[' | head -n 100000 | tr -d '\n'
    yes ']' | head -n 100000 | tr -d '\n'
} > "$T/deep-trace.json"
expect json-nested-100000-plot "deep-trace.json" plot "$T/deep-trace.json" -o "$T/o.svg"

# ---- numbers beyond float range, non-finite numbers, non-string keys ----
# (each names file:line; 1e39 passes isfinite() as a double, is inf as a float)
scene_case() { # NAME WANT LINE2 — a scene whose second line is LINE2
    printf '{"objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}],\n%s}\n' "$3" > "$T/$1.json"
    expect "$1" "$2" render "$T/$1.json" --size 4x4 -o "$T/o.png"
}
scene_case scene-ambient-1e39 "$T/scene-ambient-1e39.json:2: 'sky': 1e39 is beyond the float range" '"ambient": {"sky": [1e39, 0, 0]}'
scene_case scene-color-neg-1e300 ":2: 'color': -1e300 is beyond" '"materials": {"m": {"color": [-1e300, 0, 0]}}'
scene_case scene-background-nan ":2: 'background': nan is not a finite number" '"render": {"background": [nan, 0, 0]}'
scene_case scene-fov-inf ":2: 'fov': inf is not a finite number" '"camera": {"eye": [0, 0, 5], "look": [0, 0, 0], "fov": inf}'
scene_case scene-number-key ":2: a key must be a quoted string" '1: 2'
scene_case scene-array-key ":2: a key must be a quoted string" '"materials": {[1, 2]: {}}'
# YAML anchors and aliases (libyaml resolves each alias by a linear search:
# 10^5 of each took two minutes before they were refused)
awk 'BEGIN { printf "{\"objects\": [], \"x\": ["; for (i = 0; i < 100000; i++) printf "&a%d 1, ", i;
             for (i = 0; i < 100000; i++) printf "*a99999, "; printf "1]}\n" }' > "$T/alias.json"
expect scene-100000-aliases "anchors, aliases and tags are not JSON" render "$T/alias.json" -o "$T/o.png"
head -c 17000000 /dev/zero | tr '\0' ' ' > "$T/big.json"
expect scene-17MB "too large for a scene file" render "$T/big.json" -o "$T/o.png"

# ---- /dev/zero as a volume ----
expect dev-zero-raw "/dev/zero" render /dev/zero --dims 64x64x64 -o "$T/o.png"
expect dev-zero-raw-info "/dev/zero" info /dev/zero --dims 65536x65536x65536
ln -s /dev/zero "$T/zero.nrrd"
expect dev-zero-nrrd "zero.nrrd" info "$T/zero.nrrd"
ln -s /dev/zero "$T/zero.nii.gz"
expect dev-zero-nii-gz "zero.nii.gz" info "$T/zero.nii.gz"
ln -s /dev/zero "$T/zero.json"
expect dev-zero-scene "zero.json" render "$T/zero.json" -o "$T/o.png"
cat > "$T/zvol.json" <<EOF
{"objects": [{"type": "volume", "file": "/dev/zero", "dims": [64, 64, 64], "iso": [1]}]}
EOF
expect dev-zero-scene-volume "/dev/zero" render "$T/zvol.json" -o "$T/o.png"

# ---- a directory where a file belongs ----
mkdir "$T/dir.json" "$T/dir.nrrd" "$T/dir.nii" "$T/dir.nii.gz" "$T/dir.raw" "$T/dir.png"
expect dir-scene "directory" render "$T/dir.json" -o "$T/o.png"
expect dir-nrrd "directory" info "$T/dir.nrrd"
expect dir-nifti "directory" info "$T/dir.nii"
expect dir-nifti-gz "directory" info "$T/dir.nii.gz"
expect dir-raw "directory" info "$T/dir.raw" --dims 4x4x4
cat > "$T/dirtex.json" <<EOF
{"textures": {"d": {"type": "image", "file": "dir.png"}}, "objects": []}
EOF
expect dir-texture "directory" render "$T/dirtex.json" --size 4x4 -o "$T/o.png"

echo "scene including itself: skipped (scene files have no includes)"
[ ! -e "$T/o.png" ] || { echo "FAIL: a refused run left $T/o.png"; fail=$((fail + 1)); }
if [ "$fail" != 0 ]; then
    echo "test_hostile: $fail FAILED"
    exit 1
fi
echo "test_hostile: all passed"
