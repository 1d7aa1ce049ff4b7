#!/bin/sh
# test_animation.sh — `rtrt render --camera-path`: the frames are the single
# renders of the interpolated cameras (byte for byte), the interpolation is
# the documented spline, the MP4 holds every frame, bad path files get one
# line naming the key frame and key, and the progress bar draws on a
# terminal only. Usage: test_animation.sh RTRT CASE (exit 77: skipped)
set -u
RTRT=$1
CASE=$2
SRC=$(cd "$(dirname "$0")/.." && pwd)
. "$SRC/scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }

# A path of the room: three keys, uneven in time, the last with its own fov and look.
cat >"$T/room.json" <<'EOF'
{"fps": 10, "keys": [
  {"time": 0, "eye": [2.9, 2.3, 3.3], "look": [-0.1, 1.0, -0.2]},
  {"time": 0.5, "eye": [3.5, 2.0, 1.0]},
  {"time": 0.9, "eye": [2.0, 2.6, -1.5], "fov": 45, "look": [0, 0.8, 0]}
]}
EOF

# same_as_single ANIM.json EXTRA-ARGS...: every frame of the animation the
# JSON lists equals `rtrt render` with that frame's camera (and isovalue)
same_as_single() {
    json=$1
    shift
    python3 - "$json" >"$T/cams" <<'PY' || { bad "cannot read the frames of $json"; return; }
import json, sys
j = json.load(open(sys.argv[1]))
for f in j["frames"]:
    v = lambda k: ",".join(repr(x) for x in f[k])
    iso = f" --iso {f['iso']!r}" if "iso" in f else ""
    step = f" --time {f['step']}" if "step" in f else ""
    print(f"{f['output']} --eye={v('eye')} --look={v('look')} --up={v('up')} --fov={f['fov']!r}{iso}{step}")
PY
    compared=0
    while read -r out args; do
        # shellcheck disable=SC2086
        "$RTRT" render "$@" $args --quiet -o "$T/single.png" || { bad "single render $args"; continue; }
        if cmp -s "$out" "$T/single.png"; then ok; else bad "$out is not the single render of its camera ($args)"; fi
        compared=$((compared + 1))
    done <"$T/cams"
}

case "$CASE" in
interrupt)
    # Ctrl-C in the middle of an animation: exit 130, the message says the
    # earlier frames are on disk, and they are whole (no temporary left)
    mkdir "$T/ai"
    "$RTRT" render --camera-path "$T/room.json" --frames 200 --size 256x192 --spp 4 --threads 2 \
        -o "$T/ai/f-%03d.png" 2>"$T/err" >/dev/null &
    pid=$!
    n=0
    while [ $n -lt 600 ] && [ ! -e "$T/ai/f-001.png" ]; do sleep 0.1; n=$((n + 1)); done
    kill -INT $pid
    wait $pid
    st=$?
    [ "$st" = 130 ] && ok || bad "interrupted animation: status $st, not 130"
    grep -q "interrupted by signal 2 at frame [0-9]*/200; the frames before it were written" "$T/err" && ok ||
        bad "interrupted animation said: $(cat "$T/err")"
    ls "$T/ai" | grep -q tmp && bad "a temporary file was left: $(ls "$T/ai")" || ok
    frames=$(ls "$T/ai" | grep -c '^f-[0-9]*\.png$')
    [ "$frames" -ge 2 ] && [ "$frames" -lt 200 ] && ok || bad "$frames frames on disk after the interrupt"
    ;;
