#!/bin/sh
# tachyon_compare.sh — rtrt against Tachyon (Debian tachyon-bin-nox) on
# the same triangles and camera: tachyon-doc's tetra.dat (4,096 triangles,
# 512x512), converted by bench/tachyon_scene.py. Whole process, start to
# exit, the two alternating run by run; prints each side's median wall and
# CPU seconds and their ratio, and the frame / ray-tracing times each
# reports itself. With BASE_BUILD_DIR (another build, e.g. the commit
# before a change), its rtrt runs in the same rounds too, and the ratios
# of the two builds are printed: before and after measured together.
#
#   sh bench/tachyon_compare.sh [BUILD_DIR] [ROUNDS] [THREADS] [BASE_BUILD_DIR]
set -eu
build=${1:-build}
rounds=${2:-7}
threads=${3:-2}
base=${4:-}
scene=/usr/share/doc/tachyon/examples/scenes/tetra.dat
[ -f "$scene" ] || { echo "needs $scene (apt-get install tachyon-doc)" >&2; exit 2; }
command -v tachyon >/dev/null || { echo "needs tachyon (apt-get install tachyon-bin-nox)" >&2; exit 2; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
python3 "$(dirname "$0")/tachyon_scene.py" "$scene" "$dir"
python3 - "$build/rtrt" "$dir" "$rounds" "$threads" "$scene" "${base:+$base/rtrt}" <<'PY'
import os, re, resource, statistics, subprocess, sys, time
rtrt, d, rounds, threads, scene, base = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6]
cmds = {
    "rtrt": [rtrt, "render", d + "/tetra.json", "--threads", threads, "-o", d + "/rtrt.png"],
    "tachyon": ["tachyon", scene, "-numthreads", threads, "-format", "PNG", "-o", d + "/tachyon.png"],
}
if base:
    cmds["base"] = [base, "render", d + "/tetra.json", "--threads", threads, "-o", d + "/base.png"]
wall = {k: [] for k in cmds}
cpu = {k: [] for k in cmds}
own = {k: [] for k in cmds}
for r in range(rounds + 1):  # round 0 warms the caches and is not counted
    for k, c in cmds.items():
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        out = subprocess.run(c, capture_output=True, text=True, check=True)
        w = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r == 0:
            continue
        wall[k].append(w)
        cpu[k].append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        text = out.stdout + out.stderr
        m = re.search(r"frame ([0-9.]+) ms", text) if k != "tachyon" else re.search(r"Ray Tracing Time:\s+([0-9.]+)", text)
        if m:
            own[k].append(float(m.group(1)) / (1000 if k != "tachyon" else 1))
med = statistics.median
for k in cmds:
    print("%-8s whole process: wall %.3f s, cpu %.3f s (median of %d); its own frame / ray-tracing time %.4f s"
          % (k, med(wall[k]), med(cpu[k]), rounds, med(own[k]) if own[k] else float("nan")))
# the least of each: on a shared machine the median mixes in the rounds
# where another process held a core
for k in cmds:
    print("%-8s least: wall %.3f s, cpu %.3f s; its own frame / ray-tracing time %.4f s"
          % (k, min(wall[k]), min(cpu[k]), min(own[k]) if own[k] else float("nan")))
print("tachyon / rtrt: whole-process wall %.2fx, cpu %.2fx; ray tracing / frame %.2fx (least / least %.2fx)"
      % (med(wall["tachyon"]) / med(wall["rtrt"]), med(cpu["tachyon"]) / med(cpu["rtrt"]),
         med(own["tachyon"]) / med(own["rtrt"]) if own["rtrt"] and own["tachyon"] else float("nan"),
         min(own["tachyon"]) / min(own["rtrt"]) if own["rtrt"] and own["tachyon"] else float("nan")))
if base:
    print("tachyon / base: whole-process wall %.2fx, cpu %.2fx; ray tracing / frame %.2fx (least / least %.2fx)"
          % (med(wall["tachyon"]) / med(wall["base"]), med(cpu["tachyon"]) / med(cpu["base"]),
             med(own["tachyon"]) / med(own["base"]) if own["base"] and own["tachyon"] else float("nan"),
             min(own["tachyon"]) / min(own["base"]) if own["base"] and own["tachyon"] else float("nan")))
    print("rtrt / base (after / before): whole-process wall %.2fx, cpu %.2fx; frame %.2fx (least / least %.2fx)"
          % (med(wall["rtrt"]) / med(wall["base"]), med(cpu["rtrt"]) / med(cpu["base"]),
             med(own["rtrt"]) / med(own["base"]) if own["rtrt"] and own["base"] else float("nan"),
             min(own["rtrt"]) / min(own["base"]) if own["rtrt"] and own["base"] else float("nan")))
PY
