# firmware/: one vehicle's application: configuration, roles, modes, protocol,
# rate groups. apps/ holds the composition roots (the only mains).
# The flight core: the roles and their parts, modes, the link protocol. It
# knows no file format (tests/layering.sh checks its includes): the loader
# below builds its plain parameter structs at boot.
add_library(rigidlift_firmware STATIC
  modes.cpp
  crc32c.cpp
  link_auth.cpp
  link_protocol.cpp
  link_receiver.cpp
  flight_supervisor.cpp
  leader_estimation.cpp
  standby_lane.cpp
  leader.cpp
  leader_reports.cpp
  follower_machine.cpp
  follower.cpp
  vehicle.cpp
  shutdown.cpp
)
target_include_directories(rigidlift_firmware PUBLIC ${PROJECT_SOURCE_DIR})
# libsodium: the link's MAC (link_auth.cpp), BLAKE2b, which computes only.
target_link_libraries(rigidlift_firmware PUBLIC rigidlift_base rigidlift_control rigidlift_hal)
target_link_libraries(rigidlift_firmware PRIVATE PkgConfig::SODIUM)

# config/: the team-file loader (toml++), the parameter table and the role
# parameters built from it. Linked by the composition roots, never by the core.
add_library(rigidlift_config STATIC
  config/config_error.cpp
  config/toml_fields.cpp
  config/toml_guard.cpp
  config/board_config.cpp
  config/network_config.cpp
  config/mocap_config.cpp
  config/reference_config.cpp
  config/device_config.cpp
  config/parameters.cpp
  config/param_checks.cpp
  config/param_overlay.cpp
  config/team_report.cpp
  config/hover_check.cpp
  config/role_params.cpp
  config/service_env.cpp
  config/team_key.cpp
)
# libsodium: the team key file's randomness and fingerprint (config/team_key).
# libsodium (PkgConfig::SODIUM, found in the top-level CMakeLists.txt):
# scripts/bootstrap lists libsodium-dev (and libsodium-dev:arm64 for the
# aarch64 build, whose pkg-config path toolchain/aarch64.cmake sets).
target_link_libraries(rigidlift_config PUBLIC rigidlift_firmware rigidlift_drivers tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json PRIVATE PkgConfig::SODIUM)

# tuning/: the run-time parameter store and the console's commands (issue 13),
# off the real-time thread. Linked by the composition roots.
add_library(rigidlift_tuning STATIC tuning/param_store.cpp tuning/console_commands.cpp
            tuning/status_report.cpp tuning/change_log.cpp)
target_link_libraries(rigidlift_tuning PUBLIC rigidlift_config)

# record/: the flight logs' rows and their CSV files.
add_library(rigidlift_record STATIC record/csv_writer.cpp record/flight_record.cpp)
target_link_libraries(rigidlift_record PUBLIC rigidlift_config)

# ground/: the ground station's side of the link (the SIL's and rigidlift-gcs's).
add_library(rigidlift_ground STATIC ground/ground_station.cpp)
target_link_libraries(rigidlift_ground PUBLIC rigidlift_config)

# scenario/: a scenario file as the operator reads it (pose, setpoints, events,
# disturbances) and the operator that plays its commands: shared by the
# lockstep simulator and rigidlift-gcs, and carrying no simulator code (the
# world's [sim] parameters are sil/'s).
add_library(rigidlift_scenario STATIC scenario/scenario.cpp scenario/scenario_operator.cpp)
target_link_libraries(rigidlift_scenario PUBLIC rigidlift_config)

add_executable(rigidlift-inspect apps/inspect_main.cpp)
target_link_libraries(rigidlift-inspect PRIVATE rigidlift_config CLI11::CLI11)

# rigidlift-keygen PATH: a new team key file (config/team_key).
add_executable(rigidlift-keygen apps/keygen_main.cpp)
target_link_libraries(rigidlift-keygen PRIVATE rigidlift_config CLI11::CLI11)

# A vehicle's real drivers over their bus models (sil/bus_devices): what every
# SIL mode flies, the lockstep simulator and `rigidlift-fw --hal host` alike.
add_library(rigidlift_bus_devices STATIC sil/bus_devices.cpp)
target_link_libraries(rigidlift_bus_devices PUBLIC rigidlift_config rigidlift_drivers
                      rigidlift_hal_host)

# Software-in-the-loop: the lockstep simulator around the firmware and the host
# world. The board build links rigidlift_firmware only and carries no simulator.
add_library(rigidlift_sil STATIC
  sil/scenario.cpp
  sil/sim_overrides.cpp
  sil/lockstep_sim.cpp
  sil/summary_file.cpp
  sil/flight_score.cpp
  sil/sim_world.cpp
  sil/sim_console.cpp
  sil/sim_credentials.cpp
)
target_link_libraries(rigidlift_sil PUBLIC rigidlift_record rigidlift_ground rigidlift_scenario
                      rigidlift_bus_devices rigidlift_tuning PRIVATE PkgConfig::SODIUM)

# The live SIL's world server (real UDP, real time) and the merge of its logs.
add_library(rigidlift_sil_live STATIC
  sil/world_server.cpp
  sil/log_merge.cpp
)
target_link_libraries(rigidlift_sil_live PUBLIC rigidlift_sil rigidlift_hal_linux)

