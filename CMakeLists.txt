cmake_minimum_required(VERSION 3.25)
project(endoguide VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ENDOGUIDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ENDOGUIDE_TSAN "Build with ThreadSanitizer (not with ENDOGUIDE_SANITIZE)" OFF)
option(ENDOGUIDE_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(ENDOGUIDE_BENCHMARKS "Build the Google Benchmark suite in tests/bench" ON)
option(ENDOGUIDE_FUZZ "Build the libFuzzer harnesses in tests/fuzz (clang++; ASan, UBSan, CHECKs)" OFF)
if(ENDOGUIDE_SANITIZE AND ENDOGUIDE_TSAN)
  message(FATAL_ERROR "ENDOGUIDE_SANITIZE and ENDOGUIDE_TSAN exclude each other: use two build directories")
endif()
# Sanitizer builds at -O1 (after the build type's -O3, so it wins): with GCC 12
# at -O3, ASan + UBSan took over 10 min for one nlohmann-json file; -O1 is what
# the sanitizers' documentation recommends.
# Five UBSan checks are left out: with them clang (and GCC) no longer inline
# Eigen's one-line functions, so geometry ran 3-10x slower than it must under
# the sanitizers (an M-path SDF test: 88 s CPU; the compile of one file 10 s
# CPU, 3.6 s without). ASan reports what object-size and null would (bounds,
# null dereferences); alignment, pointer-overflow and function (a call
# through a pointer of the wrong type) are rarely what goes wrong here.
set(ubsan_off object-size,alignment,null,pointer-overflow)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  string(APPEND ubsan_off ",function")
endif()
if(ENDOGUIDE_SANITIZE)
  add_compile_options(-O1 -fsanitize=address,undefined -fno-sanitize=${ubsan_off}
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ENDOGUIDE_TSAN)
  add_compile_options(-O1 -fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(ENDOGUIDE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ENDOGUIDE_FUZZ needs clang++ (libFuzzer): CXX=clang++ cmake -S . -B build-fuzz -DENDOGUIDE_FUZZ=ON")
  endif()
  add_compile_options(-O1 -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=${ubsan_off}
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ENDOGUIDE_SANITIZE OR ENDOGUIDE_TSAN OR ENDOGUIDE_FUZZ)
  add_compile_definitions(ENDOGUIDE_CHECKS=1)  # CHECK() stays on (model/base/check.h)
endif()
add_compile_options(-Wall -Wextra)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-restrict)  # GCC 12 false positives in std::string (GCC bug 105329)
endif()
if(ENDOGUIDE_WERROR)
  add_compile_options(-Werror)
endif()
# __FILE__ (CHECK messages) relative to the source tree: the binary names no build machine's path.
add_compile_options(-ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(assimp REQUIRED)
# Only VTK's non-rendering modules: its rendering pulls in libGL, which
# fights libOSMesa over every gl* symbol (DESIGN.md, Dependencies).
find_package(VTK 9 REQUIRED COMPONENTS
  CommonCore CommonDataModel CommonExecutionModel FiltersCore FiltersGeneral
  FiltersModeling ImagingCore ImagingGeneral ImagingMorphological IOXML IOImage IOGeometry
  IOLegacy)

configure_file(model/base/version.h.in ${CMAKE_BINARY_DIR}/generated/endoguide/version.h @ONLY)

# endoguide's assets (endoscopes, anatomies, scenarios) beside the binary as
# an installation has them: <prefix>/bin/endoguide finds
# <prefix>/share/endoguide/assets (model/base/asset_dir.h); the build tree
# mirrors that, so no binary reads the source tree at run time.
file(GLOB_RECURSE asset_files RELATIVE ${CMAKE_SOURCE_DIR}/assets CONFIGURE_DEPENDS
  ${CMAKE_SOURCE_DIR}/assets/*)
foreach(asset ${asset_files})
  configure_file(assets/${asset} ${CMAKE_BINARY_DIR}/share/endoguide/assets/${asset} COPYONLY)
endforeach()
install(DIRECTORY assets/ DESTINATION share/endoguide/assets)

# Libraries only a few commands need (FFmpeg, GDCM) in modules loaded on
# first use (model/base/lazy_module.h): lib/endoguide/ beside the binary as
# an installation has them, the build tree mirroring it. A module needs no
# symbol of the executable (--no-undefined, where no sanitizer runtime lives
# in the executable alone) and exports only its extern "C" factory.
function(endoguide_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;LIBRARIES")
  add_library(${name} MODULE ${arg_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
  target_link_libraries(${name} PRIVATE ${arg_LIBRARIES})
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/endoguide
                                           CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(NOT (ENDOGUIDE_SANITIZE OR ENDOGUIDE_TSAN OR ENDOGUIDE_FUZZ))
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  install(TARGETS ${name} LIBRARY DESTINATION lib/endoguide)
endfunction()

add_subdirectory(model)
add_subdirectory(render)
add_subdirectory(planning)
add_subdirectory(app)

enable_testing()
add_subdirectory(tests)
