#!/bin/sh
# test_mpi.sh — rtrt under mpirun (Open MPI's shared-memory transport on one
# machine): the image of every rank count, thread count, schedule, queue and
# barrier is the single-process one byte for byte; every tile is rendered
# exactly once across ranks; a rank that cannot open the input or that is
# killed mid-frame ends the whole job with an error, never a hang.
# Usage: test_mpi.sh RTRT MPIRUN CASE
set -u
RTRT=$1
MPIRUN=$2
CASE=$3
. "$(dirname "$0")/../scripts/data_paths.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# CI and this machine run as root on 2 cores
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
MPI="$MPIRUN --oversubscribe --allow-run-as-root"
fail=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
# wait_rank1 JOB: sets ranks (this job's rank processes: the children of
# its mpirun, JOB's child) and victim (rank 1's pid), waiting up to 10 s
# for rank 1 to start; victim stays empty if it never does
wait_rank1() {
    victim=""
    for i in $(seq 1 100); do
        ranks=$(for m in $(pgrep -P "$1" 2>/dev/null); do pgrep -P "$m" 2>/dev/null; done | tr '\n' ' ')
        for p in $ranks; do
            tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1" && victim=$p
        done
        [ -n "$victim" ] && return
        sleep 0.1
    done
}

# same NAME NP ARGS...: the single-process render once per NAME, then NP ranks, compared byte for byte
same() {
    name=$1; np=$2; shift 2
    if [ ! -f "$T/$name.png" ]; then
        "$RTRT" render "$@" --quiet -o "$T/$name.png" 2>"$T/err" || { bad "rtrt render $*: $(cat "$T/err")"; return; }
    fi
    rm -f "$T/dist.png"
    if ! timeout 120 $MPI -np "$np" "$RTRT" render "$@" --quiet -o "$T/dist.png" >"$T/out" 2>"$T/err"; then
        bad "mpirun -np $np rtrt render $*: $(cat "$T/err")"
        return
    fi
    if cmp -s "$T/$name.png" "$T/dist.png"; then ok; else bad "mpirun -np $np rtrt render $*: the image differs from one process"; fi
}

area_scene() { # a scene with a sphere light and a rectangle light (soft shadows)
    cat >"$T/area.json" <<'JSON'
{"camera": {"eye": [0, 2, 6], "look": [0, 0.5, 0], "fov": 45},
 "materials": {"white": {"type": "diffuse", "color": [0.8, 0.8, 0.8]},
               "gold": {"type": "metal", "specular": [1, 0.8, 0.4], "roughness": 0.2}},
 "lights": [{"type": "sphere", "position": [-2, 4, 2], "radius": 0.5, "samples": 4, "color": [0.8, 0.8, 0.7]},
            {"type": "rect", "position": [1, 3, -1], "edge1": [1, 0, 0], "edge2": [0, 0, 1], "samples": 4, "color": [0.5, 0.5, 0.6]}],
 "objects": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "white"},
             {"type": "sphere", "center": [0, 0.7, 0], "radius": 0.7, "material": "gold"},
             {"type": "box", "min": [1, 0, 0.5], "max": [1.6, 0.6, 1.1], "material": "white"}]}
JSON
}

case $CASE in
room)
    for np in 2 3; do same room $np --size 256x256 --threads 2; done
    same room 2 --size 256x256 --threads 2 --dist-queue flat --dist-barrier rma
    # a size that is no multiple of the tile: the edge tiles' pixels
    for np in 2 3; do same odd $np --size 203x77; done
    ;;
room_variants)
    # every schedule, thread count, queue and barrier (label slow: not under ASan)
    for np in 2 3; do
        same room $np --size 256x256 --threads 1
        same room $np --size 256x256 --schedule fixed:3
        same room $np --size 256x256 --schedule static
        same room $np --size 256x256 --dist-queue flat --dist-barrier rma --threads 1
        same room $np --size 256x256 --dist-batch 5 --dist-barrier rma
    done
    ;;
area_spp4)
    area_scene
    for np in 2 3; do same area $np "$T/area.json" --size 192x160 --spp 4 --threads 1; done
    same area 2 "$T/area.json" --size 192x160 --spp 4 --threads 2 --dist-queue flat
    ;;
