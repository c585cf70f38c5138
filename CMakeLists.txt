cmake_minimum_required(VERSION 3.25)
project(coverpath VERSION 0.1.0
        DESCRIPTION "Geometry-aware coverage path planning on 3D surfaces"
        LANGUAGES CXX)

set(COVERPATH_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(COVERPATH_TOP_LEVEL ON)
endif()

option(COVERPATH_BUILD_TESTS "Build the GoogleTest suite" ${COVERPATH_TOP_LEVEL})
option(COVERPATH_BUILD_BENCHMARKS "Build the benchmark programs" ${COVERPATH_TOP_LEVEL})
option(COVERPATH_BUILD_APPS "Build the coverpath command-line tool" ${COVERPATH_TOP_LEVEL})
option(COVERPATH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(COVERPATH_FUZZ "Build only the input readers and their libFuzzer harnesses (clang; the fuzz preset, make fuzz)" OFF)
option(COVERPATH_GPL_GEODESIC "Link CGAL's exact geodesics (GPL-3) into the CLI, for `--geodesic cgal`; the binary is then GPL-3" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# The fuzz build is a build of its own: the readers and their harnesses only.
if(COVERPATH_FUZZ)
  set(COVERPATH_BUILD_TESTS OFF)
  set(COVERPATH_BUILD_BENCHMARKS OFF)
  set(COVERPATH_BUILD_APPS OFF)
endif()

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(CoverpathDependencies)
include(CoverpathWarnings)

if(COVERPATH_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(src)
if(COVERPATH_FUZZ OR COVERPATH_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()
if(COVERPATH_FUZZ)
  return()
endif()
if(COVERPATH_BUILD_APPS)
  add_subdirectory(apps/cli)
endif()
if(COVERPATH_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(COVERPATH_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

include(CoverpathInstall)
