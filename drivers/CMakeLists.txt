# drivers/: devices spoken to through HAL transports: the DroneCAN transport
# (ids, transfers, CRC, receiver) and message codecs, and the DroneCAN ESC
# driver (hal::Motors over hal::CanBus), and the BMI160 IMU driver (hal::Imu
# over hal::SpiDevice). Never includes hal/host: a driver cannot tell a model from a chip.
add_library(rigidlift_drivers STATIC
  dronecan/crc16.cpp
  bmi160.cpp
  bmi160_service.cpp
  dronecan/transport.cpp
  dronecan/messages.cpp
  dronecan_escs.cpp
)
target_include_directories(rigidlift_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_drivers PUBLIC rigidlift_hal)
