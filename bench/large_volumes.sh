#!/usr/bin/env bash
# large_volumes.sh: the figures of the README's "Large volumes" section (issue 14, part 4), for
# a W2-size sphere (radius 400) and the radius-1200 sphere, meshed with mmh at iso 0:
#   - one process with the volume in memory (vdb_bcc, 2 threads): time and peak RSS;
#   - one process out of core, slab by slab, at two slab widths (the planner's, chunk=0, and
#     chunk=32), under max_memory= a quarter of the in-memory peak: time and peak RSS;
#   - vdb_bcc_mpi on 2 ranks of 1 thread each beside the in-memory run (on a 2-core machine
#     their ratio is the cost of the distributed path), with the ranks' balance and seam bytes,
#     and on 4 ranks once (oversubscribed), for the memory each rank holds (peak: the largest
#     rank's);
#   - every PLY compared with the in-memory one (cmp);
#   - -tobcc of the Cartesian sphere of the same radius, in memory and out of core under
#     max_memory= a quarter of the in-memory peak (RESAMPLE=0 leaves it out): time and peak RSS,
#     and the two BCC files compared through their meshes (mmh, cmp of the PLYs).
# MESH=0 leaves out the meshing rows, RESAMPLE=0 the -tobcc rows.
# The partitioner on a radius-8000 sphere's topology: build/bin/partition_study.
# The in-memory and MPI rows are medians of REPS runs (3); the out-of-core rows run once.
#   [RADII="400 1200"] [REPS=3] bench/large_volumes.sh [BUILD_DIR=build] [WORK_DIR=/tmp/bccvdb_large]
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
work=${2:-/tmp/bccvdb_large}
radii=${RADII:-400 1200}
reps=${REPS:-3}
mkdir -p "$work"
cd "$work"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
tool=$build/bin/vdb_bcc mpitool=$build/bin/vdb_bcc_mpi

# Runs "$@", printing: seconds (wall) and peak RSS in MB (GNU time; for mpirun, the largest
# process's), or "refused 0" with the tool's line in run.txt.
measure() {
    if /usr/bin/time -f "%e %M" -o time.txt "$@" > run.txt 2>&1; then
        read -r secs kb < time.txt
        echo "$secs $((kb / 1024))"
    else
        echo "refused 0"
    fi
}
# The median of REPS measure()s of "$@" (by seconds), as measure() prints it.
median() {
    local i runs=()
    for ((i = 0; i < reps; i++)); do runs+=("$(measure "$@")"); done
    printf "%s\n" "${runs[@]}" | sort -n | sed -n "$(((reps + 1) / 2))p"
}
# One row: radius, run, seconds, peak MB, seconds over the in-memory run's, same PLY as it.
row() {
    local r=$1 what=$2 t=$3 m=$4 ply=$5
    if [ "$t" = refused ]; then
        printf "%-8s %-36s refused: %s\n" "$r" "$what" "$(grep -m1 'error' run.txt || tail -1 run.txt)"
        return
    fi
    local same=-
    [ -n "$ply" ] && { cmp -s mem.ply "$ply" && same=yes || same=NO; }
    printf "%-8s %-36s %9.1f %9d %8.2f %s\n" "$r" "$what" "$t" "$m" "$(awk "BEGIN { print $t / $t0 }")" "$same"
}

[ "${MESH:-1}" = 0 ] || printf "%-8s %-36s %9s %9s %8s %s\n" radius run seconds "peak MB" "ratio" "same PLY"
[ "${MESH:-1}" = 0 ] || for r in $radii; do
    vdb=sphere_$r.vdb
    [ -f "$vdb" ] || "$tool" -sphere radius="$r".3 lattice=bcc -write "$vdb" > /dev/null
    read -r t0 m0 <<< "$(median "$tool" -read "$vdb" outofcore=off -mesh method=mmh threads=2 -write mem.ply)"
    tris=$(grep '^wrote' run.txt | sed 's/.*points, \([0-9]*\) triangles.*/\1/')
    row "$r" "in memory, 2 threads ($tris tris)" "$t0" "$m0" ""
    # A quarter of the in-memory peak, but no less than 200 MB (the process alone takes ~50 MB).
    bound=$((m0 / 4 > 200 ? m0 / 4 : 200))
    for chunk in 0 32; do
        read -r t m <<< "$(measure "$tool" -limit max_memory="${bound}M" -read "$vdb" outofcore=on -mesh method=mmh chunk=$chunk threads=2 -write ooc.ply)"
        row "$r" "out of core, chunk=$chunk, max ${bound}M" "$t" "$m" ooc.ply
    done
    read -r t m <<< "$(median mpirun -q -np 2 --oversubscribe "$mpitool" -read "$vdb" -mesh method=mmh threads=1 -write mpi.ply)"
    row "$r" "mpirun -np 2, 1 thread each" "$t" "$m" mpi.ply
    grep '^  ' run.txt | sed 's/^/         /'
    # Four ranks on the two cores (oversubscribed: slower), for what each rank holds.
    read -r t m <<< "$(measure mpirun -q -np 4 --oversubscribe "$mpitool" -read "$vdb" -mesh method=mmh threads=1 -write mpi.ply)"
    row "$r" "mpirun -np 4 (oversubscribed)" "$t" "$m" mpi.ply
    rm -f ooc.ply mpi.ply
done

[ "${RESAMPLE:-1}" = 0 ] && exit 0
echo
printf "%-8s %-36s %9s %9s %8s %s\n" radius "-tobcc of the Cartesian sphere" seconds "peak MB" "ratio" "same mesh"
for r in $radii; do
    vdb=cartesian_$r.vdb
    [ -f "$vdb" ] || "$tool" -sphere radius="$r".3 lattice=cartesian -write "$vdb" > /dev/null
    read -r t0 m0 <<< "$(median "$tool" -read "$vdb" outofcore=off -tobcc -write mem.vdb lattice=bcc)"
    row "$r" "in memory, 2 threads" "$t0" "$m0" ""
    bound=$((m0 / 4 > 150 ? m0 / 4 : 150))
    read -r t m <<< "$(measure "$tool" -limit max_memory="${bound}M" -read "$vdb" -tobcc -write ooc.vdb)"
    tail -2 run.txt | head -1 | sed 's/^/         /'
    "$tool" -read mem.vdb -mesh method=mmh -write mem.ply > /dev/null
    "$tool" -read ooc.vdb -mesh method=mmh -write ooc.ply > /dev/null
    row "$r" "out of core, max ${bound}M" "$t" "$m" ooc.ply
    rm -f mem.vdb ooc.vdb mem.ply ooc.ply
done
