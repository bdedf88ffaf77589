# drivers/: devices spoken to through HAL transports (BMI160 over SPI, DroneCAN
# ESCs over CAN, the link codec). Never includes hal/host: a driver cannot tell
# a model from a chip.
add_library(rigidlift_drivers STATIC
  dronecan/crc16.cpp
)
target_include_directories(rigidlift_drivers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_drivers PUBLIC rigidlift_hal)
