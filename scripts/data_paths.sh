# data_paths.sh — where the two real data sets are, for the tests, the
# benchmarks and the scripts (sourced, not run). Both come as Debian
# packages that scripts/deps.sh installs; RTRT_DATA may name a folder that
# holds both files instead (brain.256x256x109 and ch2.nii.gz).
if [ -n "${RTRT_DATA:-}" ]; then
    MRI="$RTRT_DATA/brain.256x256x109"
    CH2="$RTRT_DATA/ch2.nii.gz"
else
    MRI=/usr/share/doc/tachyon/examples/scenes/vol/brain.256x256x109   # tachyon-doc
    CH2=/usr/share/mricron/templates/ch2.nii.gz                         # mricron-data
fi
