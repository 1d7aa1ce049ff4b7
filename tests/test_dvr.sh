#!/bin/sh
# test_dvr.sh — DVR, slices, colour maps and camera presets from the command
# line and scene files: one-line messages naming the option, the file and
# line or the key; renders that complete and draw something. Usage:
# test_dvr.sh RTRT PNG_DIFF
set -u
RTRT=$1
PNG_DIFF=$2
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
expect_status() { # expect_status STATUS "message part" args...
    want=$1; msg=$2; shift 2
    "$RTRT" "$@" >"$T/out" 2>"$T/err"
    st=$?
    if [ "$st" = "$want" ]; then pass=$((pass + 1)); else echo "FAIL: rtrt $* (status $st, expected $want)"; cat "$T/err"; fail=$((fail + 1)); fi
    if [ -n "$msg" ] && ! grep -q -- "$msg" "$T/err"; then
        echo "FAIL: rtrt $*: stderr lacks '$msg':"; cat "$T/err"; fail=$((fail + 1))
    fi
    if [ "$want" != 0 ] && [ "$(wc -l <"$T/err")" -gt 1 ]; then
        echo "FAIL: rtrt $*: message is more than one line:"; cat "$T/err"; fail=$((fail + 1))
    fi
}
MRIV="$MRI --dims 256x256x109"
# bad presets list the good ones; bad files name file:line or the key
expect_status 2 "ct-bone, ct-muscle, mr-default, ramp" render $MRIV --dvr --tf bone -o "$T/a.png"
printf '[{"RGBPoints": [0, 0, 0, 0,\n 10, 1, 1]' >"$T/bad.json"
expect_status 1 "bad.json:2" render $MRIV --dvr --tf "$T/bad.json" -o "$T/a.png"
printf '{"RGBPoints": [0, 0, 0, 0], "Points": [0, 2, 0.5, 0]}' >"$T/bad2.json"
expect_status 1 "bad2.json: Points" render $MRIV --dvr --tf "$T/bad2.json" -o "$T/a.png"
expect_status 1 "cannot open" render $MRIV --dvr --tf "$T/none.json" -o "$T/a.png"
[ ! -e "$T/a.png" ] && pass=$((pass + 1)) || { echo "FAIL: a refused run left an image"; fail=$((fail + 1)); }
expect_status 2 "exclude each other" render $MRIV --dvr --mip -o "$T/a.png"
expect_status 2 "exclude each other" render $MRIV --slice z=0.5 --iso 40 -o "$T/a.png"
expect_status 2 "--slice" render $MRIV --slice w=0.5 -o "$T/a.png"
expect_status 2 "--slice-plane" render $MRIV --slice-plane 0,0,0,4 -o "$T/a.png"
expect_status 2 "--colormap" render $MRIV --mip --colormap jet -o "$T/a.png"
expect_status 2 "--view" render $MRIV --view top -o "$T/a.png"
expect_status 2 "--step" render $MRIV --dvr --step 0 -o "$T/a.png"
expect_status 2 "need a volume" render --dvr -o "$T/a.png"
# renders: a DVR, a slice, a coloured MIP, each with something on it
expect_status 0 "" render $MRIV --dvr --tf mr-default --size 96x96 -o "$T/dvr.png"
expect_status 0 "" render $MRIV --slice z=0.5 --colormap viridis --view axial --ortho --size 96x96 -o "$T/slice.png"
expect_status 0 "" render $MRIV --mip --colormap inferno --size 96x96 -o "$T/mip.png"
expect_status 0 "" render $MRIV --size 96x96 -o "$T/black.png" --mip --window 254,255
for f in dvr slice mip; do
    # far from a (nearly) black frame of the same size
    "$PNG_DIFF" "$T/$f.png" "$T/black.png" >"$T/d" 2>&1
    if awk '{ for (i = 1; i < NF; i++) v[$i] = $(i + 1); exit !(v["diff"] + 0 > 5) }' "$T/d"; then
        pass=$((pass + 1)); else echo "FAIL: $f.png is nearly empty: $(cat "$T/d")"; fail=$((fail + 1)); fi
done
# info says what each volume shows
expect_status 0 "" info $MRIV --dvr --tf ct-bone --json
grep -q '"mode": "dvr"' "$T/out" && pass=$((pass + 1)) || { echo "FAIL: info --json: $(cat "$T/out")"; fail=$((fail + 1)); }
# scene files: dvr with a preset and a file next to the scene, a slice, an ortho camera; bad keys name file:line
cp "$MRI" "$T/brain.raw"
printf '[{"Name": "t", "RGBPoints": [0, 0, 0, 0, 255, 1, 0.8, 0.6], "Points": [30, 0, 0.5, 0, 200, 0.4, 0.5, 0]}]' >"$T/tf.json"
cat >"$T/s.json" <<JSON
{"camera": {"eye": [128, 128, 600], "look": [128, 128, 54], "up": [0, -1, 0], "ortho": true, "ortho_height": 300},
 "render": {"size": [64, 64]},
 "objects": [
  {"type": "volume", "file": "brain.raw", "dims": [256, 256, 109], "dvr": true, "tf": "tf.json", "step": 0.7, "tf_shift": 5},
  {"type": "volume", "file": "brain.raw", "dims": [256, 256, 109], "origin": [300, 0, 0], "slice": [0, 0, 1, 54], "colormap": "coolwarm"}]}
JSON
expect_status 0 "" render "$T/s.json" -o "$T/scene.png"
expect_status 0 "" info "$T/s.json"
grep -q "DVR" "$T/out" && grep -q "slice" "$T/out" && pass=$((pass + 1)) || { echo "FAIL: info: $(cat "$T/out")"; fail=$((fail + 1)); }
sed 's/"tf": "tf.json"/"tf": "nope"/' "$T/s.json" >"$T/s2.json"
expect_status 1 "s2.json:4: 'tf'" render "$T/s2.json" -o "$T/a.png"
sed 's/"colormap": "coolwarm"/"colormap": "jet"/' "$T/s.json" >"$T/s3.json"
expect_status 1 "s3.json:5: 'colormap'" render "$T/s3.json" -o "$T/a.png"
sed 's/"slice": \[0, 0, 1, 54\]/"slice": [0, 0, 1, 54], "mip": true/' "$T/s.json" >"$T/s4.json"
expect_status 1 "exclude each other" render "$T/s4.json" -o "$T/a.png"
echo "test_dvr.sh: $pass passed, $fail failed"
[ "$fail" = 0 ]
