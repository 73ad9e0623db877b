# The Python module `xmrsim` (pybind11, against Debian's /usr/bin/python3): the compensator and
# the virtual encoder from numpy (docs/python.md). From the build tree:
#   PYTHONPATH=build/python python3 -c "import xmrsim"
pybind11_add_module(xmrsim_python xmrsim_module.cc)
set_target_properties(xmrsim_python PROPERTIES OUTPUT_NAME xmrsim
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(xmrsim_python PRIVATE xmr::app xmr::io xmr::sim xmr::compensator
                                            xmr::compensator_batch xmr::common
                                            nlohmann_json::nlohmann_json)
target_include_directories(xmrsim_python PRIVATE ${PROJECT_SOURCE_DIR})
# `cmake --install`: into <prefix>/lib/python3/dist-packages, where Debian's python3 looks
# (/usr/local/lib/python3/dist-packages is on its path for the default prefix /usr/local).
install(TARGETS xmrsim_python LIBRARY DESTINATION lib/python3/dist-packages)
