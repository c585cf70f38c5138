# The readers of what a user hands over (meshes, cell files, segmentation
# JSON, option text): the fuzz build builds these alone (fuzz/).
set(COVERPATH_INPUT_SOURCES
  core/exceptions.cpp
  core/tri_mesh.cpp
  io/json.cpp
  io/mesh_report.cpp
  io/read_mesh.cpp
  io/repair_mesh.cpp
  io/detail/assimp_reader.cpp
  io/detail/cgal_soup_reader.cpp
  io/detail/off_reader.cpp
  io/detail/preflight.cpp
  robot/arm_geometry.cpp
  robot/cell.cpp
  robot/kinematics.cpp
  robot/serial_chain.cpp
  robot/srdf.cpp
  robot/urdf_chain.cpp
  segment/ccvt.cpp
  segment/segmentation_io.cpp
  tour/tour_start.cpp)

configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in
               ${PROJECT_BINARY_DIR}/include/coverpath/version.h @ONLY)

if(COVERPATH_FUZZ)
  add_library(coverpath STATIC ${COVERPATH_INPUT_SOURCES})
  add_library(coverpath::coverpath ALIAS coverpath)
  coverpath_target_defaults(coverpath)
  target_include_directories(coverpath PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
  target_link_libraries(coverpath
    PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
    PRIVATE TBB::tbb CGAL::CGAL assimp::assimp ${COVERPATH_MINIZIP} OpenSSL::Crypto Threads::Threads yaml-cpp NLopt::nlopt
            urdfdom::urdfdom_model console_bridge::console_bridge tinyxml2::tinyxml2)
  target_compile_definitions(coverpath PRIVATE CGAL_LICENSE_ERROR)
  return()
endif()

# The report viewer: web/src bundled by esbuild (three.js included, minified,
# licence comments kept), then the bundle, page template and style embedded
# as byte arrays (report/detail/assets.h).
file(GLOB COVERPATH_WEB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/web/src/*.js)
set(COVERPATH_VIEWER_BUNDLE ${CMAKE_CURRENT_BINARY_DIR}/report/viewer.js)
add_custom_command(
  OUTPUT ${COVERPATH_VIEWER_BUNDLE}
  COMMAND ${COVERPATH_ESBUILD} ${PROJECT_SOURCE_DIR}/web/src/report.js --bundle --minify --format=iife
          --target=es2020 --legal-comments=eof --log-level=warning --outfile=${COVERPATH_VIEWER_BUNDLE}
  DEPENDS ${COVERPATH_WEB_SOURCES} ${PROJECT_SOURCE_DIR}/web/package-lock.json
          ${PROJECT_SOURCE_DIR}/web/node_modules/.coverpath-lock.sha256
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web
  COMMENT "Bundling the report viewer (three.js) with esbuild"
  VERBATIM)
add_executable(coverpath_embed_files ${PROJECT_SOURCE_DIR}/cmake/embed_files.cpp)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/report/report_assets.cpp
  COMMAND coverpath_embed_files ${CMAKE_CURRENT_BINARY_DIR}/report/report_assets.cpp coverpath::detail
          report_template=${PROJECT_SOURCE_DIR}/web/report.html
          report_style=${PROJECT_SOURCE_DIR}/web/report.css
          report_script=${COVERPATH_VIEWER_BUNDLE}
  DEPENDS coverpath_embed_files ${COVERPATH_VIEWER_BUNDLE} ${PROJECT_SOURCE_DIR}/web/report.html
          ${PROJECT_SOURCE_DIR}/web/report.css
  COMMENT "Embedding the report viewer"
  VERBATIM)

add_library(coverpath SHARED
  ${COVERPATH_INPUT_SOURCES}
  io/artifacts.cpp
  geodesic/cluster_geodesics.cpp
  geodesic/geodesic_disc.cpp
  geodesic/wavefront_geodesic.cpp
  tour/coverage_tour.cpp
  tour/tour_io.cpp
  tour/tsp.cpp
  view/candidate_rays.cpp
  view/fill_in.cpp
  view/ray_caster.cpp
  view/viewpoints.cpp
  view/view_io.cpp
  metrics/baseline.cpp
  metrics/coverage.cpp
  metrics/delivered_coverage.cpp
  metrics/table1.cpp
  robot/collision.cpp
  robot/configurations.cpp
  robot/motion.cpp
  robot/placement.cpp
  robot/robot_io.cpp
  robot/robot_plan.cpp
  robot/sequence.cpp
  robot/setups.cpp
  robot/time_optimal.cpp
  robot/trajectory.cpp
  robot/transitions.cpp
  robot/detail/capsule_mesh.cpp
  robot/detail/convex_hull.cpp
  robot/detail/joint_planner.cpp
  robot/detail/joint_tour.cpp
  robot/detail/layered_graph.cpp
  pipeline.cpp
  report/html_report.cpp
  report/thumbnail.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/report/report_assets.cpp
)
add_library(coverpath::coverpath ALIAS coverpath)
coverpath_target_defaults(coverpath)
set_target_properties(coverpath PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
# The library's calls into its own (template) functions bind inside it: a
# library loaded beside it that exports the same Eigen instantiations, built
# with other settings (KDL's liborocos-kdl does), must not take them over.
# ASan caught Eigen's conservativeResize resolving into KDL's copy.
target_link_options(coverpath PRIVATE -Wl,-Bsymbolic-functions)
target_include_directories(coverpath PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# OMPL's list also names Boost's development symlinks, which libompl-dev does
# not install; libompl.so itself carries its Boost dependencies.
list(GET OMPL_LIBRARIES 0 COVERPATH_OMPL_LIBRARY)
target_link_libraries(coverpath
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb CGAL::CGAL assimp::assimp ${COVERPATH_MINIZIP} OpenSSL::Crypto Threads::Threads embree NLopt::nlopt
          yaml-cpp fcl ${COVERPATH_OMPL_LIBRARY} urdfdom::urdfdom_model console_bridge::console_bridge tinyxml2::tinyxml2
          ZLIB::ZLIB)
# OMPL 1.5 exports variables, not a target; its headers are only seen by
# robot/detail/joint_planner.cpp.
# Its list also names /usr/include, which must not become a -I (it breaks
# <cmath>'s include_next), so only OMPL's own folder is added.
set_source_files_properties(robot/detail/joint_planner.cpp PROPERTIES INCLUDE_DIRECTORIES "${OMPL_INCLUDE_DIR}")
# CGAL's IO headers are heavy: they are confined to io/detail/cgal_soup_reader.cpp.

# The library links no GPL code: a CGAL header of a GPL package (its
# CGAL/license/<package>.h) is a compile error here.
target_compile_definitions(coverpath PRIVATE CGAL_LICENSE_ERROR)

# CGAL's exact geodesics (GPL-3), the oracle of the tests and benchmarks:
# outside the library, which links no GPL code.
add_library(coverpath_cgal_geodesic STATIC geodesic/cgal_geodesic.cpp)
coverpath_target_defaults(coverpath_cgal_geodesic)
# Linked into the Python module too (a shared object).
set_target_properties(coverpath_cgal_geodesic PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(coverpath_cgal_geodesic PUBLIC coverpath::coverpath PRIVATE CGAL::CGAL)
