# Install and export: `cmake --install build --prefix P` puts the libraries,
# their public headers (each library's include/ folder) and the programs
# under P, and P/lib/cmake/trajlut/ holds trajlutConfig.cmake, so that a
# downstream project does find_package(trajlut) and links trajlut::<name>.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The exported libraries, trajlut_<name> exported as trajlut::<name>; the
# public headers of each are its folder's include/.
set(TRAJLUT_EXPORTED_LIBRARIES
  trajlut_gpu_collision
  trajlut_common
  trajlut_planner
  trajlut_proto
  trajlut_store
  trajlut_online)
set(TRAJLUT_INSTALLED_PROGRAMS trajlut trajlut-coordinator trajlut-worker)

set(TRAJLUT_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/trajlut)

foreach(lib IN LISTS TRAJLUT_EXPORTED_LIBRARIES)
  string(REGEX REPLACE "^trajlut_" "" name ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${name})
  get_target_property(dir ${lib} SOURCE_DIR)
  install(DIRECTORY ${dir}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
# messages.pb.h, generated into the build tree, next to trajlut/proto/'s headers.
install(DIRECTORY ${PROJECT_BINARY_DIR}/proto/gen/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.pb.h")

install(TARGETS ${TRAJLUT_EXPORTED_LIBRARIES} EXPORT trajlutTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# The programs keep the run path of the libraries they link outside the
# tree (libcudart under the CUDA toolkit need not be on the loader's path).
set_target_properties(${TRAJLUT_INSTALLED_PROGRAMS} PROPERTIES INSTALL_RPATH_USE_LINK_PATH ON)
install(TARGETS ${TRAJLUT_INSTALLED_PROGRAMS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(EXPORT trajlutTargets NAMESPACE trajlut:: DESTINATION ${TRAJLUT_CMAKE_INSTALL_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/trajlutConfig.cmake.in
  ${PROJECT_BINARY_DIR}/trajlutConfig.cmake
  INSTALL_DESTINATION ${TRAJLUT_CMAKE_INSTALL_DIR})
# 0.x: a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/trajlutConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/trajlutConfig.cmake ${PROJECT_BINARY_DIR}/trajlutConfigVersion.cmake
  DESTINATION ${TRAJLUT_CMAKE_INSTALL_DIR})