add_executable(rigidlift-sim apps/sim_main.cpp)
target_link_libraries(rigidlift-sim PRIVATE rigidlift_sil_live CLI11::CLI11)

# The board runtime: the real-time thread, the log thread, signals. Its
# devices are the board's (runtime/board_devices: the drivers over hal/linux)
# or bus models fed by a served world (sil/bus_devices).
# libsystemd (sd_notify: READY=1, WATCHDOG=1 for rigidlift.service) is the
# runtime's alone: never control/ or the flight core. scripts/bootstrap must
# list libsystemd-dev (and libsystemd-dev:arm64 for the aarch64 sysroot).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_library(rigidlift_runtime STATIC runtime/flight_runtime.cpp runtime/board_devices.cpp
            runtime/role_logs.cpp runtime/runtime_console.cpp runtime/service_notify.cpp
            runtime/status_file.cpp)
target_link_libraries(rigidlift_runtime PUBLIC rigidlift_record rigidlift_config rigidlift_drivers
                      rigidlift_hal_linux rigidlift_tuning rigidlift_console
                      PRIVATE PkgConfig::SYSTEMD)

# fw_main is compiled once: rigidlift-fw and the allocation-trap build
# (tests/noheap) link the same object. A board build's has no `--hal host` and
# links neither the bus models nor hal/host (tests/fw_has_no_simulator.sh).
if(RIGIDLIFT_BOARD_BUILD)
  set(rigidlift_fw_sil "")
else()
  set(rigidlift_fw_sil rigidlift_bus_devices)
endif()
add_library(rigidlift_fw_main OBJECT apps/fw_main.cpp)
target_link_libraries(rigidlift_fw_main PUBLIC rigidlift_runtime ${rigidlift_fw_sil} CLI11::CLI11)
target_compile_definitions(rigidlift_fw_main
                           PRIVATE RIGIDLIFT_WITH_SIL_HAL=$<IF:$<BOOL:${RIGIDLIFT_BOARD_BUILD}>,0,1>)
add_executable(rigidlift-fw $<TARGET_OBJECTS:rigidlift_fw_main>)
target_link_libraries(rigidlift-fw PRIVATE rigidlift_runtime ${rigidlift_fw_sil} CLI11::CLI11)

# The same team with its links on real UDP sockets over loopback (hal/linux):
# what the timing benchmarks run (tests/bench, rigidlift-rtbench).
add_library(rigidlift_sil_udp STATIC sil/udp_team.cpp sil/udp_flood.cpp)
target_link_libraries(rigidlift_sil_udp PUBLIC rigidlift_sil rigidlift_hal_linux)

# The 1 kHz real-time loop benchmark: the leader's tick (or the bare timer) on
# SCHED_FIFO for S seconds, wake-up lateness and per-tick CPU time.
# Not built for a board: it flies the SIL's UDP team.
if(RIGIDLIFT_BOARD_BUILD)
  set(rigidlift_rtbench_exclude EXCLUDE_FROM_ALL)
endif()
add_executable(rigidlift-rtbench ${rigidlift_rtbench_exclude} apps/rtbench_main.cpp)
target_link_libraries(rigidlift-rtbench PRIVATE rigidlift_sil_udp CLI11::CLI11)

# The ground station (rigidlift-gcs): the workstation side. It links the
# scenario files and their operator (scenario/) and the world wire for the live
# SIL's motion capture, but no simulator: neither rigidlift_sil nor
# rigidlift_hal_host (the gcs_links_no_simulator test checks the binary).
find_package(Threads REQUIRED)
add_library(rigidlift_gcs STATIC
  gcs/gcs_options.cpp
  gcs/goto_planner.cpp
  gcs/mocap_mapping.cpp
  gcs/operator_line.cpp
  gcs/status_line.cpp
  gcs/world_mocap.cpp
)
target_link_libraries(rigidlift_gcs PUBLIC rigidlift_ground rigidlift_scenario rigidlift_world_wire
                      rigidlift_hal_linux CLI11::CLI11)

add_executable(rigidlift-gcs apps/gcs_main.cpp)
target_link_libraries(rigidlift-gcs PRIVATE rigidlift_gcs Threads::Threads)

# The mains only parse options and compose objects (the code they run is in
# the libraries above, built as everything else). Under the sanitizers they
# build at -O0: CLI11's templates cost about 35 % less to emit there.
if(RIGIDLIFT_SANITIZE)
  set_source_files_properties(apps/fw_main.cpp apps/sim_main.cpp apps/inspect_main.cpp
                              apps/gcs_main.cpp apps/rtbench_main.cpp gcs/gcs_options.cpp
                              PROPERTIES COMPILE_OPTIONS "-O0")
endif()

# console/: the serial console's transport (issue 13): the line editor (pure),
# the bounded output buffer and the console server's thread. It works on a
# descriptor the composition root opens (hal/linux/serial_console), so it links
# no HAL backend; the flight core never includes it (tests/layering.sh).
add_library(rigidlift_console STATIC console/line_editor.cpp console/output_buffer.cpp
                                     console/console_server.cpp)
target_include_directories(rigidlift_console PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_console PUBLIC Threads::Threads)

# service/: the board's systemd unit and what the Debian package installs
# around the binaries (scripts/package).
add_subdirectory(service)
