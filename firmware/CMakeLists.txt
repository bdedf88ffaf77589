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
)
target_link_libraries(rigidlift_sil PUBLIC rigidlift_firmware rigidlift_hal_host)

add_executable(rigidlift-sim apps/sim_main.cpp)
target_link_libraries(rigidlift-sim PRIVATE rigidlift_sil CLI11::CLI11)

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
