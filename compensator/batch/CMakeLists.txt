# xmr::compensator_batch: host batch paths (time-parallel blocks, many channels, SIMD lanes).
xmr_add_library(compensator_batch SOURCES batch.cc)
target_link_libraries(xmr_compensator_batch PUBLIC xmr::compensator xmr::common PRIVATE
                      Threads::Threads)
# The batch kernels are built for several x86-64 levels; without contraction every level rounds
# the same way, so results do not depend on the machine.
set_source_files_properties(batch.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
