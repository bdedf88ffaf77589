find_package(Threads REQUIRED)
# One CppUTest executable per top-level module, each registered with ctest.
# Test sources are globbed per module folder so that adding a test file needs
# no CMake edit.
function(rigidlift_add_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} PkgConfig::CPPUTEST)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(RIGIDLIFT_BOARD_BUILD)
    # No path of this machine: the data beside the executable (tests/test_data.hpp).
    target_compile_definitions(${name} PRIVATE RIGIDLIFT_TEST_DATA_RELOCATABLE=1)
    add_dependencies(${name} rigidlift_test_data)
  else()
    target_compile_definitions(${name} PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               RIGIDLIFT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  endif()
  add_test(NAME ${name} COMMAND ${name} -c)
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    # The programs a test runs (rigidlift-inspect, rigidlift-gcs) run under the
    # same emulator: no binfmt_misc here (tests/test_data.hpp).
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " emulator_words)
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "RIGIDLIFT_TEST_EMULATOR=${emulator_words}")
  endif()
endfunction()

rigidlift_add_test_suite(base_tests base rigidlift_base Threads::Threads)
rigidlift_add_test_suite(control_tests control rigidlift_control)
# The tests' reference linear algebra (Eigen's SVD, eigen solver, matrix
# exponential; tests/control/linear_algebra.hpp says why it is one file) is
# Eigen's code, not ours: not optimised under the sanitizers. It stays
# sanitized: Eigen's aligned allocator differs with and without ASan, and a
# matrix allocated in one file is freed in another.
if(RIGIDLIFT_SANITIZE)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/control/linear_algebra.cpp
                              PROPERTIES COMPILE_OPTIONS "-O0")
endif()
rigidlift_add_test_suite(firmware_tests firmware rigidlift_firmware rigidlift_config rigidlift_record
                         rigidlift_gcs rigidlift_hal_host PkgConfig::SODIUM)
# The parameter store and the console's commands (issue 13).
rigidlift_add_test_suite(tuning_tests tuning rigidlift_tuning)
# The board runtime's pure parts and files (watchdog gate, status file).
rigidlift_add_test_suite(runtime_tests runtime rigidlift_runtime rigidlift_hal_host PkgConfig::SODIUM)
rigidlift_add_test_suite(hal_tests hal rigidlift_hal rigidlift_hal_host rigidlift_hal_linux)
# UdpLink's read-ahead counted in system calls: its own binary, since it
# interposes libc's receive calls (tests/syscalls/receive_call_counter.cpp).
rigidlift_add_test_suite(syscall_tests syscalls rigidlift_hal_linux ${CMAKE_DL_LIBS})
# The serial console over real pseudo-terminals: the line editor, the server's
# thread, and hal/linux's device and pty opening.
rigidlift_add_test_suite(console_tests console rigidlift_console rigidlift_hal_linux Threads::Threads)
# The driver tests run the drivers against their bus models (hal/host).
rigidlift_add_test_suite(drivers_tests drivers rigidlift_drivers rigidlift_hal_host)
# Scenario tests: whole flights of the real firmware in the lockstep simulator.
# Host builds only (the SIL's), as is everything after tests/board_tests.cmake.
if(NOT RIGIDLIFT_BOARD_BUILD)
rigidlift_add_test_suite(sil_tests sil rigidlift_sil_live rigidlift_sil_udp)
add_dependencies(sil_tests rigidlift-sim)

# No heap after initialisation, over a whole simulated flight. Not linked with
# CppUTest: its leak detector replaces the global operator new.
add_executable(noheap_tests ${CMAKE_CURRENT_SOURCE_DIR}/noheap/noheap_main.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/noheap/allocation_functions.cpp)
target_link_libraries(noheap_tests PRIVATE rigidlift_sil rigidlift_sil_udp)
target_compile_definitions(noheap_tests PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME noheap_tests COMMAND noheap_tests)
endif()
# The firmware tests run rigidlift-inspect as a real process.
add_dependencies(firmware_tests rigidlift-inspect rigidlift-gcs rigidlift-keygen)

