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
# The libFuzzer targets of every parser (the `fuzz` preset, clang only;
# tests/fuzz, docs/fuzzing.md). Every library is built with the fuzzer's
# coverage instrumentation and ASan + UBSan; the targets link libFuzzer.
option(RIGIDLIFT_FUZZ "Build the libFuzzer targets (tests/fuzz), clang only" OFF)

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

if(RIGIDLIFT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RIGIDLIFT_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
  endif()
  # -O1 -g with the assertions on (not RelWithDebInfo's -O3 -DNDEBUG): an
  # assertion that fails on some input is a finding.
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # toml++ header-only, so that the TOML parser is compiled here with the
  # fuzzer's instrumentation (Debian's libtomlplusplus.so is not): the same
  # target name the loader links, defined before the package's config (which
  # then defines nothing) would import the shared library.
  add_library(tomlplusplus::tomlplusplus INTERFACE IMPORTED)
  target_compile_definitions(tomlplusplus::tomlplusplus INTERFACE TOML_HEADER_ONLY=1)
else()
  find_package(tomlplusplus REQUIRED)
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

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

if(RIGIDLIFT_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(RIGIDLIFT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()

# The board's Debian packages (scripts/package --target aero|aarch64): `rigidlift`
# (the binaries, the shipped team files, the systemd unit: firmware/service) and
# `rigidlift-tests` (the on-target unit tests and their data: tests/). The
# per-vehicle files under /etc/rigidlift are in neither (scripts/flash writes them).
# scripts/package builds what the packages hold, then runs cpack: installing
# must not build `all` first (the simulator, the benchmarks, the SIL tests).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rigidlift)
set(CPACK_PACKAGE_VENDOR "the rigidlift developers")
set(CPACK_PACKAGE_CONTACT "rigidlift developers <dev@rigidlift.org>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL firmware tests)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://github.com/rigidlift/rigidlift")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
# The target's Debian architecture, not the build machine's (dpkg's default):
# the aarch64 preset cross-builds on x86-64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
# Written out rather than dpkg-shlibdeps, which cannot read a cross build's
# libraries: the shared libraries rigidlift-fw and the tests link (ldd), at
# Debian 12's versions, and what the unit and its pre-start check run.
set(rigidlift_runtime_depends
    "libc6 (>= 2.36), libgcc-s1 (>= 3.0), libstdc++6 (>= 12), libtomlplusplus3 (>= 3.3.0), libsodium23 (>= 1.0.18)")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME rigidlift)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_DEPENDS "${rigidlift_runtime_depends}, libsystemd0, systemd, iproute2")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_CONTROL_EXTRA
    "${PROJECT_SOURCE_DIR}/firmware/service/postinst;${PROJECT_SOURCE_DIR}/firmware/service/prerm;${PROJECT_SOURCE_DIR}/firmware/service/postrm;${PROJECT_SOURCE_DIR}/firmware/service/conffiles")
string(CONCAT CPACK_COMPONENT_FIRMWARE_DESCRIPTION
       "flight firmware for quadrotors rigidly joined to one payload\n"
       "rigidlift flies several quadrotors fixed to one payload as a single vehicle\n"
       "(Chen, Shan, Liu 2022): an ESO position loop, a geometric attitude loop with\n"
       "a disturbance observer and a weighted control allocation, run by a leader\n"
       "that commands its followers over Wi-Fi. This package holds the firmware,\n"
       "its systemd service and the shipped team files.")
set(CPACK_DEBIAN_TESTS_PACKAGE_NAME rigidlift-tests)
set(CPACK_DEBIAN_TESTS_PACKAGE_DEPENDS "${rigidlift_runtime_depends}, rigidlift (= ${PROJECT_VERSION})")
string(CONCAT CPACK_COMPONENT_TESTS_DESCRIPTION
       "on-target unit tests of the rigidlift flight firmware\n"
       "The unit tests of rigidlift's control, HAL, drivers, console, tuning and\n"
       "firmware modules, built for this board, with the data they read, and\n"
       "/usr/libexec/rigidlift-tests/run-tests to run them all.")
include(CPack)
