# One CppUTest executable per top-level module, each registered with ctest.
# Test sources are globbed per module folder so that adding a test file needs
# no CMake edit.
function(rigidlift_add_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} PkgConfig::CPPUTEST)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             RIGIDLIFT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  add_test(NAME ${name} COMMAND ${name} -c)
endfunction()

rigidlift_add_test_suite(control_tests control rigidlift_control)
rigidlift_add_test_suite(firmware_tests firmware rigidlift_firmware rigidlift_gcs)
rigidlift_add_test_suite(hal_tests hal rigidlift_hal rigidlift_hal_host rigidlift_hal_linux)
rigidlift_add_test_suite(drivers_tests drivers rigidlift_drivers)
# Scenario tests: whole flights of the real firmware in the lockstep simulator.
rigidlift_add_test_suite(sil_tests sil rigidlift_sil)
add_dependencies(sil_tests rigidlift-sim)

# No heap after initialisation, over a whole simulated flight. Not linked with
# CppUTest: its leak detector replaces the global operator new.
add_executable(noheap_tests ${CMAKE_CURRENT_SOURCE_DIR}/noheap/noheap_main.cpp)
target_link_libraries(noheap_tests PRIVATE rigidlift_sil)
target_compile_definitions(noheap_tests PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME noheap_tests COMMAND noheap_tests)
# The firmware tests run rigidlift-inspect as a real process.
add_dependencies(firmware_tests rigidlift-inspect rigidlift-gcs)

# Architecture: the include arrows of docs/architecture (control -> nothing of ours, ...).
add_test(NAME layering COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering.sh ${PROJECT_SOURCE_DIR})
