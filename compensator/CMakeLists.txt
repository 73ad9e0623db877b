# xmr::compensator: the Lagging-domain model, its calibration and metrics.
# Standard library only, so that the core also builds for a microcontroller.
xmr_add_library(compensator SOURCES angle.cc lagging_domain.cc calibration.cc metrics.cc batch.cc)
find_package(Threads REQUIRED)
target_link_libraries(xmr_compensator PRIVATE Threads::Threads)
# The batch kernels are built for several x86-64 levels; without contraction every level rounds
# the same way, so results do not depend on the machine.
set_source_files_properties(batch.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
