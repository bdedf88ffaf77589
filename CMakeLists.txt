cmake_minimum_required(VERSION 3.25)
project(rigidlift VERSION 0.1.0 LANGUAGES CXX)

# rigidlift: flight firmware for n quadrotors rigidly fixed to one payload
# (Chen, Shan, Liu 2022). Module dependency arrows, which must never point the
# other way: firmware -> drivers -> hal -> control -> base, and control -> Eigen
# only (docs/architecture.md; tests/layering.sh checks them).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# RelWithDebInfo defaults to -O2; the firmware's release build is -O3 with debug info.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")

option(RIGIDLIFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIGIDLIFT_BUILD_TESTS "Build the unit tests" ON)
option(RIGIDLIFT_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ON)
# A flight board's build (the aero and aarch64 presets): rigidlift-fw carries no
# simulator code (no hal/host, no bus models, no --hal host / --world), only the
# unit tests that run on the board are built, and they find their data relative
# to their own executable (tests/test_data.hpp), never in this source tree.
option(RIGIDLIFT_BOARD_BUILD "Build for a flight board: no simulator in rigidlift-fw" OFF)

if(RIGIDLIFT_BOARD_BUILD)
  # The board's binaries carry no path of this machine: __FILE__ (in every
  # CppUTest assertion) and the debug info name files relative to the tree.
  add_compile_options(-ffile-prefix-map=${PROJECT_SOURCE_DIR}/=)
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(RIGIDLIFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # -O1, as the AddressSanitizer documentation advises: at -O0 Eigen's fixed-size
  # algebra is a call per element, and the firmware's 1 kHz tick (the bounded
  # allocator's iterations above all) overran 1 ms in the live SIL tests.
  add_compile_options(-O1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(base)
add_subdirectory(control)
add_subdirectory(hal)
add_subdirectory(drivers)
add_subdirectory(firmware)

if(RIGIDLIFT_BUILD_TESTS)
  enable_testing()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CPPUTEST REQUIRED IMPORTED_TARGET cpputest)
  add_subdirectory(tests)
endif()

if(RIGIDLIFT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()
