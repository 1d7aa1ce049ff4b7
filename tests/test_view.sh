#!/bin/sh
# test_view.sh — the viewer driven like a person would: a real window on a
# virtual X display (Xvfb), real key presses and mouse drags (xdotool),
# screenshots through rtrt's own `p` key, assertions on the pictures.
# Usage: test_view.sh RTRT PNG_DIFF CASE
set -u
abspath() { (cd "$(dirname "$1")" && echo "$(pwd)/$(basename "$1")"); }
RTRT=$(abspath "$1")
PNGDIFF=$(abspath "$2")
CASE=$3
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
fail=0
pass=0
XPID=""
VPID=""
cleanup() {
    [ -n "$VPID" ] && kill "$VPID" 2>/dev/null
    [ -n "$XPID" ] && kill "$XPID" 2>/dev/null
    rm -rf "$T"
}
trap cleanup EXIT
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }

. "$(dirname "$0")/xvfb.sh"
xvfb_start || exit 1

start_view() { # start_view args...: runs rtrt view in $T, sets VPID and WID
    rm -f "$T/window-id"
    (cd "$T" && RTRT_VIEW_WINDOW_FILE="$T/window-id" exec "$RTRT" view "$@" >"$T/view.out" 2>"$T/view.err") &
    VPID=$!
    WID=""
    t0=$(date +%s)
    # the viewer names its window in $T/window-id (RTRT_VIEW_WINDOW_FILE);
    # a search of the window tree is the fallback, and slow on a loaded machine
    n=0
    while [ $(($(date +%s) - t0)) -lt 60 ] && [ -z "$WID" ]; do
        [ -s "$T/window-id" ] && WID=$(cat "$T/window-id")
        n=$((n + 1))
        [ -z "$WID" ] && [ $((n % 20)) -eq 0 ] && WID=$(xdotool search --pid $VPID --name '^rtrt' 2>/dev/null | head -1)
        [ -z "$WID" ] && sleep 0.1
    done
    if [ -z "$WID" ]; then
        # nothing below can work without the window: stop here rather than
        # drive an absent one (xdotool waits on it) into ctest's limit
        bad "no window for rtrt view $* within 60 s (the viewer has $(kill -0 $VPID 2>/dev/null && echo "not exited" || echo exited)): $(cat "$T/view.err")"
        if kill -0 $VPID 2>/dev/null && command -v gdb >/dev/null; then
            echo "where the viewer is (gdb):"
            timeout 60 gdb -p $VPID -batch -ex "thread apply all bt 12" 2>/dev/null | grep -E '^(#|Thread)' | head -80
        fi
        kill -9 $VPID 2>/dev/null
        VPID=""
        echo "view $CASE: $pass passed, $fail failed"
        exit 1
    fi
    sleep 0.8
    # the file's name wins over a search's: SDL may replace the window it
    # first made when it creates the renderer (a new X id), and a search in
    # that gap finds the one about to go (BadWindow on the next key)
    [ -s "$T/window-id" ] && WID=$(cat "$T/window-id")
}
key() { xdotool key --window "$WID" "$@"; sleep 0.3; }
shot() { # shot NAME: presses p and renames the newest screenshot to NAME
    # whole screenshots only: a NAME.png.tmp-PID is one still being written
    before=$(ls "$T" | grep -c '^rtrt-screenshot-[0-9]*\.png$' || true)
    key p
    i=0
    while [ $i -lt 300 ] && [ "$(ls "$T" | grep -c '^rtrt-screenshot-[0-9]*\.png$' || true)" = "$before" ]; do sleep 0.1; i=$((i + 1)); done
    last=$(ls "$T" | grep '^rtrt-screenshot-[0-9]*\.png$' | sort | tail -1)
    if [ -n "$last" ]; then mv "$T/$last" "$T/$1"; else bad "no screenshot for $1"; fi
}
drag() { # drag BUTTON DX DY
    xdotool mousemove --window "$WID" 150 120 mousedown "$1" mousemove --window "$WID" $((150 + $2)) $((120 + $3)) mouseup "$1"
    sleep 0.8
}
colours() { "$PNGDIFF" "$1" | sed 's/.*colours \([0-9]*\).*/\1/'; }
differs() { # differs A B: mean difference above 0.5 per channel
    d=$("$PNGDIFF" "$1" "$2" | sed 's/.*diff \([0-9.]*\).*/\1/')
    awk -v d="$d" 'BEGIN { exit !(d > 0.5) }'
}
# grab WID OUT.png: what the window shows on the X server (XGetImage
# through libX11 with python3's ctypes; no X tool needed), written as PNG
cat >"$T/grab.py" <<'PY'
import ctypes, ctypes.util, struct, sys, zlib
x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
x.XOpenDisplay.restype = ctypes.c_void_p
x.XOpenDisplay.argtypes = [ctypes.c_char_p]
d = x.XOpenDisplay(None)
if not d:
    sys.exit("grab: cannot open the display")
