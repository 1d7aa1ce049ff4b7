#!/bin/sh
# run_fuzz.sh HARNESS CORPUS SECONDS [extra libFuzzer flags] — every input of
# the checked-in CORPUS, then SECONDS of fresh inputs (kept in a scratch
# folder, removed after, or in $FUZZ_WORK: the checked-in corpus is never
# modified). A crash,
# leak, timeout (10 s an input) or allocation over 1 GB fails; the input that
# did it is left as ./fuzz-artifacts/<harness>-crash-* to add to the corpus.
set -u
h=$1 corpus=$2 secs=$3
shift 3
name=$(basename "$h")
[ -d "$corpus" ] || { echo "run_fuzz: no corpus folder $corpus"; exit 1; }
scratch=$(mktemp -d "${TMPDIR:-/tmp}/rtrt-fuzz-corpus.XXXXXX") || exit 1
trap 'rm -rf "$scratch"' EXIT INT TERM
# FUZZ_WORK (make fuzz): a folder that keeps the new inputs instead
work=${FUZZ_WORK:-$scratch}
mkdir -p fuzz-artifacts
here=$(cd "$(dirname "$0")" && pwd)
export LSAN_OPTIONS="suppressions=$here/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# the suppressions match library frames that only a slow unwind sees
# through libstdc++ (assimp's): only the mesh harness needs it
case $name in fuzz_mesh*) export ASAN_OPTIONS="fast_unwind_on_malloc=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}" ;; esac
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
# the harnesses write each input to a file: in memory where there is room
[ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ] && export TMPDIR=/dev/shm
# the format's words, where a dictionary exists (tests/fuzz/NAME.dict)
dict=$here/${name#fuzz_}.dict
[ -f "$dict" ] && set -- -dict="$dict" "$@"
# one job; inputs up to 16 KB; stdout/stderr of the code under test closed
# (close_fd_mask=3) so the log holds libFuzzer's lines and any report
"$h" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=16384 \
    -close_fd_mask=3 -print_final_stats=1 -artifact_prefix="fuzz-artifacts/$name-" "$@" "$work" "$corpus" \
    > "$scratch/log" 2>&1
rc=$?
grep -v 'NEW \|REDUCE \|pulse ' "$scratch/log" | tail -40
if [ "$rc" != 0 ] || ! grep -q '^Done [0-9]* runs' "$scratch/log"; then
    echo "run_fuzz: $name FAILED (exit status $rc)"
    exit 1
fi
echo "run_fuzz: $name passed"
