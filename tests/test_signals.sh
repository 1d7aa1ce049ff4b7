#!/bin/sh
# test_signals.sh — SIGINT and SIGTERM as a user sends them (Ctrl-C, kill):
# the frame is cancelled within a second, exit 130 / 143, nothing partial is
# left; SIGKILL leaves at most a *.tmp-PID file that the next run neither
# reads nor trips over. Usage: test_signals.sh RTRT CASE
set -u
RTRT=$1
CASE=$2
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
check() { # check "what" CONDITION-STATUS
    if [ "$2" = 0 ]; then pass=$((pass + 1)); else echo "FAIL: $1"; fail=$((fail + 1)); fi
}
now_ms() { date +%s%3N; }
# how soon a cancelled run must be gone; sanitizer builds run a tile many
# times slower, so their ctest entries allow more
LIMIT=${RTRT_STOP_LIMIT_MS:-2000}
RTRT_EXE=$(readlink -f "$RTRT")

# catches PID SIG: whether process PID has its own handler for SIG (INT or
# TERM) yet, from the caught-signals mask in /proc (the low 32 bits: bit
# n - 1 for signal n). Before that, SIG would end it by the default action,
# silently, with the same status 128 + n: on a loaded machine the dynamic
# loader alone can take longer than a short AFTER.
catches() {
    case $2 in INT) sn=2 ;; TERM) sn=15 ;; *) return 0 ;; esac
    # rtrt itself, not the shell's child before its exec (whose mask is the shell's)
    [ "$(readlink "/proc/$1/exe" 2>/dev/null)" = "$RTRT_EXE" ] || return 1
    m=$(sed -n 's/^SigCgt:[[:space:]]*//p' "/proc/$1/status" 2>/dev/null)
    [ -n "$m" ] || return 1
    low=${m#????????}
    [ $(((0x$low >> (sn - 1)) & 1)) = 1 ]
}

# interrupt SIG WANT_STATUS args... : starts rtrt, waits until it handles
# SIG and is busy rendering (AFTER seconds more, default 1), sends SIG,
# expects the status within 2 s and no output.
interrupt() {
    sig=$1; want=$2; shift 2
    rm -f "$T"/out* "$T/err" "$T/window-id"
    RTRT_VIEW_WINDOW_FILE="$T/window-id" "$RTRT" "$@" 2>"$T/err" >/dev/null &
    pid=$!
    if [ -d /proc/$pid ]; then
        n=0
        while [ $n -lt 1000 ] && kill -0 $pid 2>/dev/null && ! catches $pid "$sig"; do
            sleep 0.01; n=$((n + 1))
        done
    fi
    if [ -n "${WAIT_FOR_WINDOW:-}" ]; then
        # a window: signal it once it is up (a loaded machine starts it
        # slowly); the viewer names it in RTRT_VIEW_WINDOW_FILE
        n=0
        while [ $n -lt 600 ] && [ ! -s "$T/window-id" ]; do
            sleep 0.1; n=$((n + 1))
        done
    fi
    sleep "${AFTER:-1}"
    if ! kill -0 $pid 2>/dev/null; then
        check "rtrt $* was still running after ${AFTER:-1} s (make the job bigger)" 1
        return
    fi
    t0=$(now_ms)
    kill -"$sig" $pid
    # wait, but not for ever: a hang is a failure, not a stuck test
    n=0
    while kill -0 $pid 2>/dev/null && [ $n -lt $((LIMIT / 100 + 50)) ]; do sleep 0.1; n=$((n + 1)); done
    if kill -0 $pid 2>/dev/null; then
        kill -9 $pid
        check "rtrt $* still running $((LIMIT / 1000 + 5)) s after SIG$sig" 1
        return
    fi
    wait $pid
    st=$?
    t1=$(now_ms)
    check "rtrt $* after SIG$sig: status $st, expected $want" $([ "$st" = "$want" ]; echo $?)
    check "rtrt $* took $((t1 - t0)) ms to stop after SIG$sig (limit $LIMIT)" $([ $((t1 - t0)) -lt "$LIMIT" ]; echo $?)
    left=$(ls "$T" | grep '^out' || true)
    # (the inputs a case made itself are not outputs)
    check "rtrt $* after SIG$sig left files: $left" $([ -z "$left" ]; echo $?)
    check "rtrt $* after SIG$sig said so on stderr" $(grep -Eq "interrupted|cancelled" "$T/err"; echo $?)
}