# Every library `target` links, directly or through others (our targets only).
function(rigidlift_link_closure target out)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" t "${t}")
    if(NOT TARGET ${t} OR t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})
    get_target_property(type ${t} TYPE)
    set(deps "")
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(direct ${t} LINK_LIBRARIES)
      if(direct)
        list(APPEND deps ${direct})
      endif()
    endif()
    get_target_property(interface ${t} INTERFACE_LINK_LIBRARIES)
    if(interface)
      list(APPEND deps ${interface})
    endif()
    list(APPEND todo ${deps})
  endwhile()
  list(REMOVE_ITEM seen ${target})
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# rigidlift-gcs links no simulator (neither rigidlift_sil nor rigidlift_hal_host)
# and its binary defines no simulator symbol; rigidlift-sim is the check's control.
rigidlift_link_closure(rigidlift-gcs gcs_closure)
add_test(NAME gcs_links_no_simulator
         COMMAND env NM=${CMAKE_NM} sh ${CMAKE_CURRENT_SOURCE_DIR}/gcs_links_no_simulator.sh
                 $<TARGET_FILE:rigidlift-gcs> $<TARGET_FILE:rigidlift-sim> ${gcs_closure})

# A flight board's build: its own checks, install rules and nothing of the host
# SIL's tests below (live, campaigns, allocation trap, layering).
if(RIGIDLIFT_BOARD_BUILD)
  include(${CMAKE_CURRENT_SOURCE_DIR}/board_tests.cmake)
  return()
endif()

# Architecture: the include arrows of docs/architecture.md (control -> nothing of ours, ...).
add_test(NAME layering COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering.sh ${PROJECT_SOURCE_DIR})

# The real-time thread of rigidlift-fw allocates nothing after initialisation:
# the same firmware linked with an allocation trap (tests/noheap/rt_alloc_trap.cpp)
# and a test-only stall of the real-time thread (tests/noheap/rt_stall_hook.cpp)
# flies in the live SIL tests; the trap's own test proves it catches an allocation.
add_executable(rigidlift-fw-alloctrap $<TARGET_OBJECTS:rigidlift_fw_main>
                                      ${CMAKE_CURRENT_SOURCE_DIR}/noheap/rt_alloc_trap.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/noheap/allocation_functions.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/noheap/rt_stall_hook.cpp)
target_link_libraries(rigidlift-fw-alloctrap PRIVATE rigidlift_runtime rigidlift_bus_devices CLI11::CLI11)
add_executable(rt_alloc_trap_selftest ${CMAKE_CURRENT_SOURCE_DIR}/noheap/rt_alloc_trap_selftest.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/noheap/rt_alloc_trap.cpp
                                      ${CMAKE_CURRENT_SOURCE_DIR}/noheap/allocation_functions.cpp)
add_test(NAME rt_alloc_trap_selftest COMMAND rt_alloc_trap_selftest)

# The live multi-process SIL: real processes over real UDP on loopback in real
# time. Run alone (RUN_SERIAL): each flight is real-time and the machine has 2 cores.
rigidlift_add_test_suite(live_tests live rigidlift_config)
add_dependencies(live_tests rigidlift-fw rigidlift-fw-alloctrap rigidlift-sim rigidlift-inspect
                 rigidlift-gcs rigidlift-keygen)
set_tests_properties(live_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)

# Monte Carlo campaigns (scripts/campaign). The tool's own logic, on a fake
# simulator (tests/campaign/fake_sim): seconds.
add_test(NAME campaign_tool_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/campaign/test_campaign.py)
# Every Python CSV reader (scripts/csv_log.py: plot, sil_table.py, campaign,
# sim_log_compare.py, test_can_log.py) drops a torn last line and says so,
# on real truncated files: seconds.
add_test(NAME torn_csv_tests COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/csv/test_torn_csv.py)
# Issue 10's campaign: seeds 9001-9030 of paper-x, paper-y and hover-long on
# both pair boards (180 flights, about 35 s on 2 cores); fails on any crash or
# failed run. It flies the RELEASE rigidlift-sim (the sanitizers would make it
# an hour): this build's own when not sanitized, else the release preset's
# (scripts/test builds it); RIGIDLIFT_CAMPAIGN_SIM names another.
set(RIGIDLIFT_CAMPAIGN_SIM "" CACHE FILEPATH "the release rigidlift-sim campaign_tests flies")
if(RIGIDLIFT_CAMPAIGN_SIM)
  set(campaign_sim ${RIGIDLIFT_CAMPAIGN_SIM})
elseif(RIGIDLIFT_SANITIZE)
  set(campaign_sim ${PROJECT_SOURCE_DIR}/build/release/bin/rigidlift-sim)
else()
  set(campaign_sim $<TARGET_FILE:rigidlift-sim>)
