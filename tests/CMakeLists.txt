include(GoogleTest)

add_library(coverpath_test_support STATIC support/fixtures.cpp support/small_run.cpp support/trajectory_recheck.cpp)
coverpath_target_defaults(coverpath_test_support)
target_include_directories(coverpath_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coverpath_test_support PUBLIC coverpath::coverpath GTest::gtest PRIVATE embree TBB::tbb assimp::assimp)
target_compile_definitions(coverpath_test_support PRIVATE
  COVERPATH_CLI_PATH="$<TARGET_FILE:coverpath_cli>")

add_executable(coverpath_tests
  core/tri_mesh_test.cpp
  io/artifacts_test.cpp
  io/bad_input_test.cpp
  io/catalogue_test.cpp
  io/fuzz_findings_test.cpp
  io/fuzz_seeds_test.cpp
  io/mesh_report_test.cpp
  io/off_reader_test.cpp
  io/read_mesh_test.cpp
  cli/batch_test.cpp
  cli/cli_test.cpp
  segment/ccvt_test.cpp
  geodesic/exact_geodesic_test.cpp
  geodesic/cluster_geodesics_test.cpp
  geodesic/wavefront_geodesic_test.cpp
  tour/tsp_test.cpp
  tour/coverage_tour_test.cpp
  view/candidate_rays_test.cpp
  view/fill_in_test.cpp
  view/ray_caster_test.cpp
  view/viewpoints_test.cpp
  metrics/coverage_test.cpp
  metrics/delivered_coverage_test.cpp
  metrics/html_report_test.cpp
  robot/capsule_mesh_test.cpp
  robot/kinematics_test.cpp
  robot/joint_tour_test.cpp
  robot/robot_test.cpp
  robot/serial_chain_test.cpp
  robot/time_optimal_test.cpp
  robot/setups_test.cpp
  robot/trajectory_recheck_test.cpp
)
coverpath_target_defaults(coverpath_tests)
target_link_libraries(coverpath_tests PRIVATE coverpath_test_support coverpath_cgal_geodesic CGAL::CGAL GTest::gtest_main assimp::assimp ${COVERPATH_MINIZIP} TBB::tbb fcl OpenSSL::Crypto ZLIB::ZLIB ${orocos_kdl_LIBRARIES})
# White-box tests of a few internals (robot/detail) against their library oracles.
target_include_directories(coverpath_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(coverpath_tests PRIVATE COVERPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Under the sanitizers (several times slower) the whole-part end-to-end tests
# take smaller parts; the default build runs them on the Bunny.
if(COVERPATH_SANITIZE)
  target_compile_definitions(coverpath_tests PRIVATE COVERPATH_TEST_SANITIZED=1)
endif()
add_dependencies(coverpath_tests coverpath_cli)
gtest_discover_tests(coverpath_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The installed package must be usable by a project of its own.
if(NOT COVERPATH_SANITIZE)
  add_test(NAME install_and_consume
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-check
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check_install.cmake)
  set_tests_properties(install_and_consume PROPERTIES TIMEOUT 600)
endif()

# report.html in a real browser (Debian's chromium, driven by playwright-core
# from web/node_modules): exit 77 = skipped outside CI when either is missing.
find_program(COVERPATH_NODE node)
if(COVERPATH_NODE)
  add_test(NAME report_html_in_chromium
    COMMAND ${COVERPATH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/report_test.mjs
      --coverpath $<TARGET_FILE:coverpath_cli> --work ${CMAKE_CURRENT_BINARY_DIR}/browser-check)
  set_tests_properties(report_html_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
  add_test(NAME report_plot_ticks COMMAND ${COVERPATH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/plots_test.mjs)
  set_tests_properties(report_plot_ticks PROPERTIES TIMEOUT 60)
else()
  # Without node the test cannot run: a skip on a developer's machine, a
  # failure in CI (where scripts/install-deps installs nodejs).
  add_test(NAME report_html_in_chromium
    COMMAND sh -c "echo 'report_test: no node found at configure time; run scripts/install-deps'; [ -z \"$CI\" ] && exit 77 || exit 1")
  set_tests_properties(report_html_in_chromium PROPERTIES SKIP_RETURN_CODE 77)
endif()
