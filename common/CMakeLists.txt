# xmr::common: what every module shares and nothing else owns: physical constants, the seeded
# random streams, the thread loop, number formatting, error tiers and the version. Header-only,
# standard library only.
xmr_add_library(common HEADER_ONLY)
configure_file(version.h.in ${PROJECT_BINARY_DIR}/generated/xmrsim/common/version.h @ONLY)
target_include_directories(xmr_common INTERFACE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
install(FILES ${PROJECT_BINARY_DIR}/generated/xmrsim/common/version.h
        DESTINATION ${XMR_INSTALL_INCLUDEDIR}/common)
