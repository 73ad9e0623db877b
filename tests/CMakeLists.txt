include(GoogleTest)
# Sanitized Debug builds run the end-to-end scenarios 20x slower.
if(XMR_SANITIZERS)
  set(XMR_TEST_TIMEOUT 3000)
else()
  set(XMR_TEST_TIMEOUT 300)
endif()
# xmr_add_test(<name> SOURCES ... LIBS ...): one GoogleTest program, its tests registered in ctest.
function(xmr_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  # The modules' headers through XMR_INCLUDE_ROOT ("xmrsim/..."); the source root for the
  # tests' own ("tests/support/...").
  target_include_directories(${name} PRIVATE ${XMR_INCLUDE_ROOT} ${PROJECT_SOURCE_DIR})
  # Where a test compiles C against the core header, as a firmware project would.
  target_compile_definitions(${name} PRIVATE XMR_INCLUDE_ROOT="${XMR_INCLUDE_ROOT}")
  xmr_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT})
endfunction()

# Shared fixtures and the synthetic example log (tests and benchmarks).
add_library(xmr_test_support STATIC support/example_log.cc)
target_include_directories(xmr_test_support PUBLIC ${XMR_INCLUDE_ROOT} ${PROJECT_SOURCE_DIR})
target_link_libraries(xmr_test_support PUBLIC xmr::compensator xmr::motion xmr::common)
xmr_set_warnings(xmr_test_support)

# The compensator's tests link the compensator, its batch paths and the test support only.
xmr_add_test(compensator_test
  SOURCES compensator/play_operator_test.cc compensator/inverse_test.cc
          compensator/calibration_test.cc compensator/metrics_test.cc compensator/core_test.cc
          compensator/batch_test.cc compensator/export_c_test.cc compensator/schedule_test.cc
          common/parallel_test.cc
  LIBS xmr::compensator xmr::compensator_batch xmr::common xmr_test_support)
# export-c's headers are compiled, with the core, by gcc and clang in C99 (ExportC.* tests).
target_compile_definitions(compensator_test PRIVATE XMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Packaging: the install tree and its consumers (see tests/packaging/).
add_subdirectory(packaging)

if(NOT XMR_BUILD_SIMULATOR)
  return()
endif()

xmr_add_test(io_test SOURCES io/files_test.cc LIBS xmr::io)
xmr_add_test(cli_test SOURCES app/cli_test.cc app/commands_test.cc app/hostile_test.cc
             LIBS xmr::app xmr::io xmr::compensator xmr::compensator_batch xmr_test_support
                  nlohmann_json::nlohmann_json hdf5::hdf5_cpp hdf5::hdf5)  # reads outputs back
target_compile_definitions(cli_test PRIVATE XMRSIM_BINARY="$<TARGET_FILE:xmrsim>"
                           XMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" XMR_C_COMPILER="${CMAKE_C_COMPILER}")
add_dependencies(cli_test xmrsim)
# main.cc is a short dispatcher; each subcommand's options are registered in its own file.
add_test(NAME Cli.MainIsADispatcherAndOptionsLiveWithTheirCommand
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/app/cli_layout_check.py
                 $<TARGET_FILE:xmrsim> ${PROJECT_SOURCE_DIR})
# Fuzz targets of the readers (tests/fuzz). Every build replays each target's shipped corpus
# (crash inputs found by fuzzing are added to it); -DXMR_FUZZ=ON with clang also builds the
# libFuzzer programs fuzz_<reader> (docs/fuzzing.md).
foreach(reader csv scenario params hdf5)
  add_executable(fuzz_${reader}_replay fuzz/fuzz_${reader}.cc fuzz/replay_main.cc)
  target_link_libraries(fuzz_${reader}_replay PRIVATE xmr::io xmr::sim xmr::compensator)
  target_include_directories(fuzz_${reader}_replay PRIVATE ${PROJECT_SOURCE_DIR})
  xmr_set_warnings(fuzz_${reader}_replay)
  add_test(NAME Fuzz.CorpusReplay.${reader}
           COMMAND fuzz_${reader}_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${reader})
  set_tests_properties(Fuzz.CorpusReplay.${reader} PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT})
  if(XMR_FUZZ)
    add_executable(fuzz_${reader} fuzz/fuzz_${reader}.cc)
    target_link_libraries(fuzz_${reader} PRIVATE xmr::io xmr::sim xmr::compensator)
    target_include_directories(fuzz_${reader} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${reader} PRIVATE XMR_FUZZ_IN_PROCESS)
    target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# docs/using_data.md: its Python (and, where installed, Octave) recipe runs on a fresh dataset.
# The README's scenario table gives the golden results the Golden tests check.
add_test(NAME Docs.ReadmeScenarioTableIsTheGoldens
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/scenario_table.py ${PROJECT_SOURCE_DIR}
                 --check)
set_tests_properties(Docs.ReadmeScenarioTableIsTheGoldens PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT})
add_test(NAME Docs.UsingDataRecipes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_recipes.sh $<TARGET_FILE:xmrsim>
                 ${PROJECT_SOURCE_DIR}/docs/using_data.md)
