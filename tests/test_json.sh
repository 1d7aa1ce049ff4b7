#!/bin/sh
# test_json.sh — the JSON rtrt prints and writes, and the JSON it reads back:
# every output parses (python3's json) and holds the values asked for, even
# for a scene whose path has a quote, a backslash and a newline; plot and
# simulate refuse hostile or unmeasured files with one line naming the file
# and the field, within seconds. Usage: test_json.sh RTRT CASE
set -u
RTRT=$1
CASE=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fail=$((fail + 1)); }
# expect STATUS "message part" args... : runs rtrt (never past 20 s: a hang
# is a failure), checks the status, that the message has the part, and that
# a failure says so in one line
expect() {
    want=$1; msg=$2; shift 2
    timeout -k 2 20 "$RTRT" "$@" >"$T/out" 2>"$T/err"
    st=$?
    [ "$st" = "$want" ] && ok || bad "rtrt $*: status $st, expected $want: $(head -c 300 "$T/err")"
    if [ -n "$msg" ]; then
        grep -qF -- "$msg" "$T/err" && ok || bad "rtrt $*: stderr lacks '$msg': $(head -c 300 "$T/err")"
    fi
    if [ "$want" != 0 ] && [ "$(wc -l <"$T/err")" -ne 1 ]; then
        bad "rtrt $*: message is not one line: $(cat "$T/err")"
    fi
}
# pycheck FILE 'python expression over d (the parsed document) and P (the
# path in the environment)' WHAT
pycheck() {
    if python3 - "$1" "$2" <<'EOF'
import json, os, sys
def refuse(c):  # NaN, Infinity: python reads them, JSON has none
    raise ValueError("not JSON: " + c)
with open(sys.argv[1], "rb") as f:
    d = json.loads(f.read().decode("utf-8"), parse_constant=refuse)
# every document rtrt writes names the version that wrote it, first
if not (isinstance(d, dict) and list(d)[:1] == ["version"] and d["version"] == os.environ["RTRT_VERSION"]):
    sys.exit(2)
sys.exit(0 if eval(sys.argv[2], {"d": d, "P": os.environ.get("P")}) else 1)
EOF
    then ok; else bad "$3 (or no \"version\": \"$RTRT_VERSION\" first): $(head -c 400 "$1")"; fi
}

# the version every document must carry: the tool's own
RTRT_VERSION=$("$RTRT" --version | sed -n 's/^rtrt \([0-9.]*\) .*/\1/p')
export RTRT_VERSION
[ -n "$RTRT_VERSION" ] || { echo "FAIL: rtrt --version printed no version"; exit 1; }

case $CASE in
paths)
    # a scene file at a path with a quote, a backslash and a newline
    D="$T/d\"ir\\x