mri)
    [ -f "$MRI" ] || { echo "SKIP: no MRI at $MRI (tachyon-doc)"; exit 77; }
    for np in 2 3; do same mri $np "$MRI" --dims 256x256x109 --iso 50.5 --size 192x192; done
    same mri 2 "$MRI" --dims 256x256x109 --iso 50.5 --size 192x192 --threads 1 --schedule static
    ;;
tiles_once)
    # every tile exactly once across the ranks: plot checks a trace's frames
    # so (and refuses a tile rendered twice or never); the ranks must all
    # have rendered some of them, each job naming its rank
    for np in 2 3; do
        if ! timeout 120 $MPI -np $np "$RTRT" bench --size 256x256 --frames 3 --warmup 1 --threads 1 --trace "$T/tr.json" --json >"$T/b.json" 2>"$T/err"; then
            bad "bench --trace on $np ranks: $(cat "$T/err")"; continue
        fi
        python3 - "$T/tr.json" "$T/b.json" $np <<'PY' && ok || bad "trace/json of $np ranks (above)"
import json, sys
tr = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2])); np = int(sys.argv[3])
assert tr["ranks"] == np and tr["rank_threads"] == [1] * np, tr.get("ranks")
assert tr["job_fields"][-1] == "rank"
tiles = tr["tiles_x"] * tr["tiles_y"]
ranks_seen = set()
for f in tr["frames"]:
    seen = [0] * tiles
    for w, first, count, stride, t0, t1, rank in f["jobs"]:
        assert w == rank, (w, rank)   # one thread a rank: the worker is its rank
        for k in range(count): seen[first + k * stride] += 1
    assert seen == [1] * tiles, "a tile not rendered exactly once"
    ranks_seen.update(j[6] for j in f["jobs"])
# on 2 shared cores a descheduled rank may miss a whole frame, not all of them
assert ranks_seen == set(range(np)), "some rank rendered nothing"
assert b["ranks"] == np and b["threads"] == np
d = b["dist"]
assert len(d["busy_ms_mean"]) == np and all(x > 0 for x in d["busy_ms_mean"])
assert d["put_bytes_mean"][0] == 0 and all(x > 0 for x in d["put_bytes_mean"][1:])
# rank 0 renders into its own window; the others put their tiles there
assert all(x > 0 for x in d["claim_ns_mean"]) and all(x >= 0 for x in d["barrier_ms_mean"])
PY
        "$RTRT" plot "$T/tr.json" -o "$T/tr.svg" 2>"$T/err" && grep -q "rank $((np - 1)) thread 0" "$T/tr.svg" && ok ||
            bad "plot of a $np-rank trace: $(cat "$T/err")"
    done
    # one process: "ranks": 1 and no dist figures
    "$RTRT" bench --size 64x64 --frames 2 --json >"$T/b1.json" 2>"$T/err" &&
        python3 -c 'import json,sys; b=json.load(open(sys.argv[1])); assert b["ranks"] == 1 and "dist" not in b' "$T/b1.json" && ok ||
        bad "bench --json without mpirun: $(cat "$T/err")"
    ;;
open_fails)
    # rank 1 alone cannot open its input: one message, every rank ends, no image
    start=$(date +%s)
    timeout 60 $MPI -np 1 "$RTRT" render --size 128x128 -o "$T/x.png" : -np 1 "$RTRT" render "$T/missing.json" -o "$T/x.png" >"$T/out" 2>"$T/err"
    st=$?
    el=$(($(date +%s) - start))
    [ "$st" != 0 ] && [ "$st" != 124 ] && ok || bad "a rank that cannot open the scene: status $st"
    [ "$el" -lt 30 ] && ok || bad "a rank that cannot open the scene: $el s to end"
    [ "$(grep -c "missing.json" "$T/err")" = 1 ] && grep -q "(rank 1)" "$T/err" && ok || { bad "one message naming rank 1:"; cat "$T/err"; }
    [ ! -e "$T/x.png" ] && ok || bad "an image was written"
    # every rank fails alike: rank 0's message, once
    timeout 60 $MPI -np 2 "$RTRT" render "$T/missing.json" -o "$T/x.png" >"$T/out" 2>"$T/err"
    st=$?
    [ "$st" != 0 ] && [ "$st" != 124 ] && [ "$(grep -c "missing.json" "$T/err")" = 1 ] && ok || { bad "all ranks fail: status $st, message:"; cat "$T/err"; }
    ;;
