# firmware/: one vehicle's application: configuration, roles, modes, protocol,
# rate groups. apps/ holds the composition roots (the only mains).
add_library(rigidlift_firmware STATIC
  config_error.cpp
  toml_fields.cpp
  board_config.cpp
  network_config.cpp
  mocap_config.cpp
  parameters.cpp
  team_report.cpp
  modes.cpp
  crc32c.cpp
  link_protocol.cpp
  link_receiver.cpp
  control_setup.cpp
  leader.cpp
  follower.cpp
  vehicle.cpp
  ground_station.cpp
  csv_writer.cpp
  flight_record.cpp
)
target_include_directories(rigidlift_firmware PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_firmware PUBLIC rigidlift_control rigidlift_hal tomlplusplus::tomlplusplus
                      nlohmann_json::nlohmann_json)

add_executable(rigidlift-inspect apps/inspect_main.cpp)
target_link_libraries(rigidlift-inspect PRIVATE rigidlift_firmware CLI11::CLI11)

# Software-in-the-loop: the lockstep simulator around the firmware and the host
# world. The board build links rigidlift_firmware only and carries no simulator.
add_library(rigidlift_sil STATIC
  sil/scenario.cpp
  sil/sim_overrides.cpp
  sil/scenario_operator.cpp
  sil/lockstep_sim.cpp
  sil/summary_file.cpp
  sil/flight_score.cpp
  sil/sim_world.cpp
)
target_link_libraries(rigidlift_sil PUBLIC rigidlift_firmware rigidlift_hal_host)

# The live SIL's world server (real UDP, real time) and the merge of its logs.
add_library(rigidlift_sil_live STATIC
  sil/world_server.cpp
  sil/log_merge.cpp
)
target_link_libraries(rigidlift_sil_live PUBLIC rigidlift_sil rigidlift_hal_linux)

add_executable(rigidlift-sim apps/sim_main.cpp)
target_link_libraries(rigidlift-sim PRIVATE rigidlift_sil_live CLI11::CLI11)

# The board runtime: the real-time thread, the log thread, signals. Its
# devices are the board's (hal/linux) or a served world (hal/host world client).
add_library(rigidlift_runtime STATIC runtime/flight_runtime.cpp)
target_link_libraries(rigidlift_runtime PUBLIC rigidlift_firmware rigidlift_hal_linux)

add_executable(rigidlift-fw apps/fw_main.cpp)
target_link_libraries(rigidlift-fw PRIVATE rigidlift_runtime rigidlift_hal_host CLI11::CLI11)

# The same team with its links on real UDP sockets over loopback (hal/linux):
# what the timing benchmarks run (tests/bench, rigidlift-rtbench).
add_library(rigidlift_sil_udp STATIC sil/udp_team.cpp)
target_link_libraries(rigidlift_sil_udp PUBLIC rigidlift_sil rigidlift_hal_linux)

# The 1 kHz real-time loop benchmark: the leader's tick (or the bare timer) on
# SCHED_FIFO for S seconds, wake-up lateness and per-tick CPU time.
add_executable(rigidlift-rtbench apps/rtbench_main.cpp)
target_link_libraries(rigidlift-rtbench PRIVATE rigidlift_sil_udp CLI11::CLI11)

# The ground station (rigidlift-gcs): the workstation side. It links the
# simulator library for the scenario files and their operator, and the world
# wire for the live SIL's motion capture.
find_package(Threads REQUIRED)
add_library(rigidlift_gcs STATIC
  gcs/gcs_options.cpp
  gcs/goto_planner.cpp
  gcs/mocap_mapping.cpp
  gcs/operator_line.cpp
  gcs/status_line.cpp
  gcs/world_mocap.cpp
)
target_link_libraries(rigidlift_gcs PUBLIC rigidlift_sil rigidlift_hal_linux CLI11::CLI11)

add_executable(rigidlift-gcs apps/gcs_main.cpp)
target_link_libraries(rigidlift-gcs PRIVATE rigidlift_gcs Threads::Threads)
