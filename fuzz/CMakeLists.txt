# fuzz/: libFuzzer targets for every input path (raw files, .vdb files, the command line,
# extraction), and the program that writes their seed corpora. Built when BCCVDB_FUZZ=ON, with
# clang (libFuzzer comes with clang; Debian: clang-14 and libclang-rt-14-dev):
#
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DBCCVDB_FUZZ=ON \
#       -DBCCVDB_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
#   cmake --build build-fuzz -j2 && bash fuzz/make_corpus.sh build-fuzz
#   build-fuzz/bin/fuzz_raw build-fuzz/corpus/raw -max_total_time=60
#
# fuzz/run_fuzzers.sh runs every target for a few seconds each (what CI does).

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BCCVDB_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
endif()

# Coverage feedback must come from the library too, not only from the fuzz targets themselves,
# or libFuzzer would mutate blindly. -fsanitize=fuzzer-no-link instruments without linking
# libFuzzer's main, so the tests and the tool built from the same library still link normally.
foreach(layer ${BCCVDB_LAYERS})
    target_compile_options(${layer} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()
target_compile_options(vdb_bcc_args PRIVATE -fsanitize=fuzzer-no-link)

set(BCCVDB_TOOL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../houdini_free_tools)

function(bccvdb_add_fuzzer name)
    add_executable(${name} ${name}.cc ${ARGN})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PRIVATE bccvdb)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

bccvdb_add_fuzzer(fuzz_raw)
bccvdb_add_fuzzer(fuzz_vdb)
bccvdb_add_fuzzer(fuzz_extract)
# The command line: the real action table from the tool's sources (all but its main()).
# (the same list as the tool's vdb_bcc_actions library, compiled here with the fuzzer's coverage).
bccvdb_add_fuzzer(fuzz_args ${VDB_BCC_ACTION_SOURCES} ${BCCVDB_TOOL_DIR}/TerminalProgress.cc)
target_link_libraries(fuzz_args PRIVATE vdb_bcc_args)

# Writes the seed corpora (fuzz/make_corpus.sh runs it): small files made by the library.
add_executable(fuzz_make_seeds make_seeds.cc)
target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fuzz_make_seeds PRIVATE bccvdb)