killed)
    # a rank killed mid-frame: the job ends with an error within seconds
    timeout 120 $MPI -np 2 "$RTRT" render --size 2048x2048 --spp 64 --threads 1 -o "$T/k.png" >"$T/out" 2>"$T/err" &
    job=$!
    wait_rank1 $job
    if [ -z "$victim" ]; then
        bad "rank 1 never started"; kill $job 2>/dev/null; wait $job
    else
        sleep 2 # well inside the frame (it takes minutes)
        kill -9 "$victim"
        killed_at=$(date +%s)
        wait $job
        st=$?
        el=$(($(date +%s) - killed_at))
        [ "$st" != 0 ] && [ "$st" != 124 ] && ok || bad "a killed rank: status $st"
        [ "$el" -le 15 ] && ok || bad "a killed rank: the job took $el s to end"
        [ ! -e "$T/k.png" ] && ok || bad "an image was written"
        # mpirun may return while a rank is still in its SIGTERM grace
        # period (interrupt.c: 3 s): all gone within 5 s of the job's end
        left=x
        for i in $(seq 1 50); do
            left=""
            for p in $ranks; do [ -d /proc/$p ] && ! grep -q '^State:.*Z' /proc/$p/status 2>/dev/null && left="$left $p"; done
            [ -z "$left" ] && break
            sleep 0.1
        done
        [ -z "$left" ] && ok || bad "ranks left running 5 s after the job ended:$left"
    fi
    ;;
aov_linear)
    # AOVs, the 16-bit PNG and the EXR (both read the accumulation sum, which
    # rank 0 keeps whole) and the tile costs, under mpirun as in one process
    same aov 2 --size 160x120 --spp 3 --aov depth,normal
    for k in depth normal; do cmp -s "$T/aov-$k.pfm" "$T/dist-$k.pfm" && ok || bad "2 ranks: the $k AOV differs from one process"; done
    same p16 2 --size 160x120 --spp 2 --bit-depth 16
    # (a build without OpenEXR refuses .exr: tested elsewhere, skipped here)
    if "$RTRT" render --size 160x120 --spp 2 --aov depth --quiet -o "$T/one.exr" 2>"$T/err" || ! grep -qi openexr "$T/err"; then
        timeout 120 $MPI -np 2 "$RTRT" render --size 160x120 --spp 2 --aov depth --quiet -o "$T/two.exr" 2>"$T/err" || bad "exr on 2 ranks: $(cat "$T/err")"
        cmp -s "$T/one.exr" "$T/two.exr" && ok || bad "2 ranks: the EXR differs from one process"
    fi
    # every tile's cost once (bench checks each frame's records; the file has one a tile)
    if timeout 120 $MPI -np 2 "$RTRT" bench --size 128x96 --frames 1 --warmup 0 --threads 1 --tile-costs "$T/tc.json" >/dev/null 2>"$T/err"; then
        python3 -c 'import json,sys; c=json.load(open(sys.argv[1]));
assert c["measured_ranks"] == 2 and c["measured_threads"] == 2, c
assert len(c["costs_ns"]) == c["tiles_x"] * c["tiles_y"] == 4 * 24 and all(x > 0 for x in c["costs_ns"])' "$T/tc.json" && ok || bad "tile costs on 2 ranks (above)"
    else
        bad "bench --tile-costs on 2 ranks: $(cat "$T/err")"
    fi
    ;;
