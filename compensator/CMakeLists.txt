# xmr::compensator: the Lagging-domain model, its exact inverse, calibration, metrics and the
# firmware header generator; compensator/lagging_domain_core.h is the freestanding C99 core.
# Standard library only (xmr::common is header-only and standard library only too), so that the
# core also builds for a microcontroller. The SIMD/threaded batch paths are batch/.
xmr_add_library(compensator SOURCES angle.cc lagging_domain.cc calibration.cc metrics.cc held_out.cc
                export_c.cc whole_sweep_fit.cc schedule.cc)
target_link_libraries(xmr_compensator PRIVATE xmr::common)
add_subdirectory(batch)
