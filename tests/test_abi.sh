#!/bin/sh
# test_abi.sh — librtrt.so exports exactly the functions include/rtrt.h
# declares: nothing internal leaks (src/librtrt.map keeps rtrt_* only, and
# internal functions never start with rtrt_), nothing declared is missing.
# Usage: test_abi.sh LIBRTRT.so RTRT_H CC
set -u
LIB=$1
H=$2
CC=${3:-cc}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
# the header's functions: the preprocessed declarations (comments and
# macros gone, the X-macro lists expanded)
"$CC" -E -P -x c "$H" | tr -s ' \t\n' ' ' | grep -o '[A-Za-z_][A-Za-z0-9_]* *(' | sed 's/ *($//' |
    grep '^rtrt_' | sort -u >"$T/declared"
nm -D --defined-only "$LIB" | awk '$2 == "T" || $2 == "W" {print $3}' | sed 's/@.*//' | sort -u >"$T/exported"
nm -D --defined-only "$LIB" | awk '$2 != "T" && $2 != "W" && $2 != "A" {print}' >"$T/other"
fails=0
extra=$(comm -13 "$T/declared" "$T/exported")
missing=$(comm -23 "$T/declared" "$T/exported")
[ -z "$extra" ] || { echo "FAIL: exported but not in rtrt.h:" $extra; fails=1; }
[ -z "$missing" ] || { echo "FAIL: declared in rtrt.h but not exported:" $missing; fails=1; }
[ ! -s "$T/other" ] || { echo "FAIL: data symbols exported:"; cat "$T/other"; fails=1; }
[ "$(wc -l <"$T/declared")" -gt 50 ] || { echo "FAIL: only $(wc -l <"$T/declared") functions found in $H"; fails=1; }
readelf -d "$LIB" | grep -q 'SONAME.*librtrt\.so\.0' || { echo "FAIL: no SONAME librtrt.so.0"; fails=1; }
echo "$(wc -l <"$T/exported") functions exported, $(wc -l <"$T/declared") declared"
exit $fails