y"
    mkdir -p "$D"
    S=$(cd "$(dirname "$0")/../scenes" && pwd)
    cp -r "$S/meshes" "$D/"
    F="$D/ro\"om\\n.json"
    cp "$S/room.json" "$F"
    export P="$F"
    python3 -c 'import os; assert "\"" in os.environ["P"] and "\\" in os.environ["P"] and "\n" in os.environ["P"]' && ok ||
        bad "the test path lacks a quote, backslash or newline"
    P_CHECK='d.get("scene") == P'
    expect 0 "" bench "$F" --size 64x32 --frames 3 --warmup 0 --threads 2 --json \
        --trace "$T/t.json" --tile-costs "$T/c.json"
    cp "$T/out" "$T/bench.json"
    [ "$(wc -l <"$T/bench.json")" = 1 ] && ok || bad "bench --json is not one line"
    pycheck "$T/bench.json" "$P_CHECK and d['width'] == 64 and d['height'] == 32 and d['threads'] == 2 and d['frames'] == 3" \
        "bench --json: scene, size, threads or frames wrong"
    pycheck "$T/bench.json" "len(d['busy_ms_mean']) == 2 and 0 < d['frame_ms']['min'] <= d['frame_ms']['median'] <= d['frame_ms']['max'] and d['fps'] > 0 and d['rays_per_frame'] >= 64 * 32" \
        "bench --json: figures out of order or missing"
    grep -q '"median": [0-9]' "$T/bench.json" && ok || bad "bench --json lost the '\"key\": value' layout scripts read"
    pycheck "$T/t.json" "d['kind'] == 'rtrt-trace' and $P_CHECK and d['width'] == 64 and d['height'] == 32 and d['threads'] == 2 and d['job_timing'] is True and len(d['frames']) == 3" \
        "trace: kind, scene, size, threads, job_timing or frame count wrong"
    pycheck "$T/t.json" "all(sorted(j[1] + k * j[3] for j in f['jobs'] for k in range(j[2])) == list(range(d['tiles_x'] * d['tiles_y'])) for f in d['frames'])" \
        "trace: some frame does not cover every tile exactly once"
    pycheck "$T/t.json" "all(j[4] <= j[5] and 0 <= j[0] < 2 and len(f['barrier_wait_ns']) == 2 for f in d['frames'] for j in f['jobs']) and d['job_fields'][4] == 'start_ns'" \
        "trace: job times, workers or field names wrong"
    pycheck "$T/c.json" "d['kind'] == 'rtrt-tile-costs' and $P_CHECK and d['tiles_x'] == 2 and d['tiles_y'] == 8 and len(d['costs_ns']) == 16 and d['job_timing'] is True" \
        "tile costs: kind, scene, grid or count wrong"
    pycheck "$T/c.json" "all(isinstance(c, int) and c > 0 for c in d['costs_ns']) and d['total_ns'] == sum(d['costs_ns'])" \
        "tile costs: a cost is not a positive integer, or total_ns is not their sum"
    ls "$T" | grep -q 'tmp' && bad "a temporary file is left: $(ls "$T")" || ok
    # the written files are read back by plot and simulate
    expect 0 "" plot "$T/t.json" -o "$T/g.svg"
    grep -q 'ro&quot;om' "$T/g.svg" && ok || bad "plot: the scene name is not escaped in the SVG"
    python3 -c 'import sys, xml.dom.minidom; xml.dom.minidom.parse(sys.argv[1])' "$T/g.svg" && ok || bad "plot: the SVG is not well-formed XML"
    expect 0 "" simulate "$T/c.json" --procs 1,2,4 --claim-ns 10 --serial-ns 10 --barrier-ns 10 --json
    cp "$T/out" "$T/sim.json"
    pycheck "$T/sim.json" "$P_CHECK and d['tiles'] == 16 and d['procs'] == [1, 2, 4] and all(len(s['speedup']) == 3 for s in d['series'])" \
        "simulate --json: scene, tiles or procs wrong"
    expect 0 "" info "$F" --json
    cp "$T/out" "$T/info.json"
    pycheck "$T/info.json" "d['file'] == P and d['kind'] == 'scene' and d['triangles'] == 6144 and d['spheres'] == 4 and d['cylinders'] == 5 and d['bounds'][1][1] == 4" \
        "info --json: file name or counts wrong"
    grep -q '"triangles": 6144' "$T/info.json" && ok || bad "info --json lost the '\"key\": value' layout"
    # a volume at such a path: 4x3x2 bytes, values 0..23
    V="$D/v\"ol\\.raw"
    python3 -c 'import sys; open(sys.argv[1], "wb").write(bytes(range(24)))' "$V"
    export P="$V"
    expect 0 "" info "$V" --dims 4x3x2 --json
    cp "$T/out" "$T/vol.json"
    pycheck "$T/vol.json" "d['file'] == P and d['kind'] == 'volume' and d['dims'] == [4, 3, 2] and d['min'] == 0 and d['max'] == 23 and d['raw_bytes'] == 24 and d['bricked'] in (True, False)" \
        "info --json of a volume: file, dims, range or size wrong"
    # a name that is not UTF-8 (a Latin-1 file name): still valid JSON, the
    # byte shown as U+FFFD
    V2="$D/b$(printf '\377')d.raw"
    cp "$V" "$V2"
    expect 0 "" info "$V2" --dims 4x3x2 --json
    cp "$T/out" "$T/vol2.json"
    pycheck "$T/vol2.json" "d['file'].endswith('/b\\ufffdd.raw') and d['dims'] == [4, 3, 2]" \
        "info --json of a non-UTF-8 name: not replaced by U+FFFD"
    expect 0 "" bench barrier --threads 3 --episodes 300 --json
    cp "$T/out" "$T/bar.json"
    pycheck "$T/bar.json" "d['threads'] == 3 and d['episodes'] == 300 and d['rtrt']['median_ns'] > 0 and d['pthread']['median_ns'] > 0 and d['frame']['workers'] == 3 and d['frame']['median_ns'] > 0" \
        "bench barrier --json: threads, episodes or times wrong"
    ;;
