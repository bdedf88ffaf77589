# hal/: device interfaces (clock, IMU, motors, datagram links) and their
# backends: linux/ for the board, host/ for software-in-the-loop. The
# interfaces depend on control/ types only, never on firmware/.
add_library(rigidlift_hal STATIC device_faults.cpp)
target_include_directories(rigidlift_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal PUBLIC rigidlift_base rigidlift_control)

# host/: the software-in-the-loop backend (world, device models, the live SIL's
# world wire and client). rigidlift-fw links it for `--hal host`; being a static
# library, only the world client and its wire end up in that binary.
file(GLOB rigidlift_hal_host_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/*.cpp)
list(REMOVE_ITEM rigidlift_hal_host_sources ${CMAKE_CURRENT_SOURCE_DIR}/host/world_wire.cpp)
add_library(rigidlift_hal_host STATIC ${rigidlift_hal_host_sources})
target_include_directories(rigidlift_hal_host PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal_host PUBLIC rigidlift_hal rigidlift_world_wire)

# The live SIL's world wire alone (datagram formats, no world): what
# rigidlift-gcs needs to read the served world's motion capture, without the
# simulator the rest of host/ is.
add_library(rigidlift_world_wire STATIC host/world_wire.cpp)
target_include_directories(rigidlift_world_wire PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_world_wire PUBLIC rigidlift_hal)

# The board backend: CLOCK_MONOTONIC, UDP links, SocketCAN, the real-time thread, the
# serial console's device or pseudo-terminal. Never includes hal/host (the board build
# carries no simulator).
add_library(rigidlift_hal_linux STATIC linux/udp_link.cpp linux/udp_team_socket.cpp linux/realtime.cpp linux/spidev.cpp
                                      linux/socketcan.cpp linux/serial_console.cpp)
target_include_directories(rigidlift_hal_linux PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal_linux PUBLIC rigidlift_hal)