series)
    # a 4-D NIfTI of 4 steps (a ball moving along x): "step" keys sweep the
    # series; each frame is the single render with --time of its step
    python3 "$SRC/tests/make_series.py" "$T/series.nii" 4 6 4
    echo '{"fps": 4, "keys": [{"time": 0, "step": 0}, {"time": 1, "step": 3}]}' >"$T/steps.json"
    mkdir "$T/st"
    "$RTRT" render "$T/series.nii" --iso 100.5 --camera-path "$T/steps.json" --size 64x48 --threads 2 \
        -o "$T/st/f-%02d.png" --json >"$T/anim.json" || bad "series animation failed"
    python3 -c 'import json,sys; print(" ".join(str(f["step"]) for f in json.load(open(sys.argv[1]))["frames"]))' \
        "$T/anim.json" >"$T/steps" || bad "no steps in the JSON"
    # 5 frames over steps 0..3: 0, 0.75, 1.5, 2.25, 3 rounded to the nearest
    [ "$(cat "$T/steps")" = "0 1 2 2 3" ] && ok || bad "steps per frame: $(cat "$T/steps"), not 0 1 2 2 3"
    same_as_single "$T/anim.json" "$T/series.nii" --iso 100.5 --size 64x48 --threads 2
    [ "$compared" = 5 ] && ok || bad "compared $compared frames, not 5"
    cmp -s "$T/st/f-00.png" "$T/st/f-04.png" && bad "the series did not move" || ok
    # a step past the series, and a step on an input without volumes
    echo '{"keys": [{"time": 0}, {"time": 1, "step": 4}]}' >"$T/past.json"
    "$RTRT" render "$T/series.nii" --camera-path "$T/past.json" --size 32x24 -o "$T/st/p-%02d.png" 2>"$T/err" &&
        bad "a step past the series was accepted" || ok
    grep -q '"step" 4, but the series has 4 steps (0..3)' "$T/err" && ok || bad "past the series: $(cat "$T/err")"
    "$RTRT" render --camera-path "$T/past.json" --size 32x24 -o "$T/st/q-%02d.png" 2>"$T/err" &&
        bad "a step on the room was accepted" || ok
    grep -q 'set "step", but the built-in room has no volume' "$T/err" && ok || bad "no volume: $(cat "$T/err")"
    ;;
frames)
    # 10 frames of the room: the JSON lists them, each is its single render
    mkdir "$T/fr"
    "$RTRT" render --camera-path "$T/room.json" --frames 10 --size 64x48 --threads 2 -o "$T/fr/f-%03d.png" --json >"$T/anim.json" ||
        bad "animation failed"
    [ "$(ls "$T/fr" | wc -l)" -eq 10 ] && [ -f "$T/fr/f-009.png" ] && ok || bad "not 10 frames f-000..f-009: $(ls "$T/fr")"
    ls "$T/fr" | grep -q tmp && bad "a temporary file was left: $(ls "$T/fr")" || ok
    same_as_single "$T/anim.json" --size 64x48 --threads 2
    [ "$compared" = 10 ] && ok || bad "compared $compared frames, not 10"
    cmp -s "$T/fr/f-000.png" "$T/fr/f-005.png" && bad "the camera did not move" || ok
    # the cameras are the documented curve: through the keys, Catmull-Rom by
    # time between them (tangents from the neighbours), up/fov linear
    python3 - "$T/room.json" "$T/anim.json" <<'PY' && ok || bad "interpolated cameras"
import json, sys
path, anim = (json.load(open(p)) for p in sys.argv[1:3])
keys = path["keys"]
prev = {"up": [0, 1, 0], "fov": 55.0}  # what the first key leaves out is the room's camera; later keys keep the previous
for k in keys:
    for name in ("eye", "look", "up", "fov"):
        k.setdefault(name, prev.get(name))
    prev = k
ts = [k["time"] for k in keys]
def at(t, name):
    i = 0
    while i + 2 < len(keys) and t >= ts[i + 1]:
        i += 1
    h, u = ts[i + 1] - ts[i], (t - ts[i]) / (ts[i + 1] - ts[i])
    def tan(j, c):
        a, b = max(j - 1, 0), min(j + 1, len(keys) - 1)
        return (keys[b][name][c] - keys[a][name][c]) / (ts[b] - ts[a])
    out = []
    for c in range(3):
        p0, p1 = keys[i][name][c], keys[i + 1][name][c]
        h00, h10, h01, h11 = 2*u**3 - 3*u**2 + 1, u**3 - 2*u**2 + u, -2*u**3 + 3*u**2, u**3 - u**2
        out.append(h00 * p0 + h10 * h * tan(i, c) + h01 * p1 + h11 * h * tan(i + 1, c))
    return out, keys[i]["fov"] + (keys[i + 1]["fov"] - keys[i]["fov"]) * u