plot)
    # a valid trace: 2x2 tiles, 2 workers, 2 frames
    good='{"kind": "rtrt-trace", "scene": "s", "width": 64, "height": 8, "tiles_x": 2, "tiles_y": 2, "threads": 2, "schedule": "fixed:1",
"frames": [{"frame": 0, "jobs": [[0,0,1,1,1000,2000],[1,1,1,1,1000,2500],[0,2,1,1,2000,3000],[1,3,1,1,2500,2600]]},
{"frame": 1, "jobs": [[0,0,2,1,5000,6000],[1,2,2,1,5000,7000]]}]}'
    printf '%s\n' "$good" >"$T/good.json"
    expect 0 "" plot "$T/good.json" -o "$T/good.svg"
    grep -c "<rect x=" "$T/good.svg" | grep -q . && ok || bad "plot drew nothing"
    # -o -: the same SVG on standard output, nothing left beside it
    expect 0 "" plot "$T/good.json" -o -
    cmp -s "$T/out" "$T/good.svg" && ok || bad "plot -o - is not the SVG that -o FILE writes"
    python3 -c 'import sys, xml.dom.minidom; d = xml.dom.minidom.parse(sys.argv[1]); sys.exit(len(d.getElementsByTagName("rect")) < 6)' "$T/out" &&
        ok || bad "plot -o - is not an SVG with the frame's job boxes: $(head -c 200 "$T/out")"
    grep -q ">worker 1</text>" "$T/out" && ok || bad "plot -o -: no row for worker 1"
    ls "$T" | grep -q 'tmp' && bad "plot -o - left a temporary file: $(ls "$T")" || ok
    # mutate MUTATION_SED EXPECTED_MESSAGE: the good trace, changed, must be refused
    n=0
    mutate() {
        n=$((n + 1))
        printf '%s\n' "$good" | sed "$1" >"$T/bad$n.json"
        cmp -s "$T/good.json" "$T/bad$n.json" && { bad "mutation $n ($1) changed nothing"; return; }
        expect 1 "$2" plot "$T/bad$n.json" -o "$T/bad$n.svg"
        grep -qF "bad$n.json" "$T/err" && ok || bad "plot: the message does not name the file: $(cat "$T/err")"
        [ ! -e "$T/bad$n.svg" ] && ok || bad "plot wrote bad$n.svg"
    }
    # an infinite range (1e999 parses as inf): it used to loop forever
    mutate 's/5000,7000/5000,1e999/' 'frames[1].jobs[1][5] (end_ns)'
    mutate 's/1000,2000\]/1000,1e999]/' 'frames[0].jobs[0][5] (end_ns)'
    mutate 's/\[0,0,1,1,1000/[0,0,1,1,-1e999/' 'frames[0].jobs[0][4] (start_ns)'
    # huge grids: tiles_x * tiles_y overflowed int
    mutate 's/"tiles_x": 2/"tiles_x": 65536/; s/"tiles_y": 2/"tiles_y": 65536/' 'tiles_x x tiles_y'
    mutate 's/"tiles_x": 2/"tiles_x": 1e300/' 'tiles_x must be an integer'
    mutate 's/"tiles_y": 2/"tiles_y": 2.5/' 'tiles_y must be an integer'
    mutate 's/"threads": 2/"threads": "2"/' 'threads must be an integer'
    mutate 's/"threads": 2,//' 'threads is missing'
    # missing, short, long or non-array jobs
    mutate 's/{"frame": 1, "jobs": /{"frame": 1, "jorbs": /' 'frames[1].jobs is missing'
    mutate 's/"jobs": \[\[0,0,2,1,5000,6000\],\[1,2,2,1,5000,7000\]\]/"jobs": 7/' 'frames[1].jobs must be an array'
    mutate 's/\[0,2,1,1,2000,3000\]/[0,2,1,1,2000]/' 'frames[0].jobs[2] must be an array of 6 numbers'
    mutate 's/\[0,2,1,1,2000,3000\]/[0,2,1,1,2000,3000,1]/' 'frames[0].jobs[2] must be an array of 6 numbers'
    mutate 's/\[0,2,1,1,2000,3000\]/{"a":0,"b":2,"c":1,"d":1,"e":2000,"f":3000}/' 'frames[0].jobs[2] must be an array'
    mutate 's/\[1,3,1,1,2500,2600\]/[1,3,1,1,"2500",2600]/' 'frames[0].jobs[3][4] (start_ns)'
    mutate 's/"jobs": \[\[0,0,2,1,5000,6000\],\[1,2,2,1,5000,7000\]\]/"jobs": []/' 'frames[1].jobs has 0 jobs'
    mutate 's/"frames": \[{"frame": 0/"frames": [7, {"frame": 0/' 'frames[0] must be an object'
    # counts, tiles and workers out of range (huge counts used to be cast to int)
    mutate 's/\[0,0,2,1,5000,6000\]/[0,0,1e300,1,5000,6000]/' 'frames[1].jobs[0][2] (tile_count)'
    mutate 's/\[0,0,2,1,5000,6000\]/[0,0,2,4294967297,5000,6000]/' 'frames[1].jobs[0][3] (stride)'
    mutate 's/\[0,0,2,1,5000,6000\]/[0,3,2,1,5000,6000]/' 'covers tile 4 of a 4-tile grid'
    mutate 's/\[1,3,1,1,2500,2600\]/[2,3,1,1,2500,2600]/' 'frames[0].jobs[3][0] (worker)'
    mutate 's/\[1,3,1,1,2500,2600\]/[1,3,1,1,2600,2500]/' 'end_ns 2500 is before start_ns 2600'
    # the checks the plot is for
    mutate 's/\[1,3,1,1,2500,2600\]/[1,2,1,1,2500,2600]/' 'exactly once'
    mutate 's/\[0,2,1,1,2000,3000\]/[0,2,1,1,1500,3000]/' 'worker 0 runs two jobs at once'
    # unmeasured: marked, or every time zero (an older file)
    mutate 's/"schedule": "fixed:1",/"schedule": "fixed:1", "job_timing": false,/' 'written with --no-job-timing'
    mutate 's/"schedule": "fixed:1",/"schedule": "fixed:1", "job_timing": 0,/' 'job_timing must be true or false'
    mutate 's/5000,6000/0,0/; s/5000,7000/0,0/' 'frames[1]: every job time is zero'
    expect 1 "--frame 2 does not exist" plot "$T/good.json" -o "$T/x.svg" --frame 2
    # a scaling file's numbers
    sgood='{"kind": "rtrt-scaling", "scene": "s", "procs": [1, 2, 4], "series": [{"schedule": "linear", "speedup": [1, 1.9, 3.5]}]}'
    printf '%s\n' "$sgood" >"$T/sgood.json"
    expect 0 "" plot "$T/sgood.json" -o "$T/sgood.svg"
    good=$sgood
    printf '%s\n' "$good" >"$T/good.json"
    mutate 's/3.5/1e999/' 'series[0].speedup[2]'
    mutate 's/\[1, 2, 4\]/[1, 2, 1e999]/' 'procs[2]'
    mutate 's/\[1, 2, 4\]/[1, 2, 4.5]/' 'procs[2]'
    mutate 's/\[1, 2, 4\]/[1, 2]/' 'series[0].speedup has 3 numbers, procs has 2'
    mutate 's/"series": \[.*\]/"series": []/' 'series must be an array of 1 to'
    # not JSON files at all
    expect 1 "is a directory" plot "$T" -o "$T/x.svg"
    expect 1 "not a regular file" plot /dev/zero -o "$T/x.svg"
    ;;
