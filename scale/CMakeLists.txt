# xmr::scale: the magnetic scale's field (2D series, charged strips, 3D cuboids) and the read head.
xmr_add_library(scale SOURCES multipole_scale.cc cuboid_scale.cc read_head.cc)
target_link_libraries(xmr_scale PUBLIC Eigen3::Eigen xmr::common)