frames = anim["frames"]
assert len(frames) == 10 and [f["index"] for f in frames] == list(range(10))
for f in frames:
    want_t = 0.9 * f["index"] / 9
    assert abs(f["time"] - want_t) < 1e-6, (f["index"], f["time"])
    for name in ("eye", "look"):
        want, fov = at(want_t, name)
        assert max(abs(a - b) for a, b in zip(want, f[name])) < 1e-5, (f["index"], name, want, f[name])
    assert abs(fov - f["fov"]) < 1e-4, (f["index"], fov, f["fov"])
# frame 5 is at t = 0.5: exactly key 2; frame 9 the last key
assert frames[5]["eye"] == [3.5, 2.0, 1.0], frames[5]["eye"]
assert max(abs(a - b) for a, b in zip(frames[9]["eye"], [2.0, 2.6, -1.5])) < 1e-6, frames[9]["eye"]
PY
    # linear interpolation: the midpoint of a segment is the mean of its keys
    sed 's/"fps": 10,/"fps": 10, "interpolation": "linear",/' "$T/room.json" >"$T/lin.json"
    "$RTRT" render --camera-path "$T/lin.json" --frames 10 --size 16x16 --threads 1 -o "$T/fr/l-%d.ppm" --json >"$T/lin.out" ||
        bad "linear animation"
    python3 -c '
import json, sys
f = json.load(open(sys.argv[1]))["frames"]
t = f[2]["time"]; u = t / 0.5   # key 0 (t 0) to key 1 (t 0.5)
want = [a + (b - a) * u for a, b in zip([2.9, 2.3, 3.3], [3.5, 2.0, 1.0])]
assert max(abs(a - b) for a, b in zip(want, f[2]["eye"])) < 1e-5, (want, f[2]["eye"])' "$T/lin.out" && ok || bad "linear interpolation"
    ;;
scene_path)
    # the shipped example: a scene file's volume, its isovalue swept by the path
    [ -f "$CH2" ] || { echo "skipped: $CH2 not installed (Debian: mricron-data)"; exit 77; }
    S="$SRC/scenes"
    "$RTRT" render "$S/mri-on-table.json" --camera-path "$S/paths/mri-on-table-orbit.json" --frames 4 --size 80x60 \
        --spp 1 --threads 2 -o "$T/m-%d.png" --json >"$T/m.json" || bad "the example path"
    same_as_single "$T/m.json" "$S/mri-on-table.json" --size 80x60 --spp 1 --threads 2
    [ "$compared" = 4 ] && ok || bad "compared $compared frames, not 4"
    python3 -c '
import json, sys
f = json.load(open(sys.argv[1]))["frames"]
assert [round(x["iso"], 3) for x in f] == [40.5, 70.0, 70.0, 40.5], [x["iso"] for x in f]' "$T/m.json" && ok || bad "isovalues along the path"
    # a volume alone: its key light follows the camera, so frames are still single renders
    if [ -f "$MRI" ]; then
        printf '{"keys": [{"frame": 0, "iso": 60}, {"frame": 3, "eye": [600, 200, 300], "iso": 90}]}' >"$T/v.json"
        "$RTRT" render "$MRI" --dims 256x256x109 --camera-path "$T/v.json" --size 48x48 --threads 2 -o "$T/v-%02d.png" \
            --json >"$T/v.out" || bad "volume animation"
        same_as_single "$T/v.out" "$MRI" --dims 256x256x109 --size 48x48 --threads 2
        [ "$compared" = 4 ] && ok || bad "volume: compared $compared frames, not 4 (frame keys at 24 fps: 0..3)"
    fi
    ;;
