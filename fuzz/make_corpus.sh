#!/usr/bin/env bash
# Seed corpora for the fuzz targets, all made by this project: fuzz_make_seeds (make_seeds.cc)
# writes raw, .vdb, command-line and extraction seeds, and the tool itself writes two .vdb files.
# Crops of ../shared/data's volumes are added when that folder exists (read there, never copied
# into the repository). Small (well under 1 MB) and deterministic.
#   fuzz/make_corpus.sh BUILD_DIR [OUT_DIR]   (OUT_DIR defaults to BUILD_DIR/corpus)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:?usage: fuzz/make_corpus.sh BUILD_DIR [OUT_DIR]}"
out="${2:-$build/corpus}"
shared="../shared/data"
rm -rf "$out"
mkdir -p "$out"
if [ -d "$shared" ]; then
    "$build/bin/fuzz_make_seeds" "$out" "$shared"
else
    "$build/bin/fuzz_make_seeds" "$out"
fi
# Files the tool writes, as users would feed them back.
"$build/bin/vdb_bcc" -ml dim=6 bccdim=5 -write "$out/vdb/tool_ml.vdb" >/dev/null
"$build/bin/vdb_bcc" -sphere radius=1.5 halfwidth=1.5 lattice=bcc -write "$out/vdb/tool_sphere.vdb" >/dev/null
# A .vdb holds at least two internal nodes' masks per grid (about 15 KB compressed): seeds up to
# 64 KB (run_fuzzers.sh's -max_len for fuzz_vdb) are whole files; bigger ones would be cut.
find "$out" -type f -size +64k -print -delete | sed 's/^/dropped (over 64 KB): /'
for d in "$out"/*/; do
    printf 'corpus %s: %d files, %d bytes\n' "$(basename "$d")" "$(find "$d" -type f | wc -l)" \
        "$(cat "$d"/* | wc -c)"
done
