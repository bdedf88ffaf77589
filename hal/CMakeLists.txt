# hal/: device interfaces (clock, IMU, motors, datagram links, serial) and their
# backends: linux/ for the board, host/ for software-in-the-loop. The
# interfaces depend on control/ types only, never on firmware/.
add_library(rigidlift_hal INTERFACE)
target_include_directories(rigidlift_hal INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_hal INTERFACE rigidlift_control)