mp4)
    command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null ||
        { echo "skipped: ffmpeg not installed (Debian: ffmpeg)"; exit 77; }
    "$RTRT" render --camera-path "$T/room.json" --frames 10 --size 64x48 --threads 2 -o "$T/a.mp4" --quiet || bad "mp4"
    got=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,width,height \
        -of csv=p=0 "$T/a.mp4")
    [ "$got" = "64,48,10" ] && ok || bad "ffprobe: '$got', want 64,48,10 (width, height, frames)"
    ls "$T" | grep -q tmp && bad "a temporary file was left: $(ls "$T")" || ok
    # an odd size is padded to even (yuv420p), all frames still there
    "$RTRT" render --camera-path "$T/room.json" --frames 3 --size 33x21 --threads 2 -o "$T/b.mp4" --quiet || bad "odd mp4"
    got=$(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=nb_read_frames,width,height \
        -of csv=p=0 "$T/b.mp4")
    [ "$got" = "34,22,3" ] && ok || bad "odd size: ffprobe '$got'"
    # no ffmpeg on PATH: one line, no file
    PATH=/nonexistent "$RTRT" render --camera-path "$T/room.json" -o "$T/c.mp4" 2>"$T/err"
    st=$?
    [ "$st" = 1 ] && grep -q "ffmpeg is not on PATH" "$T/err" && [ "$(wc -l <"$T/err")" = 1 ] && [ ! -e "$T/c.mp4" ] && ok ||
        bad "missing ffmpeg: status $st: $(cat "$T/err")"
    # ffmpeg failing (a fake one that exits 3 at once): its status reported, no file
    mkdir "$T/bin"
    printf '#!/bin/sh\nexit 3\n' >"$T/bin/ffmpeg"
    chmod +x "$T/bin/ffmpeg"
    PATH="$T/bin:$PATH" "$RTRT" render --camera-path "$T/room.json" --frames 5 --size 64x48 -o "$T/d.mp4" 2>"$T/err"
    st=$?
    [ "$st" = 1 ] && grep -q "ffmpeg" "$T/err" && [ ! -e "$T/d.mp4" ] && ! ls "$T" | grep -q tmp && ok ||
        bad "failing ffmpeg: status $st: $(cat "$T/err"); files: $(ls "$T")"
    ;;
errors)
    # expect STATUS "message" PATH-TEXT [args]: one line, that status, no frame written
    expect() {
        want=$1 msg=$2 text=$3
        shift 3
        printf '%s' "$text" >"$T/p.json"
        "$RTRT" render --camera-path "$T/p.json" --size 8x8 -o "$T/e-%d.png" "$@" >"$T/out" 2>"$T/err"
        st=$?
        if [ "$st" = "$want" ] && grep -qF -- "$msg" "$T/err" && [ "$(wc -l <"$T/err")" = 1 ] && ! ls "$T" | grep -q '^e-'; then
            ok
        else
            bad "path '$text' $*: status $st (want $want), stderr: $(cat "$T/err") (want '$msg'); files: $(ls "$T" | tr '\n' ' ')"
        fi
    }
    expect 1 "p.json:3: invalid JSON" '{"keys": [
  {"time": 0},
  {"time": 1,,}]}'
    expect 1 'key frame 2 (keys[1]): unknown key "eyes"' '{"keys": [{"time": 0}, {"time": 1, "eyes": [1, 2, 3]}]}'
    expect 1 'key frame 2 (keys[1]): "eye" must be an array of 3 finite numbers' '{"keys": [{"time": 0}, {"time": 1, "eye": [1, 2]}]}'
    expect 1 'key frame 3 (keys[2]): its time 1 is not after' '{"keys": [{"time": 0}, {"time": 1}, {"time": 1}]}'
    expect 1 'key frame 1 (keys[0]): needs "time"' '{"keys": [{"eye": [1, 2, 3]}]}'
    expect 1 'key frame 1 (keys[0]): "fov" must be in (0, 180)' '{"keys": [{"time": 0, "fov": 0}]}'
    expect 1 'key frame 1 (keys[0]): "time"' '{"keys": [{"time": "soon"}]}'
    expect 1 '"keys" must be an array of 1 to' '{"keys": []}'
    expect 1 'unknown key "key"' '{"key": []}'
    expect 1 '"interpolation" must be' '{"interpolation": "cubic", "keys": [{"time": 0}]}'
    expect 1 'has no volume' '{"keys": [{"time": 0, "iso": 3}]}'
    expect 1 'the camera cannot frame' '{"keys": [{"time": 0, "eye": [0, 1, 0], "look": [0, 1, 0]}]}'
    expect 2 'a frame pattern with one %d' '{"keys": [{"time": 0}]}' -o "$T/e.png"
    expect 2 'a frame pattern with one %d' '{"keys": [{"time": 0}]}' -o "$T/e-%d-%d.png"
    expect 2 'not -' '{"keys": [{"time": 0}]}' -o -
    expect 2 'must end in .png, .ppm or .exr' '{"keys": [{"time": 0}]}' -o "$T/e-%d.jpg"
    for opt in "--fps 3" "--frames 3"; do
        # shellcheck disable=SC2086
        "$RTRT" render $opt -o "$T/x.png" 2>"$T/err"
        [ $? = 2 ] && grep -q "go with --camera-path" "$T/err" && ok || bad "$opt without a path: $(cat "$T/err")"
    done
    "$RTRT" render --camera-path "$T/missing.json" -o "$T/e-%d.png" 2>"$T/err"
    [ $? = 1 ] && grep -q "missing.json" "$T/err" && ok || bad "missing path file: $(cat "$T/err")"
    ;;
