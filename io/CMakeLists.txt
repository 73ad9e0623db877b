# xmr::io: reading and writing files: CSV logs and safe (atomic, never silently overwriting)
# outputs, parameter JSON, scenario YAML, HDF5 datasets.
xmr_add_library(io SOURCES files.cc params_json.cc scenario_yaml.cc hdf5_dataset.cc)
target_link_libraries(xmr_io PUBLIC xmr::compensator xmr::sim xmr::common
                      PRIVATE nlohmann_json::nlohmann_json yaml-cpp hdf5::hdf5_cpp hdf5::hdf5_hl hdf5::hdf5)