BIG="--size 2048x2048 --spp 16 --threads 2"
case $CASE in
render)
    for s in linear fixed:8 static; do
        interrupt INT 130 render $BIG --schedule $s -o "$T/out.png"
        interrupt TERM 143 render $BIG --schedule $s -o "$T/out.png"
    done
    interrupt INT 130 render "$MRI" --dims 256x256x109 --mip --window 0,255 $BIG -o "$T/out.png"
    ;;
load)
    # a 1 GiB raw volume (sparse: no disk, but every voxel is bricked) takes
    # seconds to load; the load stops between runs of slices
    truncate -s 1G "$T/big.raw"
    interrupt INT 130 render "$T/big.raw" --dims 1024x1024x1024 --size 64x64 -o "$T/out.png"
    interrupt TERM 143 info "$T/big.raw" --dims 1024x1024x1024
    rm -f "$T/big.raw"
    # a mesh import cannot listen (assimp): the process ends by itself after
    # the 3 s grace, or sooner when the first frame sees the cancel. The 1M
    # knot now loads in about 0.4 s, so the signal goes 0.15 s in (inside the
    # load on this machine) and a big frame follows, so the process is still
    # there to be signalled on a faster one
    KNOT="$(dirname "$0")/../scenes/large-mesh.json"
    if [ -e "$(dirname "$0")/../scenes/meshes/knot-1m.ply" ]; then
        saved=$LIMIT
        LIMIT=$((LIMIT + 3000))
        AFTER=0.15 interrupt INT 130 render "$KNOT" $BIG -o "$T/out.png"
        LIMIT=$saved
    else
        check "scenes/meshes/knot-1m.ply missing: the build makes it" 1
    fi
    ;;
bench)
    interrupt INT 130 bench $BIG --frames 50 --json
    interrupt TERM 143 bench $BIG --frames 50 --trace "$T/out-trace.json"
    ;;
view)
    # the viewer on a virtual display: SIGINT/SIGTERM end its loop, cancel
    # the frame in flight and exit 130/143 (SDL's own handler would turn
    # them into a quiet exit 0)
    . "$(dirname "$0")/xvfb.sh"
    xvfb_start || exit 1
    WAIT_FOR_WINDOW=1 interrupt INT 130 view --size 320x240 --threads 2
    WAIT_FOR_WINDOW=1 interrupt TERM 143 view --size 320x240 --threads 2
    kill $XPID 2>/dev/null
    ;;
kill)
    # SIGKILL cannot be caught: at most the temporary file remains, never
    # the output name, and the next run writes its output regardless
    "$RTRT" render $BIG -o "$T/out.png" >/dev/null 2>&1 &
    pid=$!
    sleep 1
    kill -9 $pid
    wait $pid 2>/dev/null
    check "SIGKILL left out.png" $([ ! -e "$T/out.png" ]; echo $?)
    others=$(ls "$T" | grep -v '^out\.png\.tmp-[0-9]*$' || true)
    check "SIGKILL left files other than out.png.tmp-PID: $others" $([ -z "$others" ]; echo $?)
    "$RTRT" render --size 64x48 -o "$T/out.png" >/dev/null 2>&1
    check "the next run after SIGKILL wrote out.png" $([ -s "$T/out.png" ]; echo $?)
    ;;
*)
    echo "unknown case $CASE"
    exit 2
    ;;
esac
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
