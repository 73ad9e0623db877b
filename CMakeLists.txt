cmake_minimum_required(VERSION 3.22)
project(xmrsim VERSION 0.2.0 LANGUAGES C CXX
        DESCRIPTION "Virtual magnetoresistive position encoder with a Lagging-domain hysteresis compensator")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# OFF builds only what needs nothing beyond the C++ standard library: the compensator (model,
# inverse, calibration, metrics, the C99 core and its header generator), its batch paths and
# the motion profiles. No third-party package is searched for then.
option(XMR_BUILD_SIMULATOR
       "Build the simulator, fitting, I/O and the xmrsim command line (Eigen, SUNDIALS, Ceres, HDF5, yaml-cpp, CLI11, nlohmann-json)"
       ON)
option(XMR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(XMR_BUILD_BENCH "Build the Google Benchmark programs" ON)
set(XMR_SANITIZERS "" CACHE STRING "Semicolon list of sanitizers, e.g. address;undefined")
option(XMR_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; see docs/fuzzing.md)" OFF)

include(GNUInstallDirs)
include(cmake/XmrWarnings.cmake)
include(cmake/XmrSanitizers.cmake)
include(cmake/XmrInstall.cmake)
xmr_make_include_root()

find_package(Threads REQUIRED)  # the batch paths and sweeps; part of the toolchain

if(XMR_BUILD_SIMULATOR)
  # pybind11 (pybind11-dev): the Python module. Optional; its libraries must then be
  # position-independent, which is set before any target is made.
  option(XMR_PYTHON "The Python module (on when pybind11 is found)" ON)
  if(XMR_PYTHON AND XMR_SANITIZERS)
    # A sanitized extension needs the sanitizer runtime in the interpreter that loads it, and
    # Debian's python3 has none.
    message(STATUS "sanitizers: no Python module (Debian's python3 cannot load a sanitized one)")
    set(XMR_PYTHON OFF)
  endif()
  if(XMR_PYTHON)
    set(Python_EXECUTABLE /usr/bin/python3)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.10 CONFIG QUIET)
    if(pybind11_FOUND)
      set(CMAKE_POSITION_INDEPENDENT_CODE ON)
    else()
      message(STATUS "pybind11 not found: no Python module (install pybind11-dev)")
    endif()
  endif()
endif()

# Standard library only.
add_subdirectory(common)
add_subdirectory(compensator)

if(XMR_BUILD_SIMULATOR)
  # Dependencies, each found once here; the module folders decide who links what.
  find_package(Eigen3 3.4 REQUIRED CONFIG)
  find_package(CLI11 2.1 REQUIRED CONFIG)
  find_package(Ceres 2.1 REQUIRED CONFIG)
  find_package(nlohmann_json 3.11 REQUIRED CONFIG)
  find_package(yaml-cpp 0.7 REQUIRED CONFIG)
  set(HDF5_PREFER_PARALLEL OFF)
  find_package(HDF5 1.10 REQUIRED COMPONENTS C CXX HL)  # HL: dimension scales
  find_package(SUNDIALS 6.4 REQUIRED CONFIG
               COMPONENTS cvode nvecserial sunmatrixdense sunmatrixband sunlinsoldense sunlinsolband)
  # Open MPI (libopenmpi-dev): `mpirun -n K xmrsim sweep` spreads a sweep's points over machines.
  # Optional: without it, sweeps run on the threads of one machine (docs/sweeps.md).
  option(XMR_MPI "Sweeps across machines with MPI (on when an MPI C library is found)" ON)
  if(XMR_MPI)
    find_package(MPI COMPONENTS C)
    if(NOT MPI_C_FOUND)
      message(STATUS "MPI not found: sweeps run on one machine (install libopenmpi-dev)")
    endif()
  endif()
  add_subdirectory(scale)
  add_subdirectory(sensor)
  add_subdirectory(dynamics)
  add_subdirectory(fitting)
  add_subdirectory(sim)  # the simulator, and the motion profiles
  add_subdirectory(io)
  add_subdirectory(app)
  if(XMR_PYTHON AND pybind11_FOUND)
    add_subdirectory(python)
  endif()
  install(DIRECTORY tools/ DESTINATION ${XMR_INSTALL_DATADIR}/tools
          FILES_MATCHING PATTERN "*.py" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE
          GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  # The paper's measured samples (Tables A1/A2) that the lot plot overlays.
  install(DIRECTORY tools/data/ DESTINATION ${XMR_INSTALL_DATADIR}/tools/data
          FILES_MATCHING PATTERN "*.csv")
  install(DIRECTORY scenarios/ DESTINATION ${XMR_INSTALL_DATADIR}/scenarios)
else()
  add_subdirectory(sim)  # the motion profiles only
endif()

xmr_install_package()

if(XMR_BUILD_TESTS)
  enable_testing()
  find_package(GTest 1.12 REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
if(XMR_BUILD_BENCH AND XMR_BUILD_SIMULATOR)
  find_package(benchmark 1.7 REQUIRED CONFIG)
  add_subdirectory(bench)
endif()
