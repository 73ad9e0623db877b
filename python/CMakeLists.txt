# The Python package `xmrsim` (pybind11, against Debian's /usr/bin/python3): the compensator and
# the virtual encoder from numpy (docs/python.md). The compiled core is xmrsim._core; the
# package's __init__.py gives the functions their signatures and documentation, __init__.pyi
# their types. From the build tree:
#   PYTHONPATH=build/python python3 -c "import xmrsim"
pybind11_add_module(xmrsim_python xmrsim_module.cc)
set_target_properties(xmrsim_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/xmrsim)
target_link_libraries(xmrsim_python PRIVATE xmr::app xmr::io xmr::sim xmr::compensator
                                            xmr::compensator_batch xmr::common
                                            nlohmann_json::nlohmann_json)
target_include_directories(xmrsim_python PRIVATE ${XMR_INCLUDE_ROOT})
set(XMR_PYTHON_FILES __init__.py __init__.pyi py.typed)
foreach(f ${XMR_PYTHON_FILES})
  configure_file(xmrsim/${f} ${PROJECT_BINARY_DIR}/python/xmrsim/${f} COPYONLY)
endforeach()
# `cmake --install`: into <prefix>/lib/python3/dist-packages, where Debian's python3 looks
# (/usr/local/lib/python3/dist-packages is on its path for the default prefix /usr/local).
# XMR_PYTHON_INSTALL_DIR overrides it (pip install . sets it to its own target).
set(XMR_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "where cmake --install puts the xmrsim Python package")
install(TARGETS xmrsim_python LIBRARY DESTINATION ${XMR_PYTHON_INSTALL_DIR}/xmrsim)
list(TRANSFORM XMR_PYTHON_FILES PREPEND xmrsim/)
install(FILES ${XMR_PYTHON_FILES} DESTINATION ${XMR_PYTHON_INSTALL_DIR}/xmrsim)