endif()
add_test(NAME campaign_tests
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/campaign --sim ${campaign_sim}
                 --board board/qdrone-pair.toml,board/qdrone-pair-tuned.toml
                 --scenario board/scenarios/paper-x.toml,board/scenarios/paper-y.toml,board/scenarios/hover-long.toml
                 --seeds 9001-9030 --out ${CMAKE_CURRENT_BINARY_DIR}/campaign
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Every core: alone.
set_tests_properties(campaign_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
# Issue 10's doubled errors on hover-long and paper-y, where both pair boards
# meet the target (0 of 200 each, README "Current figures"): seeds 9001-9030
# (120 flights, about a minute and a half on 2 cores); fails on any crash. It
# guards Table 2's per-axis accelerometer match (cause 9: hover-long 22 of
# 200 crashed without it) and its level take-off (cause 10: paper-y 9 of 200
# without it, and 3 of these 30 seeds).
add_test(NAME campaign_doubled_tests
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/campaign --sim ${campaign_sim}
                 --board board/qdrone-pair.toml,board/qdrone-pair-tuned.toml
                 --scenario board/scenarios/hover-long.toml,board/scenarios/paper-y.toml
                 --seeds 9001-9030
                 --set sim.mass_error=0.04 --set sim.com_error=0.006
                 --set sim.mounting_error=0.01 --set sim.gyro_bias=0.0035
                 --out ${CMAKE_CURRENT_BINARY_DIR}/campaign-doubled
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(campaign_doubled_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
# The fault-injection flight suite (issue 15, tests/faults/faults.py): every
# scenario of tests/faults with its pass criterion in its header. The lockstep
# entries fly 20 seeds each on the release rigidlift-sim (the one
# campaign_tests flies), 2 at once: alone. The live entries (real processes
# in real time, this build's, as live_tests) fly 3 times each, one at a time;
# the spoofed ground station's is skipped with a message without CAP_NET_RAW.
if(RIGIDLIFT_CAMPAIGN_SIM)
  get_filename_component(faults_sim_dir ${RIGIDLIFT_CAMPAIGN_SIM} DIRECTORY)
elseif(RIGIDLIFT_SANITIZE)
  set(faults_sim_dir ${PROJECT_SOURCE_DIR}/build/release/bin)
else()
  set(faults_sim_dir $<TARGET_FILE_DIR:rigidlift-sim>)
endif()
add_test(NAME fault_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/faults/faults.py --lockstep
                 --bin ${faults_sim_dir} --out ${CMAKE_CURRENT_BINARY_DIR}/faults)
set_tests_properties(fault_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 900)
add_test(NAME fault_live_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/faults/faults.py --live
                 --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} --out ${CMAKE_CURRENT_BINARY_DIR}/faults-live)
set_tests_properties(fault_live_tests PROPERTIES RUN_SERIAL TRUE TIMEOUT 900)
# The spoofed ground station's injector itself: CRC-32C, and a raw datagram a
# socket connected to the ground station takes for the ground station's.
add_test(NAME fault_injector_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/faults/test_spoof.py)
# The suite's own checks on logs built row by row (tests/faults/test_fault_checks.py).
add_test(NAME fault_check_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/faults/test_fault_checks.py)
# The board's packages (issue 14): scripts/test builds the aero ones with
# scripts/package before ctest; RIGIDLIFT_PACKAGE_DIR names other ones.
set(RIGIDLIFT_PACKAGE_DIR "${PROJECT_SOURCE_DIR}/build/aero" CACHE PATH
    "the directory holding the rigidlift and rigidlift-tests .debs package_tests and flash_tests check")
# lintian, dpkg --root into a temporary root, systemd-analyze verify, the
# pre-start check (tests/package/test_package.py).
add_test(NAME package_tests COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/package/test_package.py
                                    --deb-dir ${RIGIDLIFT_PACKAGE_DIR})
set_tests_properties(package_tests PROPERTIES TIMEOUT 600)
# scripts/flash against a real OpenSSH server the test starts on a loopback
# port, installing into temporary roots (tests/flash/test_flash.py; systemctl
# is stood in, and the packages of all but one test). A minute or two.
add_test(NAME flash_tests COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/flash/test_flash.py
                                  --deb-dir ${RIGIDLIFT_PACKAGE_DIR})
set_tests_properties(flash_tests PROPERTIES TIMEOUT 300)
# scripts/campaign --sshloginfile: a campaign split between this machine and
# the same kind of loopback sshd gives the local campaign.csv (8 flights of the
# release rigidlift-sim, about 15 s).
add_test(NAME campaign_ssh_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/flash/test_campaign_ssh.py --sim ${campaign_sim})
set_tests_properties(campaign_ssh_tests PROPERTIES TIMEOUT 300)
# A paper-y flight's CAN bus log (candump -l) read back by python-can: RawCommand
# at 1 kHz whose commands give back log.csv's thrusts (tests/sil/test_can_log.py).
add_test(NAME can_log_tests
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sil/test_can_log.py --sim ${campaign_sim})