class Attr(ctypes.Structure):  # the start of XWindowAttributes, room for the rest
    _fields_ = [("x", ctypes.c_int), ("y", ctypes.c_int), ("width", ctypes.c_int), ("height", ctypes.c_int),
                ("border", ctypes.c_int), ("depth", ctypes.c_int), ("rest", ctypes.c_char * 512)]
class Img(ctypes.Structure):  # the start of XImage
    _fields_ = [("width", ctypes.c_int), ("height", ctypes.c_int), ("xoffset", ctypes.c_int), ("format", ctypes.c_int),
                ("data", ctypes.POINTER(ctypes.c_ubyte)), ("byte_order", ctypes.c_int), ("unit", ctypes.c_int),
                ("bit_order", ctypes.c_int), ("pad", ctypes.c_int), ("depth", ctypes.c_int), ("bpl", ctypes.c_int),
                ("bpp", ctypes.c_int), ("rmask", ctypes.c_ulong), ("gmask", ctypes.c_ulong), ("bmask", ctypes.c_ulong)]
x.XGetWindowAttributes.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.POINTER(Attr)]
x.XGetImage.restype = ctypes.POINTER(Img)
x.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_int, ctypes.c_uint, ctypes.c_uint,
                        ctypes.c_ulong, ctypes.c_int]
a = Attr()
if not x.XGetWindowAttributes(d, int(sys.argv[1]), ctypes.byref(a)):
    sys.exit("grab: no such window")
ip = x.XGetImage(d, int(sys.argv[1]), 0, 0, a.width, a.height, 0xFFFFFFFF, 2)  # ZPixmap
if not ip:
    sys.exit("grab: XGetImage failed")
im = ip.contents
if im.bpp != 32 or im.byte_order != 0 or (im.rmask, im.gmask, im.bmask) != (0xFF0000, 0xFF00, 0xFF):
    sys.exit("grab: unexpected pixel layout (%d bpp, order %d)" % (im.bpp, im.byte_order))
raw = ctypes.string_at(im.data, im.bpl * im.height)
rows = b"".join(b"\0" + bytes(v for px in range(im.width) for v in (raw[y * im.bpl + 4 * px + 2],
                raw[y * im.bpl + 4 * px + 1], raw[y * im.bpl + 4 * px])) for y in range(im.height))
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
with open(sys.argv[2], "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", im.width, im.height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
PY
grab() { python3 "$T/grab.py" "$WID" "$T/$1" 2>"$T/grab.err" || bad "cannot grab the window: $(cat "$T/grab.err")"; }
# close_window WID: what a window manager's close button sends (WM_DELETE_WINDOW;
# Xvfb has no window manager, xdotool's windowclose destroys the window instead)
cat >"$T/close.py" <<'PY'
import ctypes, ctypes.util, sys
x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
x.XOpenDisplay.restype = ctypes.c_void_p
x.XOpenDisplay.argtypes = [ctypes.c_char_p]
x.XInternAtom.restype = ctypes.c_ulong
x.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
x.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.c_void_p]
x.XSync.argtypes = [ctypes.c_void_p, ctypes.c_int]
class Msg(ctypes.Structure):  # XClientMessageEvent, padded to an XEvent
    _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int), ("display", ctypes.c_void_p),
                ("window", ctypes.c_ulong), ("message_type", ctypes.c_ulong), ("format", ctypes.c_int),
                ("l", ctypes.c_long * 5), ("pad", ctypes.c_char * 96)]
d = x.XOpenDisplay(None)
if not d:
    sys.exit("close: cannot open the display")
