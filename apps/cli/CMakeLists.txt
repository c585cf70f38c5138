add_executable(coverpath_cli main.cpp progress.cpp stop.cpp cmd_info.cpp cmd_plan.cpp cmd_bench.cpp cmd_batch.cpp
               batch_manifest.cpp batch_run.cpp batch_summary.cpp)
set_target_properties(coverpath_cli PROPERTIES OUTPUT_NAME coverpath)
coverpath_target_defaults(coverpath_cli)
target_link_libraries(coverpath_cli PRIVATE coverpath::coverpath CLI11::CLI11 spdlog::spdlog TBB::tbb yaml-cpp)
# Like the library, the CLI links no GPL code (see src/CMakeLists.txt),
# unless it is asked to compare with CGAL's geodesics (`--geodesic cgal`).
if(COVERPATH_GPL_GEODESIC)
  target_link_libraries(coverpath_cli PRIVATE coverpath_cgal_geodesic)
  target_compile_definitions(coverpath_cli PRIVATE COVERPATH_HAVE_CGAL_GEODESIC)
else()
  target_compile_definitions(coverpath_cli PRIVATE CGAL_LICENSE_ERROR)
endif()