view)
    # the window on rank 0, every rank rendering: what rank 0 shows (its
    # screenshot) is the single-process viewer's, byte for byte, after the
    # same keys; Escape ends every rank with status 0; a killed rank ends the job
    [ -f "$(dirname "$RTRT")/rtrt_view.so" ] || { echo "SKIP: no viewer module (SDL2)"; exit 77; }
    RTRT=$(cd "$(dirname "$RTRT")" && pwd)/$(basename "$RTRT") # the viewers run in $T (their screenshots land there)
    . "$(dirname "$0")/xvfb.sh"
    xvfb_start || exit 1
    trap 'kill $XPID 2>/dev/null; rm -rf "$T"' EXIT
    # scripted: --frames N accumulates N + 1 samples in both, the screenshot is the last
    view_same() { # view_same NAME NP ARGS...
        name=$1; np=$2; shift 2
        [ -f "$T/v-$name.png" ] || (cd "$T" && timeout 60 "$RTRT" view "$@" --screenshot "$T/v-$name.png" >/dev/null 2>"$T/err") ||
            { bad "rtrt view $*: $(cat "$T/err")"; return; }
        rm -f "$T/vd.png"
        (cd "$T" && timeout 90 $MPI -np "$np" "$RTRT" view "$@" --screenshot "$T/vd.png" >"$T/out" 2>"$T/err") ||
            { bad "mpirun -np $np rtrt view $*: $(cat "$T/err")"; return; }
        cmp -s "$T/v-$name.png" "$T/vd.png" && ok || bad "mpirun -np $np rtrt view $*: rank 0's image differs from one process"
    }
    view_same room 2 --size 96x72 --frames 20
    view_same small 3 --size 64x48 --frames 8 --threads 1 --schedule fixed:2
    # keys: wait until the still view has its 256 samples (the title says so),
    # screenshot, Escape (one thread a rank: the image is the same for any
    # count, and oversubscribed ranks' spinning threads make frames slow)
    # (no second try on an X error: the BadWindow that once ended a quit
    # with status 1 was the viewer's, fixed there; see wait_event in app/view/viewer.c)
    keyed() { # keyed OUT.png KEYS launcher args...: sets st to the launcher's status
        out=$1; keys=$2; shift 2
        rm -f "$T/wid" "$T"/rtrt-screenshot-*.png
        (cd "$T" && RTRT_VIEW_WINDOW_FILE="$T/wid" exec timeout 120 "$@" >"$T/kout" 2>"$T/kerr") &
        pid=$!
        i=0; while [ $i -lt 300 ] && [ ! -s "$T/wid" ]; do sleep 0.1; i=$((i + 1)); done
        wid=$(cat "$T/wid" 2>/dev/null)
        if [ -z "$wid" ]; then bad "no window: $*: $(cat "$T/kerr")"; kill $pid; wait $pid; st=1; return; fi
        sleep 0.5
        # shellcheck disable=SC2086
        xdotool key --window "$wid" --delay 50 $keys
        # the title is redrawn twice a second: until then it may still say
        # 256 samples of the view before the keys
        sleep 1
        i=0; while [ $i -lt 300 ] && ! xdotool getwindowname "$wid" 2>/dev/null | grep -q " 256 spp"; do sleep 0.1; i=$((i + 1)); done
        [ $i -lt 300 ] || bad "$*: no 256 samples in 30 s: $(xdotool getwindowname "$wid" 2>&1)"
        xdotool getwindowname "$wid" >"$T/title" 2>&1
        xdotool key --window "$wid" p
        i=0; while [ $i -lt 100 ] && ! ls "$T" | grep -q '^rtrt-screenshot-000\.png$'; do sleep 0.1; i=$((i + 1)); done
        mv "$T/rtrt-screenshot-000.png" "$out" 2>/dev/null || bad "no screenshot: $*"
        xdotool keydown --window "$wid" Escape # the press alone: a key-up would find the window gone
        wait $pid
        st=$?
    }
    # the camera (w d: fly), shadows (x), orthographic (o); with the MRI the
    # isovalue (plus), then m m: MIP, then DVR (its ramp preset made on every
    # rank alike), k moves the ramp. One run each way: the window's keys
    # reach rank 0 only, the rest through the broadcast
    if [ -f "$MRI" ]; then
        vkeys="w d x o plus plus plus m m k k" want="DVR shift"
        set -- "$MRI" --dims 256x256x109 --iso 50.5 --size 32x32 --threads 1
    else
        vkeys="w d x o" want="256 spp"
        set -- --size 64x48 --threads 1
    fi
    keyed "$T/k1.png" "$vkeys" "$RTRT" view "$@"
    [ "$st" = 0 ] && grep -q "$want" "$T/title" && ok || bad "view after keys: status $st, title $(cat "$T/title"): $(cat "$T/kerr")"
    keyed "$T/k2.png" "$vkeys" $MPI -np 2 "$RTRT" view "$@"
    [ "$st" = 0 ] && grep -q "$want" "$T/title" && ok ||
        bad "mpirun -np 2 view: Escape did not end every rank with status 0 (status $st, title $(cat "$T/title")): $(cat "$T/kerr")"
    cmp -s "$T/k1.png" "$T/k2.png" && ok || { bad "after keys $vkeys: rank 0's image differs from one process"; [ -n "${KEEP:-}" ] && cp "$T"/k?.png "$KEEP"; }
    # a rank killed while the window is open: the job ends within seconds
    (cd "$T" && exec timeout 60 $MPI -np 2 "$RTRT" view --size 320x240 --benchmark-camera >/dev/null 2>&1) &
    job=$!
    wait_rank1 $job
    if [ -z "$victim" ]; then
        bad "view: rank 1 never started"; kill $job 2>/dev/null; wait $job
    else
        sleep 1 # the window open, frames running (the benchmark camera never stops)
        kill -9 "$victim"
        killed_at=$(date +%s)
        wait $job
        st=$?
        el=$(($(date +%s) - killed_at))
        [ "$st" != 0 ] && [ "$st" != 124 ] && [ "$el" -le 15 ] && ok || bad "view, rank 1 killed: status $st after $el s"
    fi
    ;;
