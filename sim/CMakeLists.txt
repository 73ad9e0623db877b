# xmr::motion: the paper's motion profiles (calibration sweep, validation run). Standard library.
xmr_add_library(motion SOURCES motion.cc)
target_link_libraries(xmr_motion PUBLIC xmr::common)

if(XMR_BUILD_SIMULATOR)
  # xmr::sim: the virtual encoder end to end (scenario schema, pipeline, sweeps). No file I/O:
  # scenario files and datasets are io/'s.
  xmr_add_library(sim SOURCES scenario.cc encoder.cc pipeline.cc sweep.cc)
  target_link_libraries(xmr_sim
                        PUBLIC xmr::compensator xmr::scale xmr::sensor Eigen3::Eigen
                        PRIVATE xmr::common xmr::motion xmr::dynamics xmr::fitting)
endif()