set_tests_properties(Docs.UsingDataRecipes PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT ${XMR_TEST_TIMEOUT})

# tools/strip_cross_section.py (the probe docs/film.md quotes): its kernel against the closed-form
# width average, its particle against the equilibrium condition, a rigid strip against the
# particle. Skipped (77) where numpy is missing.
add_test(NAME Tools.StripCrossSectionClosedForms
         COMMAND bash -c "/usr/bin/python3 -c 'import numpy' 2>/dev/null || exit 77; exec /usr/bin/python3 \"$0\" --check"
                 ${PROJECT_SOURCE_DIR}/tools/strip_cross_section.py)
set_tests_properties(Tools.StripCrossSectionClosedForms PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT ${XMR_TEST_TIMEOUT})

# The sensing-distance studies: from 0.2 mm past the working range's end, HME before never falls
# by more than 3% from one point to the next and every point beyond is field_too_weak. The
# grounded AMR film on a 0.1 mm grid, TMR on a 0.05 mm one; sweep's summary line names the end.
foreach(study amr_default=0.2:3.2:31 tmr_default=0.2:1.0:17)
  string(REPLACE "=" ";" parts ${study})
  list(GET parts 0 scen)
  list(GET parts 1 grid)
  add_test(NAME Sweep.DistanceStudyRisesToTheFlag.${scen}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/distance_sweep_check.py
                   $<TARGET_FILE:xmrsim> ${PROJECT_SOURCE_DIR}/scenarios/${scen}.yaml ${grid})
  set_tests_properties(Sweep.DistanceStudyRisesToTheFlag.${scen} PROPERTIES
                       TIMEOUT ${XMR_TEST_TIMEOUT} PROCESSORS 2)
endforeach()

# tools/plot_sweep.py on synthetic sweeps: flagged points and errors marked and counted, never
# drawn at their values or dropped; lots and many-valued second keys with bounded legends.
# Skipped (77) where matplotlib is missing.
add_test(NAME Tools.SweepPlotMarksAndCountsEveryPoint
         COMMAND bash -c "/usr/bin/python3 -c 'import matplotlib' 2>/dev/null || exit 77; exec /usr/bin/python3 \"$0\" \"$1\""
                 ${CMAKE_CURRENT_SOURCE_DIR}/tools/plot_sweep_check.py ${PROJECT_SOURCE_DIR}/tools)
set_tests_properties(Tools.SweepPlotMarksAndCountsEveryPoint PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT ${XMR_TEST_TIMEOUT})

# The documentation site (docs/, Sphinx with MyST from Debian) builds with warnings as errors (a
# link to a missing page or section fails it); every relative link of the README and docs/
# resolves and no page speaks of the project's history; the reference's generated parts (the
# CLI's --help, the scenario keys from the schema, the HDF5 layout, the installed headers) and
# the measured numbers the pages quote are current; the README's and the tutorials' code runs.
add_test(NAME Docs.SiteBuildsWithoutWarnings
         COMMAND /usr/bin/python3 -m sphinx -W --keep-going -q -E -b html
                 ${PROJECT_SOURCE_DIR}/docs ${PROJECT_BINARY_DIR}/docs/html)
add_test(NAME Docs.LinksResolveAndNoHistory
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py
                 ${PROJECT_SOURCE_DIR})
add_test(NAME Docs.ReferenceIsCurrent
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/docs_reference.py
                 $<TARGET_FILE:xmrsim> ${PROJECT_SOURCE_DIR} --check)
