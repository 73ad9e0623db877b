# xmr::fitting: Ceres refinement of the Lagging-domain parameters (the only module seeing Ceres)
# and the model-selection policy that ends in it (model_choice.h).
xmr_add_library(fitting SOURCES refine.cc model_choice.cc)
target_link_libraries(xmr_fitting PUBLIC xmr::compensator PRIVATE Ceres::ceres Eigen3::Eigen)
