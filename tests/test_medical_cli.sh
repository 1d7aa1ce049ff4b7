#!/bin/sh
# test_medical_cli.sh RTRT — the command line of true values, orientation
# and time series: `info` reports a NIfTI's scaled range, matrix, axes and
# time steps; --time picks a step (and refuses one past the series, in one
# line); `bench --time-sweep --json` reports a cost per step; a scene file's
# "time" key; --origin parses. The files are made here (NIfTI-1 headers
# written field by field with python3's struct).
RTRT=${1:?usage: test_medical_cli.sh RTRT}
T=$(mktemp -d "${TMPDIR:-/tmp}/rtrt-medical.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT INT TERM
fail=0
ok() { :; }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }

python3 - "$T" <<'PY'
import math, struct, sys
t = sys.argv[1]
NX, NY, NZ = 24, 20, 16
def blob(x, y, z, k):
    return 150 * math.exp(-(((x - 9 - 2 * k) / 5.0) ** 2 + ((y - 9) / 4.0) ** 2 + ((z - 7) / 3.5) ** 2))
def nifti1(path, steps, slope, inter, sform=None):
    h = bytearray(348)
    ndim = 4 if steps > 1 else 3
    struct.pack_into("<i", h, 0, 348)
    struct.pack_into("<8h", h, 40, ndim, NX, NY, NZ, steps, 1, 1, 1)
    struct.pack_into("<hh", h, 70, 4, 16)                 # int16
    struct.pack_into("<8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into("<fff", h, 108, 352, slope, inter)   # vox_offset, scl_slope, scl_inter
    if sform:
        struct.pack_into("<h", h, 254, 1)                 # sform_code
        struct.pack_into("<12f", h, 280, *sform)
    h[344:348] = b"n+1\0"
    data = b"".join(struct.pack("<h", int(round(blob(x, y, z, k))))
                    for k in range(steps) for z in range(NZ) for y in range(NY) for x in range(NX))
    open(path, "wb").write(bytes(h) + b"\0" * 4 + data)
nifti1(t + "/series.nii", 3, 0, 0)
nifti1(t + "/scaled.nii", 1, 2, -1000, [-1, 0, 0, 30, 0, 1, 0, -10, 0, 0, 1.5, 5])
PY

# info: steps, the true range, the matrix and axes
"$RTRT" info --json "$T/series.nii" > "$T/i.json" 2>"$T/err" || bad "info series: $(cat "$T/err")"
python3 - "$T/i.json" <<'PY' || bad "info --json of the 4-D file: steps"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["steps"] == 3, j
assert j["axes"] == "RAS" and j["world_space"] == "RAS", j
PY
"$RTRT" info --json "$T/scaled.nii" > "$T/s.json" 2>"$T/err" || bad "info scaled: $(cat "$T/err")"
python3 - "$T/s.json" <<'PY' || bad "info --json of the scaled file: range, matrix"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["value_scale"] == [2, -1000], j["value_scale"]
assert j["min"] == -1000 and -800 <= j["max"] <= -690, (j["min"], j["max"])  # stored 0..150
assert j["matrix"][0] == [-1, 0, 0, 30] and j["matrix"][2] == [0, 0, 1.5, 5], j["matrix"]
assert j["axes"] == "LAS", j["axes"]
assert -1000 < j["volume_styles"][0]["iso"][0] < -690, j["volume_styles"]
PY
"$RTRT" info "$T/scaled.nii" | grep -q "true value = 2 \* stored - 1000" || bad "info text: no value scale line"
"$RTRT" info "$T/scaled.nii" | grep -q "axes LAS" || bad "info text: no axes code"

# --time: each step its own image; past the series, one line and exit 2
for k in 0 1 2; do
    "$RTRT" render "$T/series.nii" --time $k --iso 60.5 --size 64x48 --threads 2 --quiet -o "$T/t$k.png" 2>"$T/err" ||
        bad "render --time $k: $(cat "$T/err")"
done
cmp -s "$T/t0.png" "$T/t1.png" && bad "--time 0 and 1 gave one image"
cmp -s "$T/t1.png" "$T/t2.png" && bad "--time 1 and 2 gave one image"
"$RTRT" render "$T/series.nii" --time 3 --size 8x8 -o "$T/x.png" 2>"$T/err"
rc=$?
[ "$rc" = 2 ] && [ "$(wc -l < "$T/err")" = 1 ] && grep -q "3 time steps" "$T/err" && [ ! -e "$T/x.png" ] ||
    bad "--time past the series: exit $rc, '$(cat "$T/err")'"
"$RTRT" render "$T/series.nii" --time -1 --size 8x8 -o "$T/x.png" 2>/dev/null && bad "--time -1 accepted"

# a scene file's "time" picks the step too (and --time overrides it)
printf '{"objects": [{"type": "volume", "file": "series.nii", "iso": [60.5], "time": 1}]}\n' > "$T/s.json"
"$RTRT" info --json "$T/s.json" > "$T/sj" 2>"$T/err" || bad "scene with time: $(cat "$T/err")"
"$RTRT" info --json "$T/s.json" --time 2 > "$T/sj2" 2>"$T/err" || bad "scene with time, --time 2: $(cat "$T/err")"
python3 -c 'import json, sys; a, b = (json.load(open(p))["volume_styles"][0]["time"] for p in sys.argv[1:]); sys.exit(not (a == 1 and b == 2))' \
    "$T/sj" "$T/sj2" || bad "scene file time: not 1 (and 2 with --time 2)"
printf '{"objects": [{"type": "volume", "file": "series.nii", "iso": [60.5], "time": 7}]}\n' > "$T/s7.json"
"$RTRT" info "$T/s7.json" 2>"$T/err" >/dev/null && bad "scene time 7 of 3 accepted"
grep -q "s7.json:1" "$T/err" || bad "scene time 7: no file:line in '$(cat "$T/err")'"

# bench --time-sweep: one mean frame time per step
"$RTRT" bench "$T/series.nii" --time-sweep --iso 60.5 --frames 6 --warmup 0 --size 48x32 --threads 2 --json > "$T/b.json" 2>"$T/err" ||
    bad "bench --time-sweep: $(cat "$T/err")"
python3 - "$T/b.json" <<'PY' || bad "bench --time-sweep --json: no per-step costs"
import json, sys
j = json.load(open(sys.argv[1]))
ts = j["time_sweep"]
assert ts["steps"] == 3 and len(ts["step_ms"]) == 3 and all(v > 0 for v in ts["step_ms"]), ts
PY
"$RTRT" bench "$T/scaled.nii" --time-sweep --frames 2 2>"$T/err" >/dev/null && bad "--time-sweep of a 3-D file accepted"
grep -q "time steps" "$T/err" || bad "--time-sweep of a 3-D file: '$(cat "$T/err")'"

# --origin parses, and places a raw volume (three numbers, no fewer)
head -c 4096 /dev/urandom > "$T/v.raw"
"$RTRT" render "$T/v.raw" --dims 16x16x16 --origin 10,20,-5 --size 8x8 --quiet -o "$T/o.png" 2>"$T/err" || bad "--origin: $(cat "$T/err")"
"$RTRT" render "$T/v.raw" --dims 16x16x16 --origin 10,20 --size 8x8 --quiet -o "$T/o.png" 2>/dev/null && bad "--origin 10,20 accepted"

[ "$fail" = 0 ] && echo "test_medical_cli: all passed"
exit "$fail"
