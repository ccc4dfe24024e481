find_package(GTest REQUIRED)
include(GoogleTest)
# GoogleTest's EXPECT/ASSERT macros expand to an if-else: an unbraced
# `if (c) EXPECT_...` warns -Wdangling-else (GCC 12), which -Werror would fail.
add_compile_options(-Wno-dangling-else)

# One unit-test executable per layer: tests/unit/<layer>_*.cc.
foreach(layer model render planning)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${layer}_*.cc)
  if(sources)
    add_executable(test_${layer} ${sources})
    target_link_libraries(test_${layer} PRIVATE endoguide_${layer} GTest::gtest_main)
    # Tests (never the product) may read the source tree.
    target_compile_definitions(test_${layer} PRIVATE ENDOGUIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    gtest_discover_tests(test_${layer} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endforeach()
# The render tests and bench read and write PNGs with OpenCV (the product does
# not link imgcodecs: render/video.cc uses libpng).
find_package(OpenCV REQUIRED COMPONENTS imgcodecs)
if(TARGET test_render)
  target_link_libraries(test_render PRIVATE opencv_imgcodecs)
endif()

# CI's TSan stage runs only the threaded model tests (*Thread*, *Parallel*,
# *Approx*): test_model_threads holds just the files that define one, so the
# stage compiles 7 test files under TSan instead of every model test.
if(ENDOGUIDE_TSAN)
  file(GLOB model_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit/model_*.cc)
  set(thread_tests)
  foreach(source ${model_tests})
    file(STRINGS ${source} hits REGEX "TEST\\([A-Za-z]*(Thread|Parallel|Approx)|TEST\\([A-Za-z]+, *[A-Za-z]*(Thread|Parallel|Approx)")
    if(hits)
      list(APPEND thread_tests ${source})
    endif()
  endforeach()
  add_executable(test_model_threads ${thread_tests})
  target_link_libraries(test_model_threads PRIVATE endoguide_model GTest::gtest_main)
  target_compile_definitions(test_model_threads PRIVATE ENDOGUIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# End-to-end tests of the command line: tests/cli/*.sh, each run against build/endoguide.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
list(FILTER cli_tests EXCLUDE REGEX "/lib\\.sh$")  # sourced by the tests, not one itself
foreach(script ${cli_tests})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:endoguide> ${CMAKE_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT 600)
endforeach()

if(ENDOGUIDE_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
  # bench_sdf_vdb compares OpenVDB (libopenvdb-dev, not a project dependency:
  # the evaluation of issue 17) with the dense SDF: only with
  # -DENDOGUIDE_BENCH_OPENVDB=ON and OpenVDB installed. (The library and
  # header directly: Debian's FindOpenVDB wants Boost's CMake files.)
  option(ENDOGUIDE_BENCH_OPENVDB "Build tests/bench/bench_sdf_vdb.cc (needs libopenvdb-dev)" OFF)
  if(ENDOGUIDE_BENCH_OPENVDB)
    find_library(OPENVDB_LIBRARY openvdb REQUIRED)
    find_library(TBB_LIBRARY tbb REQUIRED)
    find_library(IMATH_LIBRARY NAMES Imath-3_1 Imath REQUIRED)  # OpenVDB's half floats
    find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
  else()
    list(FILTER bench_sources EXCLUDE REGEX "/bench_sdf_vdb\\.cc$")
  endif()
  foreach(source ${bench_sources})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE endoguide_planning benchmark::benchmark)
    target_compile_definitions(${name} PRIVATE ENDOGUIDE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bench)
  endforeach()
  if(TARGET bench_render)
    target_link_libraries(bench_render PRIVATE opencv_imgcodecs)
  endif()
  if(TARGET bench_sdf_vdb)
    target_include_directories(bench_sdf_vdb PRIVATE ${OPENVDB_INCLUDE_DIR})
    target_link_libraries(bench_sdf_vdb PRIVATE ${OPENVDB_LIBRARY} ${TBB_LIBRARY} ${IMATH_LIBRARY})
  endif()
endif()

# The layer rule, read from the code's includes (model/README.md).
add_test(NAME structure.include_layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/structure/include_layers.sh ${CMAKE_SOURCE_DIR})
add_test(NAME structure.include_layers_catches COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/structure/include_layers_catches.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(structure.include_layers structure.include_layers_catches PROPERTIES LABELS unit)


# New code is formatted: clang-format --dry-run --Werror over the tree's C++ files.
add_test(NAME style.clang_format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/style/clang_format.sh ${CMAKE_SOURCE_DIR})
set_tests_properties(style.clang_format PROPERTIES LABELS unit)

# libFuzzer harnesses (tests/fuzz/README.md): -DENDOGUIDE_FUZZ=ON with clang++.
if(ENDOGUIDE_FUZZ)
  add_subdirectory(fuzz)
endif()