m = Msg(type=33, window=int(sys.argv[1]), message_type=x.XInternAtom(d, b"WM_PROTOCOLS", 0), format=32)  # ClientMessage
m.l[0] = x.XInternAtom(d, b"WM_DELETE_WINDOW", 0)
x.XSendEvent(d, m.window, 0, 0, ctypes.byref(m))
x.XSync(d, 0)
PY
# run_view SECONDS args...: rtrt view in $T, output in $T/out and $T/err,
# killed after SECONDS (a hang is reported as one, naming the command, and
# does not run into ctest's limit); returns rtrt's status, 124 on a hang
run_view() {
    limit=$1; shift
    (cd "$T" && exec timeout -k 5 "$limit" "$RTRT" view "$@" >"$T/out" 2>"$T/err")
    st=$?
    if [ "$st" = 124 ] || [ "$st" = 137 ]; then bad "rtrt view $* did not finish in $limit s"; st=124; fi
    return $st
}
finish_view() { # finish_view: Escape, then the process must end with status 0
    # the press alone: the viewer quits on it, and a key-up sent after it
    # would go to a window already gone (xdotool's own BadWindow, noise)
    xdotool keydown --window "$WID" Escape
    i=0
    while [ $i -lt 100 ] && kill -0 $VPID 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    if kill -0 $VPID 2>/dev/null; then bad "rtrt view did not quit on Escape"; kill -9 $VPID; fi
    wait $VPID
    st=$?
    VPID=""
    [ "$st" = 0 ] && ok || { bad "rtrt view exited with $st"; cat "$T/view.err"; }
}

# repeat_word N WORD: WORD N times, for key
repeat_word() { i=0; while [ $i -lt "$1" ]; do printf '%s ' "$2"; i=$((i + 1)); done; }
# iso_keys WHAT UP_KEYS DOWN_KEYS: the isovalue keys and m (MIP) each change
# the picture (screenshots a..d), and the viewer says nothing about them
iso_keys() {
    shot a.png
    [ "$(colours "$T/a.png")" -gt 30 ] && ok || bad "$1: the first view is blank"
    # shellcheck disable=SC2086
    key $2
    sleep 0.8
    shot b.png
    differs "$T/a.png" "$T/b.png" && ok || bad "$1: the image did not change after raising the isovalue: $("$PNGDIFF" "$T/a.png" "$T/b.png")"
    # shellcheck disable=SC2086
    key $3
    sleep 0.8
    shot c.png
    differs "$T/b.png" "$T/c.png" && ok || bad "$1: the keys lowering the isovalue did nothing"
    key m
    sleep 0.8
    shot d.png
    differs "$T/c.png" "$T/d.png" && ok || bad "$1: m (MIP) did not change the image"
    grep -q "iso\|volume" "$T/view.err" && bad "$1: errors: $(cat "$T/view.err")" || ok
}
case $CASE in
room)
    start_view --size 320x240 --threads 2
    shot a.png
    [ "$(colours "$T/a.png")" -gt 50 ] && ok || bad "first view is blank ($(colours "$T/a.png") colours)"
    drag 1 25 6
    shot b.png
    differs "$T/a.png" "$T/b.png" && ok || bad "the image did not change after an orbit"
    drag 3 0 -30
    shot c.png
    differs "$T/b.png" "$T/c.png" && ok || bad "the image did not change after a zoom"
    key w w
    shot d.png
    differs "$T/c.png" "$T/d.png" && ok || bad "W did not fly"
    key r
    sleep 1.5
    shot e.png
    # back home: the accumulated image of the first view
    [ "$(colours "$T/e.png")" -gt 50 ] && ok || bad "reset view is blank"
    # h shows the key overlay: drawn on the window, never into a screenshot
    grab we.png
    key h
    sleep 0.5
    grab wf.png
    shot f.png
    differs "$T/we.png" "$T/wf.png" && ok || bad "h drew no overlay on the window: $("$PNGDIFF" "$T/we.png" "$T/wf.png")"
    differs "$T/e.png" "$T/f.png" && bad "the overlay got into the screenshot: $("$PNGDIFF" "$T/e.png" "$T/f.png")" || ok
    # the window shows the rendered image itself (1:1 at this size) when the overlay is off
    differs "$T/e.png" "$T/we.png" && bad "the window is not the screenshot's image: $("$PNGDIFF" "$T/e.png" "$T/we.png")" || ok
    key h
    xdotool windowsize "$WID" 300 200
    sleep 1
    shot g.png
    "$PNGDIFF" "$T/g.png" | grep -q "size 300x200" && ok || bad "resize: $("$PNGDIFF" "$T/g.png")"
    key bracketleft
    key c
    shot h.png
    [ "$(colours "$T/h.png")" -gt 50 ] && ok || bad "blank after changing threads and schedule"
    finish_view
    ;;