progress)
    command -v script >/dev/null || { echo "skipped: no script(1) (Debian: bsdutils)"; exit 77; }
    # on a terminal (script's pty): a bar with a percentage and an ETA, erased at the end
    RTRT_PROGRESS_DELAY_MS=0 script -qec "'$RTRT' render --size 160x120 --spp 8 --threads 2 -o '$T/p.png'" /dev/null >"$T/tty" ||
        bad "render under script"
    grep -q 'rtrt render: \[[#.]*\] *[0-9.]* %  ETA [0-9:-]*' "$T/tty" && ok || bad "no bar on the terminal: $(od -c "$T/tty" | head -5)"
    # the last bar is erased (CR, ESC[K) before the summary line
    python3 -c '
import sys
t = open(sys.argv[1], "rb").read()
end = t.rfind(b"\r\x1b[K")
assert end >= 0 and t.rfind(b"ETA") < end, "bar not erased"
assert t[end + 4:].lstrip(b"\r").startswith(b"rtrt render: 160x120"), t[end:end + 60]' "$T/tty" && ok || bad "bar not erased before the summary"
    # an animation: frame k/N
    RTRT_PROGRESS_DELAY_MS=0 script -qec "'$RTRT' render --camera-path '$T/room.json' --frames 3 --size 64x48 --threads 2 -o '$T/a-%d.png'" /dev/null >"$T/tty" ||
        bad "animation under script"
    grep -q 'frame [1-3]/3  ETA' "$T/tty" && ok || bad "no frame k/N in the animation's bar: $(od -c "$T/tty" | head -5)"
    # a volume load draws its own bar
    if [ -f "$MRI" ]; then
        RTRT_PROGRESS_DELAY_MS=0 script -qec "'$RTRT' render '$MRI' --dims 256x256x109 --size 32x32 -o '$T/v.png'" /dev/null >"$T/tty"
        grep -q 'rtrt render: loading brain.256x256x109: \[' "$T/tty" && ok || bad "no bar for the volume load: $(od -c "$T/tty" | head -5)"
    fi
    # not a terminal, or --json, or --quiet: nothing
    RTRT_PROGRESS_DELAY_MS=0 "$RTRT" render --size 160x120 --spp 8 --threads 2 -o "$T/p.png" 2>"$T/err" >/dev/null
    [ ! -s "$T/err" ] && ok || bad "stderr not a terminal, yet: $(od -c "$T/err" | head -3)"
    RTRT_PROGRESS_DELAY_MS=0 script -qec "'$RTRT' render --size 64x48 --spp 4 --threads 2 --json -o '$T/p.png'" /dev/null >"$T/tty"
    grep -q 'ETA' "$T/tty" && bad "a bar with --json" || ok
    ;;
*)
    echo "unknown case $CASE" >&2
    exit 2
    ;;
esac
echo "animation $CASE: $pass passed, $fail failed"
[ "$fail" = 0 ]
