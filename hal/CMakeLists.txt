# hal/: device interfaces (clock, IMU, motors, datagram links) and their
# backends: linux/ for the board, host/ for software-in-the-loop. The
# interfaces depend on control/ types only, never on firmware/.
add_library(rigidlift_hal INTERFACE)
target_include_directories(rigidlift_hal INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal INTERFACE rigidlift_base rigidlift_control)

# host/: the software-in-the-loop backend (world, device models, the live SIL's
# world wire and client). rigidlift-fw links it for `--hal host`; being a static
# library, only the world client and its wire end up in that binary.
file(GLOB rigidlift_hal_host_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/host/*.cpp)
add_library(rigidlift_hal_host STATIC ${rigidlift_hal_host_sources})
target_include_directories(rigidlift_hal_host PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal_host PUBLIC rigidlift_hal)

# The board backend: CLOCK_MONOTONIC, UDP links, the real-time thread. Never
# includes hal/host (the board build carries no simulator).
add_library(rigidlift_hal_linux STATIC linux/udp_link.cpp linux/realtime.cpp)
target_include_directories(rigidlift_hal_linux PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal_linux PUBLIC rigidlift_hal)
