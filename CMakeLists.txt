cmake_minimum_required(VERSION 3.20)
project(bccvdb VERSION 0.1.0 LANGUAGES CXX)

# bccvdb: isosurfaces on body-centred cubic lattices stored as two sparse OpenVDB grids.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(BCCVDB_WERROR "Treat warnings as errors" OFF)
option(BCCVDB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(BCCVDB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BCCVDB_BUILD_BENCH "Build the benchmark program" ON)
# Where `cmake --install` puts things (bin/, lib/, include/, share/bccvdb/): cmake/Package.cmake.
include(GNUInstallDirs)

# Debian's libopenvdb-dev installs its FindOpenVDB module (and FindTBB, FindBlosc, ...) here.
list(APPEND CMAKE_MODULE_PATH
    /usr/lib/x86_64-linux-gnu/cmake/OpenVDB
    /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB
    /usr/local/lib/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
# The io layer checks a .vdb file's compressed chunks before OpenVDB unpacks them, with the same
# libraries OpenVDB unpacks them with (Debian's libblosc-dev, zlib1g-dev).
if(NOT TARGET Blosc::blosc)
    find_package(Blosc REQUIRED)
endif()
find_package(ZLIB REQUIRED)
# The render layer: Intel Embree 3 casts the rays, libpng writes the pictures, FreeType sets the
# captions (Debian's libembree-dev, libpng-dev, libfreetype-dev; scripts/setup.sh installs them).
find_package(embree 3 CONFIG QUIET)
if(NOT embree_FOUND)
    message(FATAL_ERROR "Intel Embree 3 was not found: install Debian's libembree-dev (scripts/setup.sh does)")
endif()
find_package(PNG REQUIRED)
find_package(Freetype REQUIRED)

add_compile_options(-Wall -Wextra)
if(BCCVDB_WERROR)
    add_compile_options(-Werror)
endif()
if(BCCVDB_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()

# The library is built in layers (README, Layout), one object library per folder of src/ and of
# include/bccvdb/, each linking only the layers below it:
#
#   core      lattice, BccGrid, methods and case tables, vocabularies, memory budget, synthetic
#             volumes, the interrupter
#   io        .vdb pairs, raw volumes, meshes, atomic files          (core)
#   resample  Cartesian <-> BCC                                      (core)
#   extract   extraction, sweeps, cell blocks                        (core)
#   analysis  mesh topology and error, OpenVDB's volumeToMesh, the measurement harness (core)
#   experiment the paper's tables and the Section 8 report            (all of the above)
#   render    pictures of meshes (Embree), PNG files, captioned figures (core, io)
#   outofcore volumes larger than memory: .vdb file to PLY and Cartesian .vdb to BCC .vdb, slab by
#             slab (core, io, extract, resample)
#
# A layer compiles against a staged include folder that holds its own headers and, through its
# dependencies, theirs, and nothing else: an include of a higher layer fails to build (the
# LayeredIncludes tests check that it does). Every source in a layer's folder is picked up, so
# adding a file needs no edit here. bccvdb is all the layers together, one shared library.
#
# The layers are position-independent, since their objects make up libbccvdb.so. Without
# semantic interposition (gcc assumes, for -fPIC, that any exported function may be replaced at
# load time) calls between the library's own functions stay direct and inlinable, as in a
# static build; nobody interposes them.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fno-semantic-interposition BCCVDB_HAVE_NO_SEMANTIC_INTERPOSITION)
set(BCCVDB_LAYERS)
function(bccvdb_add_layer layer)
    set(stage ${CMAKE_BINARY_DIR}/layers/${layer})
    file(MAKE_DIRECTORY ${stage}/bccvdb)
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/include/bccvdb/${layer} ${stage}/bccvdb/${layer} SYMBOLIC)
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${layer}/*.cc)
    add_library(bccvdb_${layer} OBJECT ${sources})
    add_library(bccvdb::${layer} ALIAS bccvdb_${layer})
    set_target_properties(bccvdb_${layer} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    if(BCCVDB_HAVE_NO_SEMANTIC_INTERPOSITION)
        target_compile_options(bccvdb_${layer} PRIVATE -fno-semantic-interposition)
    endif()
    target_include_directories(bccvdb_${layer} PUBLIC $<BUILD_INTERFACE:${stage}>)
    target_link_libraries(bccvdb_${layer} PUBLIC ${ARGN})
    set(BCCVDB_LAYERS ${BCCVDB_LAYERS} bccvdb_${layer} PARENT_SCOPE)
endfunction()
bccvdb_add_layer(core OpenVDB::openvdb TBB::tbb Threads::Threads)
# OpenVDB's headers emit warnings we cannot fix; keep them out of our -Werror.
get_target_property(_vdb_inc OpenVDB::openvdb INTERFACE_INCLUDE_DIRECTORIES)
if(_vdb_inc)
    target_include_directories(bccvdb_core SYSTEM PUBLIC ${_vdb_inc})
endif()
bccvdb_add_layer(io bccvdb_core Blosc::blosc ZLIB::ZLIB)
bccvdb_add_layer(resample bccvdb_core)
bccvdb_add_layer(extract bccvdb_core)
bccvdb_add_layer(analysis bccvdb_core)
bccvdb_add_layer(render bccvdb_core bccvdb_io embree PNG::PNG Freetype::Freetype)
bccvdb_add_layer(experiment bccvdb_io bccvdb_resample bccvdb_extract bccvdb_analysis)
bccvdb_add_layer(outofcore bccvdb_io bccvdb_extract bccvdb_resample)
# libbccvdb.so: the objects of every layer (linked directly, an object library's objects go into
# this target only), the layers' own dependencies (Embree, libpng, ...) private to it. Inside
# this build, targets that link bccvdb also see each layer's usage requirements, as when bccvdb
# was the list of layers; an installed consumer sees the headers, C++17 and OpenVDB/TBB, which
# the public headers use. Every symbol is exported (default visibility): the tests reach the
# private headers' functions too.
add_library(bccvdb SHARED)
target_link_libraries(bccvdb
    PRIVATE ${BCCVDB_LAYERS}
    INTERFACE $<BUILD_INTERFACE:${BCCVDB_LAYERS}>
    PUBLIC OpenVDB::openvdb TBB::tbb Threads::Threads)
target_include_directories(bccvdb PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(bccvdb PUBLIC cxx_std_17)
# Before 1.0 any minor version may change the ABI, so the soname carries major.minor.
set_target_properties(bccvdb PROPERTIES
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
add_library(bccvdb::bccvdb ALIAS bccvdb)

# The command-line parser is its own small library so the tests (and fuzzers) can reach it.
add_library(vdb_bcc_args STATIC houdini_free_tools/ToolArgs.cc)
target_include_directories(vdb_bcc_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/houdini_free_tools)

# The actions (vdb_bcc_*.cc) are a library of their own, so that the tests can check the real
# action table; vdb_bcc.cc is the main().
file(GLOB VDB_BCC_ACTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/houdini_free_tools/vdb_bcc_*.cc)
# An object library, so that every action's registration is linked (a static library would drop
# the files nothing refers to by name).
add_library(vdb_bcc_actions OBJECT ${VDB_BCC_ACTION_SOURCES} houdini_free_tools/TerminalProgress.cc)
target_link_libraries(vdb_bcc_actions PUBLIC bccvdb vdb_bcc_args)
add_executable(vdb_bcc houdini_free_tools/vdb_bcc.cc)
target_link_libraries(vdb_bcc PRIVATE vdb_bcc_actions)

# vdb_bcc_mpi: -read F.vdb -mesh ... -write OUT.ply on many processes (issue 14, part 3), with
# Debian's OpenMPI (libopenmpi-dev, openmpi-bin). AUTO builds it when MPI is found; ON (CI)
# fails without it.
set(BCCVDB_MPI AUTO CACHE STRING "Build vdb_bcc_mpi: AUTO (when MPI is found), ON (required) or OFF")
set_property(CACHE BCCVDB_MPI PROPERTY STRINGS AUTO ON OFF)
if(BCCVDB_MPI STREQUAL "ON")
    find_package(MPI REQUIRED COMPONENTS CXX)
elseif(BCCVDB_MPI STREQUAL "AUTO")
    find_package(MPI QUIET COMPONENTS CXX)
endif()
if(NOT BCCVDB_MPI STREQUAL "OFF" AND MPI_CXX_FOUND)
    add_executable(vdb_bcc_mpi houdini_free_tools/mpi/vdb_bcc_mpi.cc)
    target_link_libraries(vdb_bcc_mpi PRIVATE vdb_bcc_actions MPI::MPI_CXX)
    set(BCCVDB_HAVE_MPI ON)
endif()

if(BCCVDB_BUILD_BENCH)
    # One executable per bench/*.cc; each prints its own tables (medians and ratios).
    file(GLOB BCCVDB_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
    foreach(src ${BCCVDB_BENCH_SOURCES})
        get_filename_component(name ${src} NAME_WE)
        add_executable(${name} ${src})
        target_link_libraries(${name} PRIVATE bccvdb)
        target_compile_definitions(${name} PRIVATE
            BCCVDB_SHARED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")
    endforeach()
endif()

option(BCCVDB_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
if(BCCVDB_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
    add_subdirectory(fuzz)
endif()

if(BCCVDB_BUILD_TESTS)
    enable_testing()
    find_package(GTest REQUIRED)
    file(GLOB BCCVDB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cc)
    add_executable(bccvdb_tests ${BCCVDB_TEST_SOURCES})
    # src/ too: the tests reach the library's private headers (<core/CellReach.h>, ...).
    target_include_directories(bccvdb_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(bccvdb_tests PRIVATE bccvdb vdb_bcc_actions GTest::gtest GTest::gtest_main util)
    target_compile_definitions(bccvdb_tests PRIVATE
        BCCVDB_SHARED_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
        BCCVDB_PROJECT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
        BCCVDB_TOOL="$<TARGET_FILE:vdb_bcc>")
    include(GoogleTest)
    if(BCCVDB_SANITIZE)
        # Tests that measure memory, or need bad_alloc from operator new, know they run sanitized.
        target_compile_definitions(bccvdb_tests PRIVATE BCCVDB_UNDER_ASAN=1)
    endif()
    gtest_discover_tests(bccvdb_tests DISCOVERY_TIMEOUT 60)

    # The layers hold: a core source cannot include a header of a higher layer (extract), while
    # it can include its own layer's (the control, so the first fails for the right reason).
    set(_probe ${CMAKE_BINARY_DIR}/layer_probe)
    file(WRITE ${_probe}/upward.cc "#include <bccvdb/extract/Extract.h>\n")
    file(WRITE ${_probe}/own.cc "#include <bccvdb/core/BccGrid.h>\n")
    foreach(_case upward own)
        add_test(NAME LayeredIncludes.${_case}
            COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only -I${CMAKE_BINARY_DIR}/layers/core
                    ${_probe}/${_case}.cc)
    endforeach()
    set_tests_properties(LayeredIncludes.upward PROPERTIES
        PASS_REGULAR_EXPRESSION "No such file or directory|file not found")

    # vdb_bcc_mpi on 1, 2 and 3 ranks (3 oversubscribe 2 cores) writes vdb_bcc's PLY byte for
    # byte; its refusals are one line, on every rank count (tests/mpi/mpi_mesh.sh).
    if(BCCVDB_HAVE_MPI)
        foreach(_np 1 2 3)
            foreach(_case sphere pieces welded snapped options errors)
                add_test(NAME Mpi.${_case}.np${_np}
                    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/mpi/mpi_mesh.sh $<TARGET_FILE:vdb_bcc>
                            $<TARGET_FILE:vdb_bcc_mpi> ${MPIEXEC_EXECUTABLE} ${_np} ${_case})
                # OpenMPI's own allocations outlive MPI_Finalize (not ours to free).
                set_tests_properties(Mpi.${_case}.np${_np} PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
            endforeach()
        endforeach()
    endif()
endif()

# `cmake --install`: the library, its headers, vdb_bcc and the plotting script it runs, the CMake
# package (find_package(bccvdb)) and the pkg-config file, with the tests that use them as an
# outsider would (cmake/Package.cmake); the Python module and its tests (python/).
include(cmake/Package.cmake)
add_subdirectory(python)
