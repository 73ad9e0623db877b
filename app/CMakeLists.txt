# The xmrsim command line: one file per subcommand (its options, its run: read, call the
# libraries, print). xmr_app holds the subcommands so that tests, benchmarks and the Python module
# call them directly through app/commands.h, which is free of CLI11; main.cc is a dispatcher over
# app/cli.h's table of subcommands.
add_library(xmr_app STATIC support.cc cli.cc calibrate.cc compensate.cc hme.cc suitability.cc
            export_c.cc run.cc simulate.cc sweep.cc keys.cc mpi_world.cc)
add_library(xmr::app ALIAS xmr_app)
target_include_directories(xmr_app PUBLIC ${XMR_INCLUDE_ROOT})
# app/commands.h needs only the standard library; everything else is the subcommands' own.
target_link_libraries(xmr_app PRIVATE xmr::io xmr::sim xmr::compensator xmr::compensator_batch
                                      xmr::fitting xmr::common nlohmann_json::nlohmann_json
                                      CLI11::CLI11)
xmr_set_warnings(xmr_app)
if(XMR_MPI AND MPI_C_FOUND)
  target_link_libraries(xmr_app PRIVATE MPI::MPI_C)
  target_compile_definitions(xmr_app PRIVATE XMR_HAVE_MPI)
endif()

add_executable(xmrsim main.cc)
# glog: the application, not the fitting library, decides how loud Ceres may be.
target_link_libraries(xmrsim PRIVATE xmr::app xmr::common CLI11::CLI11 glog::glog)
# `xmrsim --version`: the git revision (refreshed at every build) and the dependency versions
# this build was made against.
set(XMR_GIT_HEADER ${PROJECT_BINARY_DIR}/generated/xmrsim/app/git_revision.h)
add_custom_target(xmr_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${XMR_GIT_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/XmrGitRevision.cmake
  BYPRODUCTS ${XMR_GIT_HEADER} COMMENT "git revision" VERBATIM)
add_dependencies(xmrsim xmr_git_revision)
target_include_directories(xmrsim PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_compile_definitions(xmrsim PRIVATE
  XMR_DEPENDENCIES="Eigen ${Eigen3_VERSION}, SUNDIALS ${SUNDIALS_VERSION}, Ceres ${Ceres_VERSION}, HDF5 ${HDF5_VERSION}, yaml-cpp ${yaml-cpp_VERSION}, nlohmann-json ${nlohmann_json_VERSION}, CLI11 ${CLI11_VERSION}")
xmr_set_warnings(xmrsim)
# The executable sits at build/xmrsim, where the README's command runs it; the plot scripts sit
# at build/share/xmrsim/tools, where it finds them (as it does <prefix>/share/xmrsim/tools).
set_target_properties(xmrsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
foreach(script xmr_csv.py plot_run.py plot_sweep.py plot_lot.py plot_schedule.py plot_distance.py data/paper_table_a1_amr.csv
        data/paper_table_a2_tmr.csv)
  configure_file(${PROJECT_SOURCE_DIR}/tools/${script}
                 ${PROJECT_BINARY_DIR}/share/xmrsim/tools/${script} COPYONLY)
endforeach()
install(TARGETS xmrsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