simulate)
    # simulate --ranks: refused without network costs outside mpirun; a free
    # network with the flat queue replays exactly the single-process queue;
    # under mpirun the costs are measured
    "$RTRT" bench --size 128x128 --tile-costs "$T/c.json" --frames 1 --warmup 0 >/dev/null 2>"$T/err" || bad "tile costs: $(cat "$T/err")"
    "$RTRT" simulate "$T/c.json" --ranks 4 --procs 8 >"$T/out" 2>"$T/err"
    [ $? = 2 ] && grep -q "needs the network costs" "$T/err" && ok || bad "--ranks without costs: $(cat "$T/err")"
    "$RTRT" simulate "$T/c.json" --ranks 4 --procs 6 --net-claim-ns 1 --net-bytes-per-ns 1 >"$T/out" 2>"$T/err"
    [ $? = 2 ] && grep -q "not a multiple" "$T/err" && ok || bad "--procs 6 --ranks 4: $(cat "$T/err")"
    zero="--claim-ns 0 --serial-ns 0 --barrier-ns 0 --procs 8,16 --schedule linear"
    "$RTRT" simulate "$T/c.json" $zero --json >"$T/one.json" 2>"$T/err" &&
        "$RTRT" simulate "$T/c.json" $zero --ranks 4 --net-claim-ns 0 --net-bytes-per-ns 1e6 --dist-queue flat --json >"$T/four.json" 2>>"$T/err" &&
        python3 - "$T/one.json" "$T/four.json" <<'PY' && ok || bad "a free network: $(cat "$T/err")"
import json, sys
a = json.load(open(sys.argv[1])); b = json.load(open(sys.argv[2]))
fa, fb = a["series"][0]["frame_ms"], b["series"][0]["frame_ms"]
assert all(abs(x - y) <= 1e-6 * x for x, y in zip(fa, fb)), (fa, fb)
assert b["model"]["ranks"] == 4 and b["model"]["batch"] == 1
PY
    # 2 us claims cost something: the 4-rank figure is slower than the free one
    "$RTRT" simulate "$T/c.json" $zero --ranks 4 --net-claim-ns 2000 --net-bytes-per-ns 1 --json >"$T/slow.json" 2>"$T/err" &&
        python3 -c 'import json,sys; a=json.load(open(sys.argv[1])); b=json.load(open(sys.argv[2]));
assert all(y > x for x, y in zip(a["series"][0]["frame_ms"], b["series"][0]["frame_ms"]))' "$T/one.json" "$T/slow.json" && ok ||
        bad "network costs do not slow the replay"
    timeout 120 $MPI -np 2 "$RTRT" simulate "$T/c.json" --ranks 4 --procs 8 --json >"$T/m.json" 2>"$T/err" &&
        python3 -c 'import json,sys; m=json.load(open(sys.argv[1]))["model"]; assert m["net_claim_ns"] > 0 and m["net_bytes_per_ns"] > 0, m' "$T/m.json" && ok ||
        bad "simulate under mpirun: $(cat "$T/err")"
    ;;
*)
    echo "unknown case $CASE"; exit 2 ;;
esac
echo "test_mpi.sh $CASE: $pass passed, $fail failed"
[ "$fail" = 0 ]
