#!/bin/sh
# test_scenes.sh — every shipped scene renders right after the build, as a
# user would first try it: `rtrt render scenes/NAME.json`, at a small size.
# Each must exit 0, write its image, and show a picture (many colours), not
# a blank frame. Usage: test_scenes.sh RTRT PNG_DIFF SCENES_DIR
set -u
RTRT=$1
PNGDIFF=$2
DIR=$3
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
n=0
for scene in "$DIR"/*.json; do
    n=$((n + 1))
    name=$(basename "$scene" .json)
    if ! timeout 300 "$RTRT" render "$scene" --size 96x72 --spp 1 --quiet -o "$T/$name.png" 2>"$T/err"; then
        echo "FAIL: rtrt render $scene: $(cat "$T/err")"
        fail=$((fail + 1))
        continue
    fi
    colours=$("$PNGDIFF" "$T/$name.png" | sed -n 's/.*colours \([0-9]*\).*/\1/p')
    if [ -z "$colours" ] || [ "$colours" -lt 20 ]; then
        echo "FAIL: $scene rendered only ${colours:-no} distinct colours"
        fail=$((fail + 1))
    else
        pass=$((pass + 1))
    fi
done
[ $n -ge 4 ] || { echo "FAIL: only $n scenes found in $DIR"; fail=$((fail + 1)); }
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
