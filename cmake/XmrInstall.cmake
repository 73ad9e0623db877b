# Installation: libraries and headers under one project prefix, the xmrsim binary, the plot
# scripts and scenarios, and a CMake package (find_package(xmrsim 0.2 COMPONENTS ...)).
include(CMakePackageConfigHelpers)
set(XMR_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/xmrsim)
set(XMR_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/xmrsim)
set(XMR_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/xmrsim)
set_property(GLOBAL PROPERTY XMR_COMPONENTS "")

# xmr_install_target(<target>): installs a module library and the headers of its folder.
function(xmr_install_target target)
  install(TARGETS ${target} EXPORT xmrsimTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  file(GLOB headers ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  install(FILES ${headers} DESTINATION ${XMR_INSTALL_INCLUDEDIR}/${rel})
  get_target_property(component ${target} EXPORT_NAME)
  set_property(GLOBAL APPEND PROPERTY XMR_COMPONENTS ${component})
endfunction()

# xmr_install_package(): the export set, the package config and its version file.
function(xmr_install_package)
  get_property(components GLOBAL PROPERTY XMR_COMPONENTS)
  set(XMR_COMPONENTS "${components}")
  install(EXPORT xmrsimTargets NAMESPACE xmr:: DESTINATION ${XMR_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/xmrsimConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/xmrsimConfig.cmake
                                INSTALL_DESTINATION ${XMR_INSTALL_CMAKEDIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/xmrsimConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/xmrsimConfig.cmake
                ${PROJECT_BINARY_DIR}/xmrsimConfigVersion.cmake
          DESTINATION ${XMR_INSTALL_CMAKEDIR})
endfunction()
