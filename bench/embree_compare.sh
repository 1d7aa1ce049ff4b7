#!/bin/sh
# embree_compare.sh — rtrt's two backends side by side (issue 11): frame ms
# and Mrays/s of `--accel bvh` against `--accel embree`, full shading and
# eyelight, on the default room, scenes/large-mesh.json (1M triangles) and
# scenes/meshes/trefoil.obj, at 1024x1024. The two sides alternate run by
# run and each keeps its least frame time over the rounds (the run least
# disturbed by the other tenants of a shared machine); Mrays/s is that
# run's rays over its least frame time. Then load + build time of each
# backend (rtrt info), and Embree's own `viewer` (Debian embree-tools,
# single rays, headless through --benchmark) with eyelight on the trefoil
# and on the Stanford bunny (Debian libcgal-demo's bunny00.off, 75,408
# triangles: the issue's scanned mesh) from the same camera, beside rtrt's
# eyelight on both backends.
# Usage: sh bench/embree_compare.sh [BUILD_DIR] [ROUNDS] [FRAMES]
set -eu
B=${1:-build}
ROUNDS=${2:-3}
FRAMES=${3:-5}
R="$B/rtrt"
SIZE=1024x1024
THREADS=${THREADS:-$(nproc)}
if ! "$R" info scenes/room.json --accel embree >/dev/null 2>&1; then
    echo "embree_compare.sh: $R has no embree backend (build with libembree-dev installed)" >&2
    exit 1
fi
# the trefoil's camera, for rtrt and Embree's viewer alike
TREFOIL_CAM="--eye 0,-0.47,12 --look 0,-0.47,0 --up 0,1,0 --fov 40"

# one bench run: prints "MIN_MS RAYS_PER_FRAME"
run() {
    # captured first, parsed after: a python3 starting on the pipe while
    # frames render takes a core from them (frames 1.5-2.5x slower on 2 cores)
    out=$("$R" bench "$@" --size $SIZE --threads "$THREADS" --frames "$FRAMES" --warmup 1 --json)
    echo "$out" | python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["frame_ms"]["min"], j["rays_per_frame"])'
}

echo "rtrt bvh vs embree: $SIZE, $THREADS threads, $ROUNDS alternating rounds of $FRAMES frames, least frame time"
printf '%-28s %-9s %10s %9s %10s %9s %12s\n' input shade "bvh ms" "Mrays/s" "embree ms" "Mrays/s" "bvh/embree"
for input in room scenes/large-mesh.json scenes/meshes/trefoil.obj; do
    case $input in
    room) args= ;;
    *trefoil.obj) args="$input $TREFOIL_CAM" ;;
    *) args=$input ;;
    esac
    for shade in full eyelight; do
        bb=; be=; rb=0; re=0
        for round in $(seq "$ROUNDS"); do
            # shellcheck disable=SC2086
            set -- $(run $args --shade $shade --accel bvh) $(run $args --shade $shade --accel embree)
            bb=$(echo "$1 ${bb:-$1}" | awk '{print ($1 < $2) ? $1 : $2}')
            be=$(echo "$3 ${be:-$3}" | awk '{print ($1 < $2) ? $1 : $2}')
            rb=$2
            re=$4
        done
        echo "$input $shade $bb $rb $be $re" | awk '{printf "%-28s %-9s %10.2f %9.2f %10.2f %9.2f %11.3fx\n",
            $1, $2, $3, $4 / $3 / 1000, $5, $6 / $5 / 1000, $5 / $3}'
    done
done
echo "(bvh/embree: Embree's frame time over the BVH's, above 1 where rtrt's own BVH is faster)"

echo
echo "load + build (rtrt info, whole scene; alternating, least of $ROUNDS)"
for input in scenes/room.json scenes/large-mesh.json; do
    lb=; le=
    for round in $(seq "$ROUNDS"); do
        a=$("$R" info "$input" --accel bvh --json); a=$(echo "$a" | python3 -c 'import json,sys; print(json.load(sys.stdin)["load_seconds"])')
        b=$("$R" info "$input" --accel embree --json); b=$(echo "$b" | python3 -c 'import json,sys; print(json.load(sys.stdin)["load_seconds"])')
        lb=$(echo "$a ${lb:-$a}" | awk '{print ($1 < $2) ? $1 : $2}')
        le=$(echo "$b ${le:-$b}" | awk '{print ($1 < $2) ? $1 : $2}')
    done
    echo "  $input: bvh $lb s, embree $le s"
done

echo
# viewer_pair MESH VP VI VU: Embree's viewer and rtrt's eyelight (both
# backends) on MESH from one camera, ROUNDS times, alternating
viewer_pair() {
    mesh=$1 vp=$2 vi=$3 vu=$4
    w=${SIZE%x*}
    h=${SIZE#*x}
    echo "Embree's viewer (embree-tools), eyelight, $mesh, $SIZE, $THREADS threads, same camera"
    for round in $(seq "$ROUNDS"); do
        # --benchmark WARMUP FRAMES renders without a window and prints its figures
        # shellcheck disable=SC2086
        DISPLAY= viewer -i "$mesh" --shader eyelight --size "$w" "$h" --threads "$THREADS" \
            --vp $(echo "$vp" | tr , ' ') --vi $(echo "$vi" | tr , ' ') --vu $(echo "$vu" | tr , ' ') \
            --fov 40 --benchmark 1 "$FRAMES" 2>&1 |
            awk '/BENCHMARK_RENDER_MAX /{fps=$2} /BENCHMARK_RENDER_MRAYPS_MAX /{m=$2}
                 END {printf "  round %d: viewer best %.2f fps = %.2f ms, %.2f Mrays/s\n", '"$round"', fps, 1000 / fps, m}'
        for a in bvh embree; do
            # shellcheck disable=SC2046
            set -- $(run "$mesh" --eye "$vp" --look "$vi" --up "$vu" --fov 40 --shade eyelight --accel $a)
            echo "$a $1 $2" | awk '{printf "           rtrt %-6s %.2f ms, %.2f Mrays/s\n", $1, $2, $3 / $2 / 1000}'
        done
    done
}

if command -v viewer >/dev/null 2>&1 && viewer --help 2>&1 | grep -q -- '--shader'; then
    viewer_pair scenes/meshes/trefoil.obj 0,-0.47,12 0,-0.47,0 0,1,0
    # the issue's scanned mesh: the Stanford bunny as CGAL ships it (Debian
    # libcgal-demo, 75,408 triangles), as OBJ since the viewer reads no OFF
    cgal=/usr/share/doc/libcgal-dev/data.tar.gz
    if [ -r "$cgal" ]; then
        t=$(mktemp -d)
        tar xzf "$cgal" -C "$t" data/meshes/bunny00.off
        python3 "$(dirname "$0")/off_to_obj.py" "$t/data/meshes/bunny00.off" "$t/bunny.obj"
        echo
        viewer_pair "$t/bunny.obj" 0,0.1,2.2 0,0,0 0,1,0
        rm -rf "$t"
    else
        echo "the scanned bunny needs Debian libcgal-demo ($cgal): skipped"
    fi
else
    echo "Embree's viewer (Debian embree-tools) not installed: skipped"
fi
