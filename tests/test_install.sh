#!/bin/sh
# test_install.sh — rtrt installed into a temporary prefix works as a
# package: `cmake --install` puts every file in place; the installed tool
# runs on the installed library (not the build tree's) and finds the
# installed viewer module; a program outside the tree builds against it
# with `pkg-config --cflags --libs rtrt` and with CMake's find_package(rtrt),
# and both render the image the installed tool renders (byte for byte); the
# man page and the bash completion list every option of --help.
# Usage: test_install.sh BUILD_DIR SOURCE_DIR [CASE]   (cases: install docs)
# EMBED_CFLAGS: extra compiler/linker flags for the outside program (the
# build's sanitizers, so it can link a sanitized librtrt).
set -u
B=$1
S=$2
CASE=${3:-install}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
passes=0
ok() { passes=$((passes + 1)); }
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }
P="$T/prefix"

case $CASE in
install)
    cmake --install "$B" --prefix "$P" >"$T/install.log" 2>&1 || { cat "$T/install.log"; bad "cmake --install failed"; }
    LIBDIR=$(sed -n 's/^libdir=\${prefix}\///p' "$B/rtrt.pc")
    for f in bin/rtrt "$LIBDIR/librtrt.so" "$LIBDIR/librtrt.so.0" include/rtrt.h "$LIBDIR/pkgconfig/rtrt.pc" \
        "$LIBDIR/cmake/rtrt/rtrtConfig.cmake" "$LIBDIR/cmake/rtrt/rtrtConfigVersion.cmake" share/man/man1/rtrt.1 \
        share/bash-completion/completions/rtrt lib/python3/dist-packages/rtrt/__init__.py \
        lib/python3/dist-packages/rtrt/_libdir.py; do
        [ -e "$P/$f" ] && ok || bad "not installed: $f"
    done
    # the SONAME and the real file behind the two links
    readelf -d "$P/$LIBDIR/librtrt.so" | grep -q 'SONAME.*\[librtrt\.so\.0\]' && ok || bad "librtrt.so has no SONAME librtrt.so.0"
    real=$(readlink -f "$P/$LIBDIR/librtrt.so")
    case $real in */librtrt.so.0.*.*) ok ;; *) bad "librtrt.so does not lead to librtrt.so.0.MINOR.PATCH: $real" ;; esac
    # the installed tool runs on the installed library, wherever the build tree is
    ldd "$P/bin/rtrt" | grep 'librtrt\.so\.0' | grep -qF "$P/" && ok || bad "installed rtrt does not use the installed librtrt: $(ldd "$P/bin/rtrt" | grep librtrt)"
    "$P/bin/rtrt" --version >"$T/v" 2>&1 && grep -q "^rtrt [0-9]*\.[0-9]*\.[0-9]* (librtrt " "$T/v" && ok ||
        bad "installed rtrt --version: $(cat "$T/v")"
    if [ -e "$B/rtrt_view.so" ]; then
        [ -e "$P/$LIBDIR/rtrt/rtrt_view.so" ] && ok || bad "the viewer module is not installed"
        # --help is printed by the module: the installed tool found it
        "$P/bin/rtrt" view --help >"$T/vh" 2>&1 && grep -q "^controls:" "$T/vh" && ok ||
            bad "installed rtrt view --help: $(head -3 "$T/vh")"
    fi
    "$P/bin/rtrt" render --size 64x48 --threads 2 --quiet -o "$T/cli.png" && ok || bad "installed rtrt render failed"
    if [ -e "$B/rtrt_mpi.so" ]; then
        # the MPI driver is a module: installed beside the viewer's, and
        # neither the tool nor the library needs libmpi to start
        [ -e "$P/$LIBDIR/rtrt/rtrt_mpi.so" ] && ok || bad "the MPI module is not installed"
        if readelf -d "$P/bin/rtrt" "$P/$LIBDIR/librtrt.so" | grep 'NEEDED.*libmpi'; then bad "rtrt or librtrt needs libmpi"; else ok; fi
        # a 2-rank job of the installed tool finds the installed module
        if command -v mpirun >/dev/null; then
            OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 60 mpirun --oversubscribe --allow-run-as-root -np 2 \
                "$P/bin/rtrt" render --size 64x48 --threads 2 --quiet -o "$T/mpi.png" >"$T/mpi.log" 2>&1 &&
                cmp -s "$T/cli.png" "$T/mpi.png" && ok || bad "installed rtrt under mpirun -np 2: $(tail -3 "$T/mpi.log")"
        fi
    fi

    # the installed Python module loads the installed library (no RTRT_LIBRARY)
    if [ -n "${RTRT_PYTHON:-}" ]; then
        env -u RTRT_LIBRARY PYTHONPATH="$P/lib/python3/dist-packages" LD_PRELOAD="${RTRT_PYTHON_PRELOAD:-}" ASAN_OPTIONS=detect_leaks=0 \
            "$RTRT_PYTHON" -c 'import sys, rtrt; print(rtrt._lib.lib._name); sys.exit(not rtrt._lib.lib._name.startswith(sys.argv[1]))' \
            "$P/" >"$T/py" 2>&1 && ok || bad "installed python module: $(cat "$T/py")"
    fi

    # 1. pkg-config
    export PKG_CONFIG_PATH="$P/$LIBDIR/pkgconfig"
    [ "$(pkg-config --modversion rtrt)" = "$(sed -n 's/^rtrt \([0-9.]*\) .*/\1/p' "$T/v")" ] && ok ||
        bad "pkg-config --modversion rtrt: $(pkg-config --modversion rtrt 2>&1)"
    # shellcheck disable=SC2046,SC2086
    if cc -std=c11 -Wall -Wextra -Werror ${EMBED_CFLAGS:-} -o "$T/embed_pc" "$S/tests/embed/embed_room.c" \
        $(pkg-config --cflags --libs rtrt) 2>"$T/cc.log"; then
        ok
        LD_LIBRARY_PATH="$P/$LIBDIR" "$T/embed_pc" "$T/pc.png" >"$T/pc.out" 2>&1 && ok || bad "embed (pkg-config) failed: $(cat "$T/pc.out")"
        cmp -s "$T/pc.png" "$T/cli.png" && ok || bad "embed (pkg-config) image differs from rtrt render's"
        grep -q "centre pixel [0-9]* [0-9]* [0-9]* 255$" "$T/pc.out" && ok || bad "embed (pkg-config) output: $(cat "$T/pc.out")"
    else
        bad "cc with pkg-config --cflags --libs rtrt: $(cat "$T/cc.log")"
    fi

    # 2. find_package(rtrt): the imported target rtrt::rtrt
    if cmake -S "$S/tests/embed" -B "$T/cm" -DCMAKE_PREFIX_PATH="$P" -DCMAKE_BUILD_TYPE=Release \
        "-DCMAKE_C_FLAGS=${EMBED_CFLAGS:-}" >"$T/cm.log" 2>&1 && cmake --build "$T/cm" >>"$T/cm.log" 2>&1; then
        ok
        # no LD_LIBRARY_PATH: CMake gives the program the imported library's RPATH
        "$T/cm/embed_room" "$T/cm.png" >"$T/cm.out" 2>&1 && ok || bad "embed (find_package) failed: $(cat "$T/cm.out")"
        cmp -s "$T/cm.png" "$T/cli.png" && ok || bad "embed (find_package) image differs from rtrt render's"
        cmp -s "$T/cm.out" "$T/pc.out" && ok || bad "the two programs print different pixels"
    else
        bad "find_package(rtrt) project: $(tail -20 "$T/cm.log")"
    fi
    ;;
