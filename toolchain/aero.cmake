# Intel Aero compute board: Atom x7-Z8750 ("Cherry Trail", Airmont cores), x86-64 Linux.
# A native build (the workstation is x86-64 too): only the code generation changes.
#
# -march=silvermont: Airmont is the 14 nm shrink of the 22 nm Silvermont core with
# the same instruction set (SSE4.2, POPCNT, MOVBE, AES-NI, PCLMUL, RDRAND; no AVX, no
# FMA). GCC 12 has no `airmont` target, and -march=goldmont would be wrong: Goldmont
# (Apollo Lake, 2016) adds SHA, RDSEED, XSAVEC/XSAVES and CLFLUSHOPT, which the Z8750
# lacks, so a goldmont binary may die of SIGILL on the Aero. -march=native would
# take this workstation's AVX2/FMA and fail the same way.
# -mtune=silvermont: the scheduling model of the same in-order-ish 2-wide core
# (GCC's `intel` tune models the big cores).
#
# -ffp-contract=off: GCC contracts a*b+c into one fused multiply-add (one rounding
# instead of two) wherever the target has FMA, which aarch64 always has and x86-64
# has from Haswell on. The flight code must compute the same numbers on the Aero,
# on aarch64 boards and on the workstation's SIL, so no contraction anywhere.
# No CMAKE_SYSTEM_NAME: setting it would make CMake treat this native build as
# a cross build (CMAKE_CROSSCOMPILING), and its tests run natively here.
set(CMAKE_C_COMPILER gcc)
set(CMAKE_CXX_COMPILER g++)
set(CMAKE_C_FLAGS_INIT "-march=silvermont -mtune=silvermont -ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "-march=silvermont -mtune=silvermont -ffp-contract=off")