simulate)
    good='{"kind": "rtrt-tile-costs", "scene": "s", "tiles_x": 2, "tiles_y": 2, "job_timing": true, "costs_ns": [1000, 2000, 3000, 4000]}'
    printf '%s\n' "$good" >"$T/good.json"
    M="--claim-ns 0 --serial-ns 0 --barrier-ns 0"
    expect 0 "" simulate "$T/good.json" --procs 1,2 --schedule fixed:1 $M --json
    cp "$T/out" "$T/s.json"
    # hand-worked: 10000 ns of work; on 2 processors fixed:1 gives 1000+3000 | 2000+4000 = 6000 ns
    pycheck "$T/s.json" "d['series'][0]['frame_ms'] == [0.01, 0.006] and d['work_ms'] == 0.01" "simulate: hand-worked makespans"
    n=0
    smutate() {
        n=$((n + 1))
        printf '%s\n' "$good" | sed "$1" >"$T/bad$n.json"
        cmp -s "$T/good.json" "$T/bad$n.json" && { bad "mutation $n ($1) changed nothing"; return; }
        expect 1 "$2" simulate "$T/bad$n.json" $M
        grep -qF "bad$n.json" "$T/err" && ok || bad "simulate: the message does not name the file: $(cat "$T/err")"
    }
    smutate 's/3000/1e999/' 'costs_ns[2] must be a number from 0'
    smutate 's/3000/-1e999/' 'costs_ns[2]'
    smutate 's/3000/-3/' 'costs_ns[2]'
    smutate 's/3000/1e300/' 'costs_ns[2]'
    smutate 's/3000/"3000"/' 'costs_ns[2]'
    smutate 's/\[1000, 2000, 3000, 4000\]/[]/' 'costs_ns has 0 entries'
    smutate 's/"costs_ns"/"costs"/' 'costs_ns is missing'
    smutate 's/"job_timing": true/"job_timing": false/' 'written with --no-job-timing'
    smutate 's/\[1000, 2000, 3000, 4000\]/[0, 0, 0, 0]/' 'every tile cost is zero'
    # measured frame times must be finite numbers, and nothing may trail them
    expect 2 "invalid value '1:inf'" simulate "$T/good.json" $M --measured 1:inf
    expect 2 "invalid value '1:5x'" simulate "$T/good.json" $M --measured 1:5x
    expect 2 "invalid value 'inf'" simulate "$T/good.json" --claim-ns inf
    expect 0 "" simulate "$T/good.json" $M --measured 1:0.01 --json
    # -o -: the curves as JSON on standard output (the table on stderr), equal to -o FILE's
    expect 0 "" simulate "$T/good.json" --procs 1,2 --schedule fixed:1 $M -o -
    cp "$T/out" "$T/curves.json"
    pycheck "$T/curves.json" "d['kind'] == 'rtrt-scaling' and d['series'][0]['frame_ms'] == [0.01, 0.006]" "simulate -o -: not the curves"
    grep -q "rtrt simulate: s, 4 tiles" "$T/err" && ok || bad "simulate -o -: the table is not on stderr: $(cat "$T/err")"
    expect 0 "" simulate "$T/good.json" --procs 1,2 --schedule fixed:1 $M -o "$T/curves-file.json"
    # the same text (both in json_out's layout, opening with "version")
    python3 -c 'import sys; a, b = (open(p).read() for p in sys.argv[1:]); sys.exit(a != b or not a.startswith("{\"version\": "))' "$T/curves.json" "$T/curves-file.json" &&
        ok || bad "simulate -o - is not what -o FILE writes"
    expect 2 "--json and -o -" simulate "$T/good.json" $M -o - --json
    ;;
