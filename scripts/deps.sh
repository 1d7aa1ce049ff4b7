#!/bin/sh
# deps.sh — installs the Debian packages rtrt needs, when missing.
# As root it runs apt-get itself; otherwise it prints the command and stops.
set -eu
need="gcc make cmake pkg-config python3 libpng-dev zlib1g-dev libnifti2-dev libteem-dev libcjson-dev libyaml-dev libassimp-dev libstb-dev librsvg2-bin libsdl2-dev libsdl2-ttf-dev fonts-dejavu-core xvfb xdotool"
missing=""
for p in $need; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" != 0 ]; then
    echo "rtrt needs these Debian packages:$missing" >&2
    echo "run:  sudo apt-get install -y$missing" >&2
    exit 1
fi
echo "installing:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >/dev/null || true
apt-get install -y -q --no-install-recommends $missing >/dev/null
