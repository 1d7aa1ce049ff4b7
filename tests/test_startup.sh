#!/bin/sh
# test_startup.sh — the libraries a command does not need are not loaded:
# libembree3 (and the TBB it brings) only for `--accel embree`, as assimp
# only for a mesh it reads, teem and libnifti2 only for a NRRD or NIfTI
# volume, OpenEXRCore only for an EXR written, libpng only for a 16-bit
# PNG (8-bit ones are zlib's alone), stb_image only for an image texture, and Open MPI's libmpi only
# in a rank of an mpirun job (the MPI module, rtrt_mpi.so). Checked from
# ld.so's own log (LD_DEBUG=files), which names every object it maps.
#   test_startup.sh RTRT [embree|-] [MPIRUN|-]
#   (embree: the build has the backend; MPIRUN: it has the MPI module)
set -eu
rtrt=$1
have_embree=${2:-}
[ "$have_embree" = - ] && have_embree=
mpirun=${3:-}
[ "$mpirun" = - ] && mpirun=
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

loaded() { # loaded LOG: the objects ld.so mapped, one a line
    sed -n 's/.*file=\([^ ]*\) \[0\]; *generating link map.*/\1/p' "$1" | sort -u
}

LD_DEBUG=files "$rtrt" --version >/dev/null 2>"$dir/version.log"
LD_DEBUG=files "$rtrt" render --size 16x16 -o "$dir/room.png" >/dev/null 2>"$dir/room.log"
for c in version room; do
    n=$(loaded "$dir/$c.log" | wc -l)
    [ "$n" -gt 3 ] || fail "$c: ld.so's log names only $n objects (is LD_DEBUG honoured?)"
    if loaded "$dir/$c.log" | grep -E 'libembree|libtbb|libassimp|libmpi|libopen-pal|rtrt_mpi|libteem|libbz2|libOpenEXR|libnifti|libznz|libpng|libstb'; then fail "$c loaded the libraries above"; fi
done
[ -s "$dir/room.png" ] || fail "the room was not written"
if [ "$have_embree" = embree ]; then
    LD_DEBUG=files "$rtrt" render --size 16x16 --accel embree -o "$dir/e.png" >/dev/null 2>"$dir/e.log"
    loaded "$dir/e.log" | grep -q libembree3 || fail "--accel embree rendered without loading libembree3"
    [ -s "$dir/e.png" ] || fail "the embree room was not written"
fi
# a NIfTI volume (mricron-data's ch2, where it is installed) opens libnifti2
. "$(dirname "$0")/../scripts/data_paths.sh"
if [ -f "$CH2" ]; then
    LD_DEBUG=files "$rtrt" info "$CH2" >/dev/null 2>"$dir/n.log" || fail "rtrt info $CH2: $(grep -v '^ *[0-9]*:' "$dir/n.log" | tail -3)"
    loaded "$dir/n.log" | grep -q 'libnifti2' || fail "a NIfTI volume was read without loading libnifti2"
fi
# an EXR output opens OpenEXRCore (where the build has EXR output at all)
if LD_DEBUG=files "$rtrt" render --size 16x16 --quiet -o "$dir/e.exr" >/dev/null 2>"$dir/x.log"; then
    loaded "$dir/x.log" | grep -q 'libOpenEXRCore' || fail "an EXR was written without loading libOpenEXRCore"
fi
# a 16-bit PNG opens libpng; an image texture (a 2x2 PPM) stb_image
LD_DEBUG=files "$rtrt" render --size 16x16 --quiet --bit-depth 16 -o "$dir/r16.png" >/dev/null 2>"$dir/p.log" ||
    fail "rtrt render --bit-depth 16: $(grep -v '^ *[0-9]*:' "$dir/p.log" | tail -3)"
loaded "$dir/p.log" | grep -q 'libpng16' || fail "a 16-bit PNG was written without loading libpng"
[ -s "$dir/r16.png" ] || fail "the 16-bit PNG was not written"
printf 'P6\n2 2\n255\n' >"$dir/t.ppm"
printf '\377\0\0\0\377\0\0\0\377\377\377\377' >>"$dir/t.ppm"
cat >"$dir/tex.json" <<'JSON'
{"camera": {"eye": [0, 0, 4], "look": [0, 0, 0], "fov": 40},
 "textures": {"img": {"type": "image", "file": "t.ppm"}},
 "materials": {"a": {"type": "diffuse", "color": [1, 1, 1], "texture": "img"}},
 "lights": [{"type": "point", "position": [2, 4, 4], "color": [1, 1, 1]}],
 "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "a"}]}
JSON
LD_DEBUG=files "$rtrt" render "$dir/tex.json" --size 16x16 --quiet -o "$dir/tex.png" >/dev/null 2>"$dir/t.log" ||
    fail "rtrt render tex.json: $(grep -v '^ *[0-9]*:' "$dir/t.log" | tail -3)"
loaded "$dir/t.log" | grep -q 'libstb' || fail "an image texture was read without loading stb_image"
[ -s "$dir/tex.png" ] || fail "the textured sphere was not written"
# a NRRD volume (8^3 bytes, raw) is what opens teem
printf 'NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n' >"$dir/v.nrrd"
head -c 512 /dev/urandom >>"$dir/v.nrrd"
LD_DEBUG=files "$rtrt" render "$dir/v.nrrd" --size 16x16 --quiet -o "$dir/v.png" >/dev/null 2>"$dir/v.log" ||
    fail "rtrt render v.nrrd: $(grep -v '^ *[0-9]*:' "$dir/v.log" | tail -3)"
loaded "$dir/v.log" | grep -q 'libteem' || fail "a NRRD volume rendered without loading libteem"
[ -s "$dir/v.png" ] || fail "the NRRD volume was not written"
if [ -n "$mpirun" ]; then
    # the other side: a rank maps the module and libmpi (rank 0 keeps its
    # stderr, so the log is rank 0's), and the job still renders
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 60 "$mpirun" --oversubscribe --allow-run-as-root \
        -np 2 env LD_DEBUG=files "$rtrt" render --size 16x16 --quiet -o "$dir/m.png" >/dev/null 2>"$dir/m.log" ||
        fail "mpirun -np 2 rtrt render: $(grep -v '^ *[0-9]*:' "$dir/m.log" | tail -3)"
    loaded "$dir/m.log" | grep -q 'rtrt_mpi\.so' || fail "a rank of a 2-rank job did not load rtrt_mpi.so"
    loaded "$dir/m.log" | grep -q 'libmpi\.so' || fail "a rank of a 2-rank job did not load libmpi"
    cmp -s "$dir/room.png" "$dir/m.png" || fail "the 2-rank room is not the single-process one"
fi
echo "startup: --version and a bvh render load no Embree, TBB, assimp, teem, libnifti2, OpenEXR, libpng, stb_image or libmpi; a NRRD loads teem, a NIfTI libnifti2, an EXR OpenEXRCore, a 16-bit PNG libpng, an image texture stb_image${have_embree:+; --accel embree loads libembree3}${mpirun:+; a 2-rank job loads rtrt_mpi.so and libmpi}"
