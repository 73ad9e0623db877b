# xmr::sensor: film physics (Stoner-Wohlfarth grains, LLG right-hand sides, Jiles-Atherton),
# AMR/TMR bridges, readout electronics and angle decoding. Physics only: no integrator, no I/O.
xmr_add_library(sensor SOURCES demag.cc stoner_wohlfarth.cc llg.cc jiles_atherton.cc bridge.cc
                           electronics.cc decoder.cc sw_relax.cc)
target_link_libraries(xmr_sensor PUBLIC Eigen3::Eigen xmr::common)
target_link_libraries(xmr_sensor PRIVATE Threads::Threads)
# The grain kernels are built for several x86-64 levels; without contraction every level rounds
# the same way (common/simd.h).
set_source_files_properties(sw_relax.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
