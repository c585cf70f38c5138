include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS coverpath EXPORT coverpathTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# cgal_geodesic.h declares the tests' CGAL oracle, which the library does not hold.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/coverpath
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "cgal_geodesic.h" EXCLUDE)
install(FILES ${PROJECT_BINARY_DIR}/include/coverpath/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/coverpath)
if(TARGET coverpath_cli)
  install(TARGETS coverpath_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

set(COVERPATH_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/coverpath)
install(EXPORT coverpathTargets NAMESPACE coverpath:: DESTINATION ${COVERPATH_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/coverpathConfig.cmake.in
  ${PROJECT_BINARY_DIR}/coverpathConfig.cmake INSTALL_DESTINATION ${COVERPATH_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/coverpathConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/coverpathConfig.cmake
              ${PROJECT_BINARY_DIR}/coverpathConfigVersion.cmake
        DESTINATION ${COVERPATH_CMAKE_DIR})