view)
    # the viewer's --json line, on a private virtual display (not xvfb-run:
    # its clean-up can fail under load and replace the status with 5)
    . "$(dirname "$0")/xvfb.sh"
    xvfb_start || exit 1
    for mode in framed frameless; do
        flag=""; [ $mode = frameless ] && flag=--frameless
        (cd "$T" && timeout -k 2 120 "$RTRT" view --size 160x120 --threads 2 --benchmark-camera --frames 6 $flag --json \
            >"$T/out" 2>"$T/err")
        st=$?
        [ "$st" = 0 ] && ok || bad "view --json $flag: status $st: $(head -c 300 "$T/err")"
        tail -1 "$T/out" >"$T/view.json"
        pycheck "$T/view.json" "d['frames'] >= 6 and d['mode'] == '$mode' and d['width'] == 160 and d['height'] == 120 and d['threads'] == 2 and d['frame_ms_median'] >= 0" \
            "view --json $flag: frames, mode, size or threads wrong"
    done
    kill $XPID 2>/dev/null
    ;;
interrupt)
    # Ctrl-C during a long replay: answered between replays, exit 130, said so
    python3 -c 'import json, sys; json.dump({"kind": "rtrt-tile-costs", "scene": "big", "job_timing": True,
        "costs_ns": [1000 + i % 97 for i in range(1 << 22)]}, open(sys.argv[1], "w"))' "$T/big.json"
    # overheads given: the replays alone run (the measurements take a while on a loaded machine)
    "$RTRT" simulate "$T/big.json" --tune --claim-ns 40 --serial-ns 100 --barrier-ns 20 -o "$T/out.json" >/dev/null 2>"$T/err" &
    pid=$!
    sleep 1.5
    if kill -0 $pid 2>/dev/null; then
        kill -INT $pid
        n=0
        while kill -0 $pid 2>/dev/null && [ $n -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
        kill -0 $pid 2>/dev/null && { bad "simulate still running 5 s after SIGINT"; kill -9 $pid; }
        wait $pid
        st=$?
        [ "$st" = 130 ] && ok || bad "simulate after SIGINT: status $st, expected 130"
        grep -q "interrupted" "$T/err" && ok || bad "simulate after SIGINT did not say so: $(cat "$T/err")"
        [ ! -e "$T/out.json" ] && ok || bad "simulate after SIGINT wrote its output"
    else
        bad "simulate of 2^22 tiles finished within 1.5 s (make the job bigger)"
    fi
    ;;
no_job_timing)
    # bench refuses to write times it does not measure
    expect 2 "--no-job-timing cannot be combined with --trace" bench --size 32x8 --frames 1 --no-job-timing --trace "$T/t.json"
    expect 2 "--no-job-timing cannot be combined with --tile-costs" bench --size 32x8 --frames 1 --no-job-timing --tile-costs "$T/c.json"
    [ ! -e "$T/t.json" ] && [ ! -e "$T/c.json" ] && ok || bad "a file was written"
    expect 0 "" bench --size 32x8 --frames 1 --warmup 0 --no-job-timing --json
    # a trace is held in memory until the end: a size it cannot hold is refused first
    expect 2 "use fewer --frames" bench --size 2048x2048 --frames 100000 --trace "$T/t.json"
    [ ! -e "$T/t.json" ] && ok || bad "a refused trace was written"
    ;;
*)
    echo "unknown case $CASE"
    exit 2
    ;;
esac
echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