volume)
    start_view "$MRI" --dims 256x256x109 --iso 50.5 --size 256x256
    # up by = (the unshifted key: plus is shift + = on this keymap, a tenth of a step each)
    iso_keys "volume" "$(repeat_word 20 equal)" "$(repeat_word 10 minus) KP_Subtract KP_Subtract plus"
    key m x
    shot e.png
    [ "$(colours "$T/e.png")" -gt 30 ] && ok || bad "blank after toggling shadows"
    finish_view
    ;;
dvr)
    # DVR keys: j/k move the opacity ramp, m goes on to the slice, o toggles ortho
    start_view "$MRI" --dims 256x256x109 --dvr --tf mr-default --size 160x160
    shot a.png
    [ "$(colours "$T/a.png")" -gt 30 ] && ok || bad "DVR view is blank"
    key k k k k k k k k k k
    shot b.png
    differs "$T/a.png" "$T/b.png" && ok || bad "k (opacity ramp up) did not change the DVR image"
    key m
    shot c.png
    differs "$T/b.png" "$T/c.png" && ok || bad "m (DVR -> slice) did not change the image"
    key o
    shot d.png
    differs "$T/c.png" "$T/d.png" && ok || bad "o (orthographic) did not change the image"
    finish_view
    ;;
series)
    # a 4-D NIfTI of 3 steps (a ball moving along x): . and , step through
    # it, space plays it; every step its own picture
    python3 "$(dirname "$0")/make_series.py" "$T/series.nii" 3 7 5
    start_view "$T/series.nii" --iso 100.5 --size 160x120
    shot a.png
    [ "$(colours "$T/a.png")" -gt 20 ] && ok || bad "series: the first step is blank"
    key period
    sleep 0.8
    shot b.png
    differs "$T/a.png" "$T/b.png" && ok || bad "series: . did not show the next step"
    key comma comma
    sleep 0.8
    shot c.png
    differs "$T/b.png" "$T/c.png" && ok || bad "series: , did not step back"
    key space
    sleep 1
    key space
    sleep 0.8
    shot d.png
    [ "$(colours "$T/d.png")" -gt 20 ] && ok || bad "series: blank after playing"
    [ -s "$T/view.err" ] && bad "series: errors: $(cat "$T/view.err")" || ok
    finish_view
    ;;
frameless)
    start_view --size 256x192 --frameless
    shot a.png
    [ "$(colours "$T/a.png")" -gt 50 ] && ok || bad "frameless view is blank"
    drag 1 25 6
    shot b.png
    differs "$T/a.png" "$T/b.png" && ok || bad "frameless image did not follow the orbit"
    key f
    shot c.png
    [ "$(colours "$T/c.png")" -gt 50 ] && ok || bad "framed after frameless is blank"
    key f
    finish_view
    ;;
accel)
    # --shade eyelight and, where built, --accel embree: frames finish and the
    # process leaves no thread behind (Embree's device lives for the process)
    for a in bvh $("$RTRT" info "$(dirname "$0")/../scenes/room.json" --json | grep -q '"accels_available": \[[^]]*"embree"' && echo embree); do
        for sh in full eyelight; do
            rm -f "$T/ac.png"
            run_view 60 --size 160x120 --frames 4 --accel $a --shade $sh --screenshot "$T/ac.png"
            st=$?
            [ "$st" = 0 ] && [ "$(colours "$T/ac.png")" -gt 10 ] && ok || bad "view --accel $a --shade $sh: status $st, $(cat "$T/err")"
        done
    done
    ;;
