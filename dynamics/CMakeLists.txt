# xmr::dynamics: time integration with SUNDIALS CVODE (a generic integrator) and the film models
# integrated along a field history (LLG ensemble, Jiles-Atherton). SUNDIALS stays private.
xmr_add_library(dynamics SOURCES ode_integrator.cc film_dynamics.cc)
target_link_libraries(xmr_dynamics PUBLIC xmr::sensor Eigen3::Eigen
                      PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
                              SUNDIALS::sunmatrixband SUNDIALS::sunlinsoldense SUNDIALS::sunlinsolband)
