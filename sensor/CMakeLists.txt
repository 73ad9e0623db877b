# xmr::sensor: film physics (Stoner-Wohlfarth grains, LLG right-hand sides, Jiles-Atherton),
# AMR/TMR bridges, readout electronics and angle decoding. Physics only: no integrator, no I/O.
xmr_add_library(sensor SOURCES demag.cc stoner_wohlfarth.cc llg.cc jiles_atherton.cc bridge.cc
                           electronics.cc decoder.cc)
target_link_libraries(xmr_sensor PUBLIC Eigen3::Eigen xmr::common)
