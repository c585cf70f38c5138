# Benchmarks are programs that print figures; no test asserts a time.
add_executable(bench_io bench_io.cpp)
coverpath_target_defaults(bench_io)
target_link_libraries(bench_io PRIVATE coverpath::coverpath benchmark::benchmark)
# The OFF parsers are internal (io/detail): coverpath's beside CGAL's.
target_include_directories(bench_io PRIVATE ${PROJECT_SOURCE_DIR}/src)

# Segmentation, with CGAL's VSA as a reference (CGAL stays in this one file).
add_executable(bench_segment bench_segment.cpp)
coverpath_target_defaults(bench_segment)
target_link_libraries(bench_segment PRIVATE coverpath::coverpath CGAL::CGAL)

add_executable(bench_tour bench_tour.cpp)
coverpath_target_defaults(bench_tour)
target_link_libraries(bench_tour PRIVATE coverpath::coverpath coverpath_cgal_geodesic)

add_executable(bench_view bench_view.cpp)
coverpath_target_defaults(bench_view)
target_link_libraries(bench_view PRIVATE coverpath::coverpath embree TBB::tbb)

add_executable(bench_robot bench_robot.cpp)
coverpath_target_defaults(bench_robot)
# FCL is the old way of the capsule test, printed beside the new one; the
# tree is an internal of the library (src/robot/detail).
target_include_directories(bench_robot PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(bench_robot PRIVATE coverpath::coverpath fcl)

add_executable(bench_metrics bench_metrics.cpp)
coverpath_target_defaults(bench_metrics)
target_link_libraries(bench_metrics PRIVATE coverpath::coverpath)

add_executable(bench_report bench_report.cpp)
coverpath_target_defaults(bench_report)
target_link_libraries(bench_report PRIVATE coverpath::coverpath)

# The own exact geodesic kernel beside CGAL's (the oracle) on the same patches.
add_executable(bench_geodesic bench_geodesic.cpp)
coverpath_target_defaults(bench_geodesic)
target_link_libraries(bench_geodesic PRIVATE coverpath::coverpath coverpath_cgal_geodesic TBB::tbb)

# A dense scan with defects (igea cut 1-to-4), planned whole: memory per stage.
add_executable(bench_big_scan bench_big_scan.cpp)
coverpath_target_defaults(bench_big_scan)
target_link_libraries(bench_big_scan PRIVATE coverpath::coverpath)

# Numeric IK of the example URDF arms beside the UR closed form (issue 18).
add_executable(bench_ik bench_ik.cpp)
coverpath_target_defaults(bench_ik)
target_compile_definitions(bench_ik PRIVATE COVERPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(bench_ik PRIVATE coverpath::coverpath)

# coverpath batch beside one plan per part; it runs the CLI (found through the
# test support's cli_path) and makes its small part with the test fixtures.
if(TARGET coverpath_test_support AND TARGET coverpath_cli)
  add_executable(bench_batch bench_batch.cpp)
  coverpath_target_defaults(bench_batch)
  target_link_libraries(bench_batch PRIVATE coverpath_test_support)
  add_dependencies(bench_batch coverpath_cli)
endif()
