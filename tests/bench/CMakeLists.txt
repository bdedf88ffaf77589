# rigidlift-bench: every benchmark of the project in one Google Benchmark
# executable; scripts/bench runs it on the release build and prints one table.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(rigidlift-bench ${sources})
target_link_libraries(rigidlift-bench PRIVATE rigidlift_sil rigidlift_sil_udp rigidlift_tuning
                      PkgConfig::SODIUM benchmark::benchmark)
target_compile_definitions(rigidlift-bench PRIVATE RIGIDLIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(rigidlift-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