docs)
    # man page and completion: generated from the option table, so every
    # option --help lists for a command is in both
    M="$B/rtrt.1"
    C="$B/rtrt.bash-completion"
    [ -s "$M" ] && [ -s "$C" ] && ok || bad "rtrt.1 or rtrt.bash-completion was not generated"
    "$B/rtrt" --man | cmp -s - "$M" && ok || bad "rtrt.1 is not what rtrt --man prints"
    if command -v man >/dev/null 2>&1; then
        MANWIDTH=100 man -l "$M" >"$T/man.txt" 2>"$T/man.err" && [ ! -s "$T/man.err" ] && ok || bad "man -l rtrt.1: $(head -3 "$T/man.err")"
    fi
    for cmd in render bench "bench barrier" info simulate plot view; do
        # shellcheck disable=SC2086
        "$B/rtrt" $cmd --help >"$T/help" 2>&1
        opts=$(sed -n 's/^  \(-[-a-z]*\).*/\1/p' "$T/help" | sort -u)
        [ -n "$opts" ] || { [ "$cmd" = view ] && [ ! -e "$B/rtrt_view.so" ] && continue; bad "$cmd --help lists no options"; continue; }
        for o in $opts; do
            grep -q "^\.B $(echo "$o" | sed 's/-/\\\\-/g')\( \|$\)" "$M" || { bad "rtrt.1 lacks $cmd $o"; continue; }
            # what bash offers after `rtrt CMD` for the option's first letters
            words=$(bash -c '. "$1"; shift; COMP_WORDS=(rtrt "$@"); COMP_CWORD=$(($# )); _rtrt; printf "%s\n" "${COMPREPLY[@]}"' \
                sh "$C" $cmd "$o")
            echo "$words" | grep -qx -- "$o" || bad "completion of 'rtrt $cmd $o' does not offer $o: $words"
        done
        ok
    done
    # commands complete, and a FILE option completes paths
    words=$(bash -c '. "$1"; COMP_WORDS=(rtrt re); COMP_CWORD=1; _rtrt; printf "%s\n" "${COMPREPLY[@]}"' sh "$C")
    [ "$words" = render ] && ok || bad "completion of 'rtrt re': $words"
    touch "$T/pic-a.png"
    words=$(cd "$T" && bash -c '. "$1"; COMP_WORDS=(rtrt render -o pic-); COMP_CWORD=3; _rtrt; printf "%s\n" "${COMPREPLY[@]}"' sh "$C")
    [ "$words" = pic-a.png ] && ok || bad "completion of 'rtrt render -o pic-': $words"
    ;;
*)
    echo "unknown case $CASE"
    exit 2
    ;;
esac
echo "$passes passed, $fails failed"
[ "$fails" -eq 0 ]
