#!/usr/bin/env bash
# mpi_mesh.sh: vdb_bcc_mpi under mpirun against vdb_bcc (issue 14, part 3). Each case writes a
# BCC volume with vdb_bcc, meshes it with vdb_bcc in one process and with vdb_bcc_mpi on NP
# ranks, and expects the same PLY file byte for byte (a stronger check than the same mesh up
# to order). The error cases expect one line on stderr, a non-zero exit and nothing written.
#   mpi_mesh.sh VDB_BCC VDB_BCC_MPI MPIEXEC NP CASE
#   CASE: sphere | pieces | welded | snapped | options | errors
set -euo pipefail
tool=$1 mpitool=$2 mpiexec=$3 np=$4 case=$5
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"

# As root (CI containers), on 2 cores with 3 ranks, and without the kernel's cross-memory
# attach (often barred in containers).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_rmaps_base_oversubscribe=1
# -q: without mpirun's own banner when a rank exits non-zero (the message is then ours alone).
mpi() { "$mpiexec" -q -np "$np" --oversubscribe "$mpitool" "$@"; }

fail() { echo "FAIL ($case, np=$np): $*" >&2; exit 1; }

# Mesh VDB with vdb_bcc and with vdb_bcc_mpi (same -mesh options, same -write options) and
# expect the same bytes and the same figures.
same() {
    local vdb=$1 write=$2
    shift 2
    "$tool" -read "$vdb" -mesh "$@" -write ref.ply $write > ref.txt
    mpi -read "$vdb" -mesh "$@" -write out.ply $write > out.txt
    cmp ref.ply out.ply || fail "-mesh $* $write: the PLY files differ"
    # The same mesh line but for the seconds, and the same weld line.
    local a b
    a=$(grep '^mesh ' ref.txt | sed 's/, [0-9.]* s$//')
    b=$(grep '^mesh ' out.txt | sed 's/, [0-9.]* s$//')
    [ "$a" = "$b" ] || fail "-mesh $*: '$a' against '$b'"
    [ "$(grep 'samples at the isovalue' ref.txt || true)" = "$(grep 'samples at the isovalue' out.txt || true)" ] ||
        fail "-mesh $*: the weld's figures differ"
    if [ "$np" = 1 ]; then grep -q "^  mpi: 1 rank, .*; one slab;" out.txt; else grep -q "^  mpi: $np ranks, .*; slabs cut at x = " out.txt; fi || fail "no mpi line"
    echo "ok: -mesh $* $write ($(grep '^wrote' out.txt))"
}

# Expect vdb_bcc_mpi ARGS... to fail with one line on stderr matching PATTERN, and no out.ply.
refused() {
    local pattern=$1
    shift
    rm -f out.ply
    if mpi "$@" > err.out 2> err.txt; then fail "$* succeeded"; fi
    [ "$(grep -c . err.txt)" = 1 ] || { cat err.txt >&2; fail "$*: not one line on stderr"; }
    grep -q -- "$pattern" err.txt || { cat err.txt >&2; fail "$*: the message does not say '$pattern'"; }
    [ ! -e out.ply ] || fail "$*: out.ply was written"
    [ -z "$(ls -A | grep '^\.' || true)" ] || fail "$*: a temporary file was left: $(ls -A)"
    echo "ok: refused $* ($(cat err.txt))"
}

case "$case" in
sphere)
    # Off the samples: every block plane can be cut, the ranks cut at their nominal starts.
    "$tool" -sphere radius=40.3 lattice=bcc -write s.vdb > /dev/null
    for m in mmh mmo mt; do same s.vdb "" method=$m; done
    # More ranks than columns of leaves: ranks with nothing to mesh.
    "$tool" -sphere radius=3.3 lattice=bcc -write tiny.vdb > /dev/null
    same tiny.vdb "" method=mmh
    ;;
