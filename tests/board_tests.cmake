# The flight board's build (RIGIDLIFT_BOARD_BUILD: the aero and aarch64 presets),
# included from tests/CMakeLists.txt after the on-target suites.

# The on-target suites: everything but the host SIL's tests (sil, live, noheap,
# campaigns), which fly the simulator on this machine.
set(rigidlift_board_suites base_tests control_tests hal_tests syscall_tests drivers_tests
                           console_tests tuning_tests runtime_tests firmware_tests)

# The data the suites read, staged where tests/test_data.hpp looks for it:
# <build>/share/rigidlift/tests, beside <build>/bin (the executables), as
# /usr/share/rigidlift/tests is for /usr/libexec/rigidlift-tests once installed
# (one level deeper: test_data.hpp tries ../share, then ../../share).
# Copies, rebuilt when a source file changes.
set(rigidlift_test_data_root ${CMAKE_BINARY_DIR}/share/rigidlift/tests)
file(GLOB rigidlift_test_data_files CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}
     ${PROJECT_SOURCE_DIR}/board/*.toml ${PROJECT_SOURCE_DIR}/board/scenarios/*.toml)
list(APPEND rigidlift_test_data_files firmware/PROTOCOL.md README.md)
set(rigidlift_test_data_staged "")
foreach(file IN LISTS rigidlift_test_data_files)
  add_custom_command(OUTPUT ${rigidlift_test_data_root}/${file}
                     COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/${file}
                             ${rigidlift_test_data_root}/${file}
                     DEPENDS ${PROJECT_SOURCE_DIR}/${file}
                     COMMENT "Staging test data ${file}")
  list(APPEND rigidlift_test_data_staged ${rigidlift_test_data_root}/${file})
endforeach()
add_custom_target(rigidlift_test_data DEPENDS ${rigidlift_test_data_staged})

# Installed (component `tests`, package rigidlift-tests): the suites and
# run-tests in /usr/libexec/rigidlift-tests, their data in
# /usr/share/rigidlift/tests. Literal paths, not GNUInstallDirs': the
# executables find the data at ../../share/rigidlift/tests and the programs at
# ../../bin (tests/test_data.hpp).
install(TARGETS ${rigidlift_board_suites} RUNTIME DESTINATION libexec/rigidlift-tests
        COMPONENT tests)
install(PROGRAMS ${CMAKE_CURRENT_SOURCE_DIR}/run-tests DESTINATION libexec/rigidlift-tests
        COMPONENT tests)
install(DIRECTORY ${rigidlift_test_data_root}/ DESTINATION share/rigidlift/tests COMPONENT tests)

# The control of fw_has_no_simulator: the same fw_main compiled as the host
# builds compile it (--hal host, the bus models linked), with this build's
# compiler and nm, so that the check is seen to find what it looks for. Built
# for the test only, never installed.
add_executable(rigidlift-fw-sil-control EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/firmware/apps/fw_main.cpp)
target_compile_definitions(rigidlift-fw-sil-control PRIVATE RIGIDLIFT_WITH_SIL_HAL=1)
target_link_libraries(rigidlift-fw-sil-control PRIVATE rigidlift_runtime rigidlift_bus_devices
                                                       CLI11::CLI11)
add_custom_target(rigidlift_board_checks ALL DEPENDS rigidlift-fw-sil-control)

list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " rigidlift_emulator_words)
rigidlift_link_closure(rigidlift-fw fw_closure)
# The board's rigidlift-fw carries no simulator: no rigidlift_hal_host /
# rigidlift_bus_devices / rigidlift_sil* in its link closure, no hal::host or
# firmware::sil symbol, no `--hal host` or `--world` in its --help.
add_test(NAME fw_has_no_simulator
         COMMAND env NM=${CMAKE_NM} EMULATOR=${rigidlift_emulator_words} sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/fw_has_no_simulator.sh $<TARGET_FILE:rigidlift-fw>
                 $<TARGET_FILE:rigidlift-fw-sil-control> ${fw_closure})

# No board binary embeds this source tree's path (a test reading its data from
# there would pass here and fail on the board). The control: this build's
# CTestTestfile.cmake, which names the tree.
add_test(NAME board_binaries_name_no_source_dir
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/no_source_dir.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/CTestTestfile.cmake
                 $<TARGET_FILE:rigidlift-fw> $<TARGET_FILE:rigidlift-inspect>
                 $<TARGET_FILE:rigidlift-gcs> $<TARGET_FILE:rigidlift-keygen>
                 $<TARGET_FILE:base_tests>
                 $<TARGET_FILE:control_tests> $<TARGET_FILE:hal_tests>
                 $<TARGET_FILE:syscall_tests> $<TARGET_FILE:drivers_tests> $<TARGET_FILE:console_tests>
                 $<TARGET_FILE:tuning_tests> $<TARGET_FILE:runtime_tests>
                 $<TARGET_FILE:firmware_tests>)

# The installed suites as the board runs them: `cmake --install` of the tests
# component into a temporary root, rigidlift-inspect, rigidlift-gcs and rigidlift-keygen copied to
# its usr/bin (standing in for the rigidlift package, which installs them
# there), then its run-tests, from another working directory. Natively only:
# under qemu it would run every suite a second time (minutes).
if(NOT CMAKE_CROSSCOMPILING_EMULATOR)
  add_test(NAME installed_tests_run
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/installed_tests_run.sh ${CMAKE_BINARY_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/installed-root $<TARGET_FILE:rigidlift-inspect>
                   $<TARGET_FILE:rigidlift-gcs> $<TARGET_FILE:rigidlift-keygen>)
  # It runs every suite again: alone, after them.
  set_tests_properties(installed_tests_run PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
endif()

# The lockstep paper-y of the rig's team file with this build's rigidlift-sim
# (under qemu) against an x86-64 build's (the aero preset's by default): the same
# log.csv within tests/sim_log_compare.py's tolerance.
if(CMAKE_CROSSCOMPILING_EMULATOR)
  set(RIGIDLIFT_REFERENCE_SIM ${PROJECT_SOURCE_DIR}/build/aero/bin/rigidlift-sim
      CACHE FILEPATH "the x86-64 rigidlift-sim whose log.csv the cross build's must match")
  add_test(NAME sim_matches_x86_64
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim_log_compare.py
                   --reference-sim ${RIGIDLIFT_REFERENCE_SIM} --sim $<TARGET_FILE:rigidlift-sim>
                   --emulator ${rigidlift_emulator_words} --board board/qdrone-pair.toml
                   --scenario board/scenarios/paper-y.toml --seed 1
                   --out ${CMAKE_CURRENT_BINARY_DIR}/sim-compare
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # 77: no reference build (scripts/test-target aarch64 builds it).
  set_tests_properties(sim_matches_x86_64 PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# What the rigidlift-tests package holds, for scripts/package (firmware/service
# defines the target where the packages are built).
if(TARGET rigidlift_package_contents)
  add_dependencies(rigidlift_package_contents ${rigidlift_board_suites} rigidlift_test_data)
endif()
