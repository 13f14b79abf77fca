#!/bin/bash
# same_meshes.sh: do two builds of vdb_bcc make the same meshes, byte for byte, on the weld and
# snap cases (docs/snapping.md)? For a change meant to leave the meshes as they are: build the
# old commit's vdb_bcc somewhere, then
#   scripts/same_meshes.sh OLD/vdb_bcc build/bin/vdb_bcc
# It writes each case's PLY (no normals) with both and prints the cases that differ; exit 1 if any.
# With POINT_ORDER=any, the meshes need only be the same up to how their points are numbered
# (scripts/ply_canonical.py: the same points, the same faces in the same order, corner by corner).
# Cases: level-set spheres through samples (radius 18) and not (40), Marschner-Lobb in float and
# 8 bits at an integer isovalue (samples at the isovalue: merges, some undone), two real volumes
# resampled (neghip nearest, nucleon linear; the active and allactive rules), every BCC method
# and mc, snap 0, 0.2, 0.3, 0.45.
set -u
if [ $# -ne 2 ]; then echo "usage: $0 OLD_VDB_BCC NEW_VDB_BCC" >&2; exit 2; fi
OLD=$1 NEW=$2
DIGEST=md5sum
if [ "${POINT_ORDER:-}" = any ]; then DIGEST="python3 $(cd "$(dirname "$0")" && pwd)/ply_canonical.py /dev/stdin"; fi
DATA=$(cd "$(dirname "$0")/.." && pwd)/../shared/data
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
differ=0 cases=0
one() {
    local name=$1; shift
    local a b
    a=$("$OLD" "$@" -write "$TMP/a.ply" 2>&1 >/dev/null && $DIGEST < "$TMP/a.ply") || a="failed: $(tail -1 <<<"$a")"
    b=$("$NEW" "$@" -write "$TMP/b.ply" 2>&1 >/dev/null && $DIGEST < "$TMP/b.ply") || b="failed: $(tail -1 <<<"$b")"
    cases=$((cases + 1))
    if [ "$a" != "$b" ]; then echo "differs: $name ($*)"; differ=$((differ + 1)); fi
}
for m in mt mmo mmh; do
    for s in 0 0.2 0.3 0.45; do
        one "sphere40-$m-$s" -sphere radius=40 lattice=bcc -mesh method=$m snap=$s normals=none
        one "sphere18-$m-$s" -sphere radius=18 lattice=bcc -mesh method=$m iso=0 snap=$s normals=none
        one "ml-$m-$s" -ml dim=32 lattice=bcc -mesh method=$m iso=0.5 snap=$s normals=none
        one "ml8-$m-$s" -ml dim=32 lattice=bcc bits=8 -mesh method=$m iso=128 snap=$s normals=none
        if [ -d "$DATA" ]; then
            one "neghip-$m-$s" -read "$DATA/neghip_64x64x64_uint8.raw" -tobcc filter=nearest -mesh method=$m iso=60 snap=$s normals=none
            one "neghip-allactive-$m-$s" -read "$DATA/neghip_64x64x64_uint8.raw" -tobcc filter=nearest -mesh method=$m iso=60 boundary=allactive snap=$s normals=none
            one "nucleon-$m-$s" -read "$DATA/nucleon_41x41x41_uint8.raw" -tobcc filter=linear -mesh method=$m iso=40 snap=$s normals=none
        fi
    done
done
for s in 0 0.2 0.3 0.45; do
    one "cartesian-sphere30-mc-$s" -sphere radius=30 lattice=cartesian -mesh method=mc snap=$s normals=none
    one "cartesian-ml8-mc-$s" -ml dim=40 lattice=cartesian bits=8 -mesh method=mc iso=128 snap=$s normals=none
    [ -d "$DATA" ] && one "cartesian-neghip-mc-$s" -read "$DATA/neghip_64x64x64_uint8.raw" -mesh method=mc iso=60 snap=$s normals=none
done
echo "$cases cases, $differ differ"
[ $differ -eq 0 ]