scripted)
    run_view 60 --size 200x150 --frames 5 --screenshot "$T/s.png"
    st=$?
    [ "$st" = 0 ] && ok || bad "--frames 5 exited $st: $(cat "$T/err")"
    [ "$(colours "$T/s.png")" -gt 50 ] && ok || bad "--screenshot image blank"
    grep -q "5 frames" "$T/out" && ok || bad "no frame count: $(cat "$T/out")"
    # every schedule finishes its frames (a hang fails through timeout)
    for sch in linear linear:3 fixed:1 fixed:8 static; do
        rm -f "$T/sch.png"
        run_view 30 --size 160x120 --threads 3 --schedule $sch --frames 4 --screenshot "$T/sch.png"
        st=$?
        if [ "$st" != 124 ]; then
            [ "$st" = 0 ] && [ "$(colours "$T/sch.png")" -gt 50 ] && ok || bad "view --schedule $sch: status $st, $(cat "$T/err")"
        fi
    done
    run_view 60 --size 160x120 --benchmark-camera --frames 12 --json
    grep -q '"latency_ms_mean"' "$T/out" && grep -q '"fps_median"' "$T/out" && ok || bad "benchmark camera: $(cat "$T/out" "$T/err")"
    run_view 60 --size 160x120 --benchmark-camera --frames 40 --frameless
    grep -q "first pixels" "$T/out" && ok || bad "frameless latency lines missing"
    # quitting at once, frames still in flight
    start_view --size 640x480 --spp 1
    xdotool keydown --window "$WID" Escape
    i=0
    while [ $i -lt 100 ] && kill -0 $VPID 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    kill -0 $VPID 2>/dev/null && { bad "did not quit mid-frame"; kill -9 $VPID; }
    wait $VPID; st=$?; VPID=""
    [ "$st" = 0 ] && ok || bad "quit mid-frame: status $st"
    # closing the window of a still (idle) view is a normal quit too: status 0
    start_view --size 96x72 --spp 1 --threads 1
    sleep 1
    python3 "$T/close.py" "$WID" || bad "cannot send WM_DELETE_WINDOW"
    i=0
    while [ $i -lt 100 ] && kill -0 $VPID 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
    kill -0 $VPID 2>/dev/null && { bad "did not quit on closing the window"; kill -9 $VPID; }
    wait $VPID; st=$?; VPID=""
    [ "$st" = 0 ] && ok || bad "closing the window: status $st: $(cat "$T/view.err")"
    # a scene file in the window: the same loading path as render
    S=$(cd "$(dirname "$0")/../scenes" && pwd)
    run_view 60 "$S/still-life.json" --size 160x120 --frames 4 --screenshot "$T/scene.png"
    [ "$(colours "$T/scene.png")" -gt 50 ] && ok || bad "scene file in the viewer: $(cat "$T/err")"
    # half resolution while moving: the benchmark camera never stops
    run_view 60 --size 200x150 --lowres --benchmark-camera --frames 6 --screenshot "$T/lo.png"
    "$PNGDIFF" "$T/lo.png" | grep -q "size 100x75" && ok || bad "--lowres while moving: $("$PNGDIFF" "$T/lo.png")"
    # the rest of rtrt does not need SDL: without the viewer module, view fails
    # in one line and render still works; rtrt itself does not link SDL
    mkdir "$T/nosdl" && cp "$RTRT" "$T/nosdl/rtrt"
    "$T/nosdl/rtrt" view >"$T/out" 2>"$T/err"
    st=$?
    [ "$st" = 1 ] && [ "$(wc -l <"$T/err")" = 1 ] && grep -q "viewer is unavailable" "$T/err" && ok || bad "no module: status $st: $(cat "$T/err")"
    "$T/nosdl/rtrt" render --size 32x32 -o "$T/nosdl/x.png" --quiet && [ -s "$T/nosdl/x.png" ] && ok || bad "render without the module"
    if command -v readelf >/dev/null; then
        readelf -d "$RTRT" | grep -qi sdl && bad "rtrt links SDL" || ok
    fi
    # no display at all
    env -u DISPLAY -u WAYLAND_DISPLAY "$RTRT" view >"$T/out" 2>"$T/err"
    st=$?
    [ "$st" = 1 ] && [ "$(wc -l <"$T/err")" = 1 ] && grep -q "no display" "$T/err" && ok || bad "no display: status $st: $(cat "$T/err")"
    "$RTRT" view --bogus >"$T/out" 2>"$T/err"
    [ $? = 2 ] && ok || bad "bad flag must exit 2"
    ;;
scene_iso)
    # + and - change a scene file's volume, as --iso does
    S=$(cd "$(dirname "$0")/../scenes" && pwd)
    start_view "$S/mri-on-table.json" --size 192x144 --spp 1 --threads 2
    # = is + without shift (xdotool's plus is shift+=, a fine step)
    iso_keys "scene file's volume" "$(repeat_word 20 equal)" "$(repeat_word 20 minus)"
    finish_view
    ;;
*) echo "unknown case"; exit 2 ;;
esac
echo "view $CASE: $pass passed, $fail failed"
[ "$fail" = 0 ]
