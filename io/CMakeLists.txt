# xmr::io: reading and writing files: CSV logs and safe (atomic, never silently overwriting)
# outputs, parameter JSON, scenario YAML, HDF5 datasets.
xmr_add_library(io SOURCES files.cc params_json.cc scenario_yaml.cc hdf5_dataset.cc)
target_link_libraries(xmr_io PUBLIC xmr::compensator xmr::sim xmr::common
                      PRIVATE nlohmann_json::nlohmann_json yaml-cpp
                              $<BUILD_INTERFACE:hdf5::hdf5_cpp> $<BUILD_INTERFACE:hdf5::hdf5_hl>
                              $<BUILD_INTERFACE:hdf5::hdf5>)
# Installed, the static library passes HDF5 on to its consumers as xmr::hdf5, which the package
# config makes from the libraries this build linked (found again by name): CMake's FindHDF5
# compiles a C test, which a C++-only consumer (`project(c CXX)`) cannot run. No HDF5 header is
# in io's public ones.
target_link_libraries(xmr_io INTERFACE $<INSTALL_INTERFACE:xmr::hdf5>)
foreach(lib hdf5_cpp hdf5_hl hdf5)
  if(DEFINED HDF5_CXX_LIBRARY_${lib})
    set(_path ${HDF5_CXX_LIBRARY_${lib}})
  else()
    set(_path ${HDF5_C_LIBRARY_${lib}})
  endif()
  get_filename_component(_dir "${_path}" DIRECTORY)
  list(APPEND _xmr_hdf5_dirs ${_dir})
endforeach()
list(REMOVE_DUPLICATES _xmr_hdf5_dirs)
set(XMR_HDF5_LIBRARY_DIRS "${_xmr_hdf5_dirs}" CACHE INTERNAL "where the package config looks for HDF5")