add_test(NAME Docs.NumbersAreCurrent
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/doc_numbers.py
                 $<TARGET_FILE:xmrsim> ${PROJECT_SOURCE_DIR} --check)
set_tests_properties(Docs.SiteBuildsWithoutWarnings Docs.LinksResolveAndNoHistory
                     Docs.ReferenceIsCurrent PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT})
# It reruns the lot of 200 sensors, several sweeps and the tests that measure what the pages
# quote: about 3 minutes on 2 cores, hence three times the usual limit.
math(EXPR _xmr_numbers_timeout "3 * ${XMR_TEST_TIMEOUT}")
set_tests_properties(Docs.NumbersAreCurrent PROPERTIES TIMEOUT ${_xmr_numbers_timeout} PROCESSORS 2)
set(_xmr_doc_pages docs/tutorials/first_run.md docs/tutorials/own_log.md
    docs/tutorials/distance_study.md docs/tutorials/production_lot.md docs/sweeps.md
    docs/firmware.md)
if(TARGET xmrsim_python)  # the README imports the module
  list(APPEND _xmr_doc_pages README.md)
endif()
foreach(page ${_xmr_doc_pages})
  string(REGEX REPLACE "^.*/|\\.md$" "" _name ${page})
  add_test(NAME Docs.CodeBlocksRun.${_name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_code_blocks.py
                   ${PROJECT_SOURCE_DIR}/${page} $<TARGET_FILE:xmrsim>)
  set_tests_properties(Docs.CodeBlocksRun.${_name} PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT}
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
endforeach()

# The documentation's figures stay readable: at most 8 legend entries a panel, no text under
# 7 pt (tools/plot_run.py, plot_distance.py, plot_schedule.py on data of the docs' size).
add_test(NAME Tools.FiguresHaveReadableLegends
         COMMAND bash -c "/usr/bin/python3 -c 'import matplotlib, h5py' 2>/dev/null || exit 77; exec /usr/bin/python3 \"$0\" \"$1\" \"$2\""
                 ${CMAKE_CURRENT_SOURCE_DIR}/tools/figure_legends_check.py $<TARGET_FILE:xmrsim>
                 ${PROJECT_SOURCE_DIR}/tools)
set_tests_properties(Tools.FiguresHaveReadableLegends PROPERTIES SKIP_RETURN_CODE 77
                     TIMEOUT ${XMR_TEST_TIMEOUT})

# docs/regression_gate.md: the gate's recipes (ctest in a consumer project, pytest) as written.
add_test(NAME Docs.RegressionGateRecipe
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_code_blocks.py
                 ${PROJECT_SOURCE_DIR}/docs/regression_gate.md $<TARGET_FILE:xmrsim>)
set_tests_properties(Docs.RegressionGateRecipe PROPERTIES TIMEOUT ${XMR_TEST_TIMEOUT})

# The Python module against the CLI (pytest), when the module is built.
if(TARGET xmrsim_python)
  add_test(NAME Python.ModuleMatchesTheCommandLine
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py)
  set_tests_properties(Python.ModuleMatchesTheCommandLine PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;XMRSIM=$<TARGET_FILE:xmrsim>"
    TIMEOUT ${XMR_TEST_TIMEOUT})
  # `pip install .` into a fresh virtual environment, with its own CMake build (a few minutes).
  add_test(NAME Python.PipInstallInAFreshVenv
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/pip_install.sh ${PROJECT_SOURCE_DIR}
                   $<TARGET_FILE:xmrsim>)
  set_tests_properties(Python.PipInstallInAFreshVenv PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1200)
  # docs/python.md: every code block, in order, as written; the API reference from the
  # docstrings is current.
  add_test(NAME Docs.PythonTutorial
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_code_blocks.py
                   ${PROJECT_SOURCE_DIR}/docs/python.md $<TARGET_FILE:xmrsim>)
  add_test(NAME Docs.PythonApiReferenceIsCurrent
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/python_api.py --check
                   ${PROJECT_SOURCE_DIR}/docs/python_api.md)
  set_tests_properties(Docs.PythonTutorial Docs.PythonApiReferenceIsCurrent PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python" TIMEOUT ${XMR_TEST_TIMEOUT})
endif()

# Sweeps: the same sweep.csv for -j 1, -j 2 and mpirun -n 2 (when built with MPI), and
# after a kill and --resume.
if(XMR_MPI AND MPI_C_FOUND)
  set(_xmr_mpiexec ${MPIEXEC_EXECUTABLE})
else()
  set(_xmr_mpiexec "")
endif()
add_test(NAME Sweep.SameFileForThreadsRanksAndAfterAKillAndResume
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/sweep_resume.sh $<TARGET_FILE:xmrsim>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/sweep_resume "${_xmr_mpiexec}")
set_tests_properties(Sweep.SameFileForThreadsRanksAndAfterAKillAndResume PROPERTIES
                     TIMEOUT ${XMR_TEST_TIMEOUT} PROCESSORS 2)
if(XMR_SANITIZERS)
  # Open MPI's components keep allocations until exit from modules already unloaded, which
  # LeakSanitizer reports without a name to suppress. Leaks are checked by every other test;
  # this one still runs under the address and undefined-behaviour sanitizers.
  set_tests_properties(Sweep.SameFileForThreadsRanksAndAfterAKillAndResume PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()

xmr_add_test(scale_test SOURCES scale/field_test.cc LIBS xmr::scale)
xmr_add_test(sensor_test
  SOURCES sensor/stoner_wohlfarth_test.cc sensor/llg_test.cc sensor/jiles_atherton_test.cc
          sensor/bridge_test.cc
  LIBS xmr::sensor xmr::scale)
xmr_add_test(film_dynamics_test SOURCES dynamics/film_dynamics_test.cc LIBS xmr::dynamics)
xmr_add_test(scenario_test SOURCES sim/scenario_test.cc sim/encoder_test.cc sim/sweep_test.cc
             LIBS xmr::sim xmr::io)
target_compile_definitions(scenario_test PRIVATE XMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
xmr_add_test(regression_test SOURCES regression/scenarios_test.cc
             LIBS xmr::sim xmr::io nlohmann_json::nlohmann_json)
target_compile_definitions(regression_test PRIVATE XMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
xmr_add_test(fitting_test SOURCES fitting/refine_test.cc fitting/model_choice_test.cc
             LIBS xmr::fitting xmr::sim xmr::io xmr::motion xmr_test_support)
target_compile_definitions(fitting_test PRIVATE XMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Firmware: headers generated by `xmrsim export-c` from tests/firmware/params.json, a recorded
# trajectory with the host library's results, a host C99 build, and, where Debian's
# arm-none-eabi toolchain is installed, a Cortex-M4F build run under qemu-system-arm (mps2-an386).
add_executable(make_vectors firmware/make_vectors.cc)
target_link_libraries(make_vectors PRIVATE xmr::io xmr::compensator xmr::motion)
target_include_directories(make_vectors PRIVATE ${XMR_INCLUDE_ROOT})
set(XMR_FW_DIR ${PROJECT_SOURCE_DIR}/tests/firmware)
set(XMR_FW_GEN ${CMAKE_CURRENT_BINARY_DIR}/firmware_gen)
set(XMR_FW_HEADERS ${XMR_FW_GEN}/lagging_domain_params.h ${XMR_FW_GEN}/lagging_domain_params_q32.h
    ${XMR_FW_GEN}/firmware_vectors.h ${XMR_FW_GEN}/lagging_domain_params_pos.h
    ${XMR_FW_GEN}/lagging_domain_params_pos_q32.h ${XMR_FW_GEN}/firmware_vectors_pos.h
    ${XMR_FW_GEN}/lagging_domain_params_sched.h ${XMR_FW_GEN}/lagging_domain_params_sched_q32.h
    ${XMR_FW_GEN}/firmware_vectors_sched.h)
add_custom_command(OUTPUT ${XMR_FW_HEADERS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${XMR_FW_GEN}
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params.json -o ${XMR_FW_GEN}/lagging_domain_params.h --force
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params.json --format q32 --name xmr_ld_params_q32
          -o ${XMR_FW_GEN}/lagging_domain_params_q32.h --force
  COMMAND make_vectors ${XMR_FW_DIR}/params.json ${XMR_FW_GEN}/firmware_vectors.h
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params_position.json --name xmr_ld_pos
          -o ${XMR_FW_GEN}/lagging_domain_params_pos.h --force
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params_position.json --format q32 --name xmr_ld_pos_q32
          -o ${XMR_FW_GEN}/lagging_domain_params_pos_q32.h --force
  COMMAND make_vectors ${XMR_FW_DIR}/params_position.json ${XMR_FW_GEN}/firmware_vectors_pos.h
          xmr_fwp
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params_schedule.json --name xmr_ld_sched
          -o ${XMR_FW_GEN}/lagging_domain_params_sched.h --force
  COMMAND xmrsim export-c ${XMR_FW_DIR}/params_schedule.json --format q32 --name xmr_ld_sched_q32
          -o ${XMR_FW_GEN}/lagging_domain_params_sched_q32.h --force
  COMMAND make_vectors ${XMR_FW_DIR}/params_schedule.json ${XMR_FW_GEN}/firmware_vectors_sched.h
          xmr_fws
  DEPENDS xmrsim make_vectors ${XMR_FW_DIR}/params.json ${XMR_FW_DIR}/params_position.json
          ${XMR_FW_DIR}/params_schedule.json
  COMMENT "firmware: export-c headers and recorded vectors")
add_executable(firmware_host firmware/firmware_main.c ${XMR_FW_HEADERS})
set_target_properties(firmware_host PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(firmware_host PRIVATE ${XMR_INCLUDE_ROOT} ${XMR_FW_GEN})
target_compile_options(firmware_host PRIVATE -Wall -Wextra -pedantic -ffp-contract=off)
add_test(NAME Firmware.HostBuildReproducesTheHostLibrary COMMAND firmware_host)
# The core's binary-angle helpers, as C99 under -Werror.
add_executable(firmware_angle_helpers firmware/angle_helpers.c)
set_target_properties(firmware_angle_helpers PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                        C_EXTENSIONS OFF)
target_include_directories(firmware_angle_helpers PRIVATE ${XMR_INCLUDE_ROOT})
target_compile_options(firmware_angle_helpers PRIVATE -Wall -Wextra -Werror -pedantic)
add_test(NAME Firmware.BinaryAngleHelpers COMMAND firmware_angle_helpers)

find_program(XMR_ARM_GCC arm-none-eabi-gcc)
find_program(XMR_QEMU_ARM qemu-system-arm)
if(XMR_ARM_GCC)
  set(XMR_FW_ELF ${CMAKE_CURRENT_BINARY_DIR}/firmware_m4.elf)
  add_custom_command(OUTPUT ${XMR_FW_ELF}
    COMMAND ${XMR_ARM_GCC} -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2 -std=c99
            -ffreestanding -ffp-contract=off -nostdlib -Wall -Wextra -DXMR_FW_SEMIHOSTING
            -I${XMR_INCLUDE_ROOT} -I${XMR_FW_GEN} -T ${XMR_FW_DIR}/mps2_an386.ld
            ${XMR_FW_DIR}/startup_m4.c ${XMR_FW_DIR}/firmware_main.c -lgcc -o ${XMR_FW_ELF}
    DEPENDS ${XMR_FW_HEADERS} ${XMR_FW_DIR}/firmware_main.c ${XMR_FW_DIR}/startup_m4.c
            ${XMR_FW_DIR}/mps2_an386.ld ${PROJECT_SOURCE_DIR}/compensator/lagging_domain_core.h
    COMMENT "firmware: Cortex-M4F build")
  add_custom_target(firmware_m4 ALL DEPENDS ${XMR_FW_ELF})
  add_test(NAME Firmware.CortexM4CodeSizeAndStep
           COMMAND bash ${XMR_FW_DIR}/report_m4.sh ${XMR_FW_ELF})
  if(XMR_QEMU_ARM)
    add_test(NAME Firmware.CortexM4UnderQemuReproducesTheHostLibrary
             COMMAND ${XMR_QEMU_ARM} -M mps2-an386 -nographic -semihosting -kernel ${XMR_FW_ELF})
    set_tests_properties(Firmware.CortexM4UnderQemuReproducesTheHostLibrary PROPERTIES TIMEOUT 120
                         PASS_REGULAR_EXPRESSION "firmware: both models reproduce the host library")
  endif()
else()
  message(STATUS "xmrsim: arm-none-eabi-gcc not found; the Cortex-M4 firmware test is skipped")
endif()
