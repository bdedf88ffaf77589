# drivers/: devices spoken to through HAL transports. Today it holds only the
# DroneCAN transfer CRC; the BMI160 (SPI) and DroneCAN ESC (CAN) drivers are
# issue 12. Never includes hal/host: a driver cannot tell a model from a chip.
add_library(rigidlift_drivers STATIC
  dronecan/crc16.cpp
  dronecan/transport.cpp
  dronecan/messages.cpp
  dronecan_escs.cpp
)
target_include_directories(rigidlift_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_drivers PUBLIC rigidlift_hal)
