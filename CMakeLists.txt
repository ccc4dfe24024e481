cmake_minimum_required(VERSION 3.25)
project(endoguide VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ENDOGUIDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ENDOGUIDE_BENCHMARKS "Build the Google Benchmark suite in tests/bench" ON)
if(ENDOGUIDE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# -Wrestrict: GCC 12 false positives in std::string (GCC bug 105329).
add_compile_options(-Wall -Wextra -Wno-restrict)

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

add_subdirectory(model)
add_subdirectory(render)
add_subdirectory(planning)
add_subdirectory(app)

enable_testing()
add_subdirectory(tests)
