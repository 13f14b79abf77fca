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

# Debian's libopenvdb-dev installs its FindOpenVDB module (and FindTBB, FindBlosc, ...) here.
list(APPEND CMAKE_MODULE_PATH
    /usr/lib/x86_64-linux-gnu/cmake/OpenVDB
    /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB
    /usr/local/lib/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)
if(BCCVDB_WERROR)
    add_compile_options(-Werror)
endif()
if(BCCVDB_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()

# Every library source in src/ and every test in tests/ is picked up, so adding a file needs no
# edit here. Sources that include OpenVDB's heavy tools headers are kept few on purpose.
file(GLOB BCCVDB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(bccvdb ${BCCVDB_SOURCES})
target_include_directories(bccvdb PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(bccvdb PUBLIC OpenVDB::openvdb TBB::tbb Threads::Threads)
# OpenVDB's headers emit warnings we cannot fix; keep them out of our -Werror.
get_target_property(_vdb_inc OpenVDB::openvdb INTERFACE_INCLUDE_DIRECTORIES)
if(_vdb_inc)
    target_include_directories(bccvdb SYSTEM PUBLIC ${_vdb_inc})
endif()

# The command-line parser is its own small library so the tests (and fuzzers) can reach it.
add_library(vdb_bcc_args STATIC houdini_free_tools/ToolArgs.cc)
target_include_directories(vdb_bcc_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/houdini_free_tools)

# The actions (vdb_bcc_*.cc) are a library of their own, so that the tests can check the real
# action table; vdb_bcc.cc is the main().
file(GLOB VDB_BCC_ACTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/houdini_free_tools/vdb_bcc_*.cc)
add_library(vdb_bcc_actions STATIC ${VDB_BCC_ACTION_SOURCES})
target_link_libraries(vdb_bcc_actions PUBLIC bccvdb vdb_bcc_args)
add_executable(vdb_bcc houdini_free_tools/vdb_bcc.cc)
target_link_libraries(vdb_bcc PRIVATE vdb_bcc_actions)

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
    target_include_directories(bccvdb_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    target_link_libraries(bccvdb_tests PRIVATE bccvdb vdb_bcc_actions GTest::gtest GTest::gtest_main)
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
endif()
