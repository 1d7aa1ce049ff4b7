#!/bin/sh
# deps.sh — installs the Debian packages rtrt needs, when missing.
# Usage: deps.sh [build|test]
#   build: what compiling needs (libraries and tools; SDL2 is optional: without
#          it no viewer module is built; Embree 3 (libembree-dev) too: without
#          it there is no `--accel embree`; OpenEXR (libopenexr-dev) too: without
#          it there is no -o OUT.exr; GDCM (libgdcm-dev, with g++ for its
#          small C++ shim) too: without it DICOM series are refused).
#   test:  build's packages plus what the suite uses: the virtual X server and
#          xdotool for the viewer tests, rsvg for plots, clang for the fuzzers,
#          ffmpeg (and its ffprobe) for the MP4 animation test,
#          and the data packages the tests read (tachyon-doc: the MRI,
#          mricron-data: ch2.nii.gz, assimp-testmodels: broken and odd models),
#          numpy with pytest for the Python module's tests (python.module),
#          and pydicom, which makes the DICOM series the tests read.
# As root it runs apt-get itself. Otherwise it prints the install line and
# goes on: the build then says what it could not find.
set -eu
what=${1:-build}
need="gcc make cmake pkg-config python3 libpng-dev zlib1g-dev libnifti2-dev libteem-dev libcjson-dev libyaml-dev libassimp-dev libstb-dev libsdl2-dev libsdl2-ttf-dev fonts-dejavu-core libembree-dev libopenexr-dev g++ libgdcm-dev libopenmpi-dev"
if [ "$what" = test ]; then
    # clang brings libFuzzer only through a recommended package: name it
    need="$need librsvg2-bin xvfb xdotool clang libclang-rt-14-dev openmpi-bin tachyon-doc mricron-data assimp-testmodels python3-numpy python3-pytest ffmpeg python3-pydicom"
fi
if ! command -v dpkg-query >/dev/null 2>&1; then
    echo "deps.sh: not a Debian system; make sure these (or their equivalents) are installed: $need" >&2
    exit 0
fi
missing=""
for p in $need; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
    echo "rtrt: missing Debian packages:$missing" >&2
    echo "      install them with:  sudo apt-get install -y$missing" >&2
    [ "$what" = test ] && exit 1
    exit 0
fi
echo "installing:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >/dev/null || true
apt-get install -y -q --no-install-recommends $missing >/dev/null
