# control/: pure math. No I/O, clocks, threads, heap or exceptions; depends on
# Eigen and the standard library only (tests/layering checks the includes).
file(GLOB RIGIDLIFT_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(rigidlift_control STATIC ${RIGIDLIFT_CONTROL_SOURCES})
target_include_directories(rigidlift_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rigidlift_control PUBLIC Eigen3::Eigen)
# The hot path never throws; Eigen must not allocate behind our back either.
target_compile_definitions(rigidlift_control PUBLIC EIGEN_NO_AUTOMATIC_RESIZING)
