# ARM boards (Raspberry Pi 4/5, Jetson): aarch64 Linux, cross-built with Debian's
# crossbuild-essential-arm64 (aarch64-linux-gnu-gcc/g++ 12) and run here under
# qemu-user.
#
# No CMAKE_SYSROOT: Debian multiarch is the sysroot. The arm64 libraries the
# firmware links come from `:arm64` packages (scripts/bootstrap --target aarch64):
# their libraries in /usr/lib/aarch64-linux-gnu (CMake searches lib/<arch> with
# CMAKE_LIBRARY_ARCHITECTURE), their headers in /usr/include, shared with the host
# packages of the same version (Multi-Arch: same). The C/C++ runtime is the cross
# compiler's own, /usr/aarch64-linux-gnu.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Libraries, headers and packages: the cross runtime first, then the multiarch
# root (/): CMake looks in <root>/usr/lib/aarch64-linux-gnu, /usr/lib/cmake and
# /usr/share (Eigen, CLI11, nlohmann-json: architecture-independent headers), never
# in x86_64-linux-gnu. Programs (the build's tools) are the host's.
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config (CppUTest, libsystemd, libsodium): only the arm64 .pc files and the
# architecture-independent ones, never the host's /usr/lib/x86_64-linux-gnu/pkgconfig.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# ctest runs the test executables (and add_test commands naming a target) under
# qemu-user. The guest's runtime is the multiarch one, as on a Debian arm64
# board: /lib/ld-linux-aarch64.so.1 and libc, libstdc++ from libc6:arm64 and
# libstdc++6:arm64 (which the :arm64 -dev packages pull in), hence -L /.
# Not -L /usr/aarch64-linux-gnu: its dynamic loader (libc6-arm64-cross,
# 2.36-8cross1) then loads libc.so.6 from /lib/aarch64-linux-gnu (libc6:arm64,
# 2.36-9+deb12u*), a loader and a libc of different builds, which share private
# structures: every program's second thread then hangs at its start (seen here
# with qemu 7.2: a two-thread spin test never ends).
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /)

# -ffp-contract=off: on aarch64 GCC would contract every a*b+c into a fused
# multiply-add (one rounding instead of two), which the x86-64 builds (the Aero,
# the workstation's SIL) do not do: the flight code would compute different numbers.
# -march: ARMv8-A, the baseline of every 64-bit Pi and Jetson.
set(CMAKE_C_FLAGS_INIT "-march=armv8-a -ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "-march=armv8-a -ffp-contract=off")
