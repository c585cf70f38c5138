# Every third-party package coverpath builds against, found once, here.
# All of them are Debian packages listed in scripts/install-deps.
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(CGAL REQUIRED CONFIG)
find_package(assimp REQUIRED CONFIG)
find_package(OpenSSL REQUIRED)
find_package(ZLIB REQUIRED)  # the thumbnail PNG (report/thumbnail.cpp)
# minizip (zlib's contrib, which Assimp reads 3MF zips with) checks a 3MF's
# zip before Assimp parses it (io/detail/preflight.cpp).
find_library(COVERPATH_MINIZIP minizip REQUIRED)
find_package(embree 3 REQUIRED CONFIG)
find_package(NLopt REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED CONFIG)
find_package(spdlog REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(yaml-cpp REQUIRED CONFIG)
find_package(fcl REQUIRED CONFIG)
find_package(ompl REQUIRED CONFIG)
# Robots from their URDF (robot/urdf_chain.cpp); urdfdom reports through console_bridge.
find_package(urdfdom REQUIRED CONFIG)
find_package(console_bridge REQUIRED CONFIG)
find_package(tinyxml2 REQUIRED CONFIG)  # an SRDF's disabled pairs (robot/srdf.cpp)
if(COVERPATH_BUILD_APPS)
  find_package(CLI11 REQUIRED CONFIG)
endif()
if(COVERPATH_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  find_package(orocos_kdl REQUIRED CONFIG)  # the oracle of URDF forward kinematics
endif()
if(COVERPATH_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED CONFIG)
endif()

if(COVERPATH_FUZZ)
  return()  # the readers need neither the report viewer nor its npm packages
endif()

# The report viewer (web/): three.js and esbuild from the npm registry, pinned
# in web/package-lock.json and installed into web/node_modules by
# scripts/install-deps. esbuild bundles the viewer into one script at build
# time; the library embeds it, so report.html never fetches anything.
find_program(COVERPATH_ESBUILD esbuild PATHS ${PROJECT_SOURCE_DIR}/web/node_modules/.bin NO_DEFAULT_PATH)
if(NOT COVERPATH_ESBUILD OR NOT EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/three/package.json)
  message(FATAL_ERROR
    "coverpath: the report viewer's npm packages (three, esbuild) are missing from "
    "${PROJECT_SOURCE_DIR}/web/node_modules. Run scripts/install-deps (it runs 'npm ci' in web/).")
endif()
# install-deps stamps node_modules with the lock file's hash: a lock file
# changed since (a pull) means node_modules holds other versions.
file(SHA256 ${PROJECT_SOURCE_DIR}/web/package-lock.json COVERPATH_WEB_LOCK_SHA256)
set(COVERPATH_WEB_STAMP ${PROJECT_SOURCE_DIR}/web/node_modules/.coverpath-lock.sha256)
if(EXISTS ${COVERPATH_WEB_STAMP})
  file(STRINGS ${COVERPATH_WEB_STAMP} COVERPATH_WEB_INSTALLED LIMIT_COUNT 1)
endif()
if(NOT COVERPATH_WEB_INSTALLED STREQUAL COVERPATH_WEB_LOCK_SHA256)
  message(FATAL_ERROR
    "coverpath: web/node_modules does not match web/package-lock.json (changed since the last install). "
    "Run scripts/install-deps.")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/web/package-lock.json ${COVERPATH_WEB_STAMP})