pieces)
    # Each rank's stretch in pieces 6 blocks apart (BCCVDB_MPI_PIECE_BLOCKS; by default an
    # eighth of the stretch): pieces that end at cut planes, and through samples on the surface
    # (radius 96 on the lattice), candidate ends the weld keeps from being cut.
    "$tool" -sphere radius=250.3 lattice=bcc -write s.vdb > /dev/null
    "$tool" -sphere radius=96 lattice=bcc -write w.vdb > /dev/null
    # The default spacing (an eighth of the stretch, at least 16 blocks): pieces on one rank.
    same s.vdb "" method=mmh
    pieces=$(sed -n 's/.*; \([0-9]*\) piece(s) in all$/\1/p' out.txt)
    if [ "$np" = 1 ]; then [ -n "$pieces" ] && [ "$pieces" -gt 1 ] || fail "$pieces pieces on one rank by default"; fi
    export BCCVDB_MPI_PIECE_BLOCKS=6
    same s.vdb "" method=mmh
    # About 400 anchors along x hold mmh's cells here, 50 blocks: more pieces than ranks.
    pieces=$(sed -n 's/.*; \([0-9]*\) piece(s) in all$/\1/p' out.txt)
    [ -n "$pieces" ] && [ "$pieces" -gt "$np" ] || fail "$pieces pieces on $np ranks"
    same s.vdb "" method=mt
    same w.vdb "" method=mmh
    same s.vdb "format=ascii" method=mmo normals=none
    ;;
welded)
    # Samples on the surface (radius 18 on the lattice): the weld works all over, and the ranks
    # cut where it leaves a plane free, or mesh on into the next rank's slab.
    "$tool" -sphere radius=18 lattice=bcc -write w.vdb > /dev/null
    for m in mmh mt; do same w.vdb "" method=$m; done
    ;;
snapped)
    # Snapping leaves no plane free inside the surface: rank 0 meshes it all, still exactly.
    "$tool" -sphere radius=24.3 lattice=bcc -write s.vdb > /dev/null
    same s.vdb "" method=mmh snap=0.3
    ;;
options)
    # ASCII without normals, weld off, a fog-like isovalue, two volumes in one file.
    "$tool" -sphere radius=30.6 voxel=0.7 lattice=bcc -write s.vdb > /dev/null
    same s.vdb "format=ascii" method=mt normals=none
    same s.vdb "" method=mmo weld=off iso=0.5 boundary=active
    ;;
errors)
    "$tool" -sphere radius=20.3 lattice=bcc -write s.vdb > /dev/null
    refused "missing.vdb" -read missing.vdb -mesh -write out.ply
    refused "isovalue 40 lies outside" -read s.vdb -mesh iso=40 -write out.ply
    refused "chooses the slabs itself" -read s.vdb -mesh chunk=8 -write out.ply
    refused "in that order" -read s.vdb -write out.ply
    refused "cannot write 'no/such/folder/out.ply'.*No such file or directory" -read s.vdb -mesh -write no/such/folder/out.ply
    refused "not enough memory for checking VDB file 's.vdb'.*max_memory=1.00 KiB" -limit max_memory=1K -read s.vdb -mesh -write out.ply
    BCCVDB_MPI_PIECE_BLOCKS=3 refused "BCCVDB_MPI_PIECE_BLOCKS must be a number of blocks from 6 on, not '3'" -read s.vdb -mesh -write out.ply
    # Refused half-way (a read or a merge over the bound, after the temporary file was made).
    "$tool" -sphere radius=150.3 lattice=bcc -write big.vdb > /dev/null
    refused "not enough memory" -limit max_memory=60M -read big.vdb -mesh -write out.ply
    cp s.vdb keep.vdb
    ln -s s.vdb alias.ply
    refused "refusing to write 'alias.ply': it is the input file 's.vdb'" -read s.vdb -mesh -write alias.ply
    cmp s.vdb keep.vdb || fail "the input was changed through a link"
    ;;
*)
    fail "unknown case"
    ;;
esac
