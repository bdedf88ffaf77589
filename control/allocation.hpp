// Weighted control allocation of Section 3.3 (eqs. 22-27).
//
// Configuration time (once, double precision): the Gram matrix G = A W^-1 A^T,
// its eigen-decomposition, and the constant matrix K of eq. 27. Per tick: one
// fixed-size product u = K [f; tau], no allocation, no branches on data.
#pragma once

#include "control/math.hpp"

namespace rigidlift::control {

struct AllocationParams {
    double epsilon = 1e-6;  // eq. 27: exact branch when det(G) > epsilon
    double delta = 1e-9;    // eq. 27: damping added to G otherwise
};

enum class AllocationMode { kExact, kDamped };

// Relative threshold that defines the Gram matrix's numerical rank: an
// eigenvalue counts when it is above this times the largest one.
inline constexpr double kGramRankTolerance = 1e-9;

struct Allocation {
    int vehicle_count = 0;
    AllocationMode mode = AllocationMode::kDamped;
    AllocationMatrix matrix = AllocationMatrix::Zero();  // K (4n x 6 used)
    Mat6 gram = Mat6::Zero();                            // G = A W^-1 A^T
    double gram_det = 0.0;
    int gram_rank = 0;
    Vec6 gram_eigenvalues = Vec6::Zero();   // ascending
    Mat6 gram_eigenvectors = Mat6::Zero();  // columns, orthonormal
};

// Build K for the first 4n columns of `effectiveness`, with W = diag(weights)
// (all weights > 0). K = W^-1 A^T (G)^-1 when det(G) > epsilon, else
// W^-1 A^T (G + delta I)^-1 (eq. 27). The inverse is formed from the symmetric
// eigen-decomposition G = V diag(lambda) V^T, so the damped branch is
// V diag(1 / (lambda + delta)) V^T exactly, with no ill-conditioned solve.
Allocation computeAllocation(const EffectivenessMatrix& effectiveness, const InputVector& weights,
                             int vehicle_count, const AllocationParams& params);

// Per-tick allocation: u = K [f; tau] (eq. 24/27). Fixed 4x6 blocks per
// vehicle; entries of u past 4n are set to zero.
inline void allocate(const Allocation& allocation, const Wrench& wrench, InputVector& u) noexcept {
    u.setZero();
    for (int i = 0; i < allocation.vehicle_count; ++i) {
        u.segment<kInputsPerVehicle>(kInputsPerVehicle * i).noalias() =
            allocation.matrix.block<kInputsPerVehicle, 6>(kInputsPerVehicle * i, 0) * wrench;
    }
}

// The part of `wrench` that no input can produce: its projection onto the
// Gram matrix's numerical null space (eigenvalues at or below the rank
// tolerance). Zero for a reachable wrench.
Wrench unreachablePart(const Allocation& allocation, const Wrench& wrench);

// The body axes (0 = x, 1 = y, 2 = z) along which a pure force with zero torque
// is reachable: the paper's "thrust contributes to y" case (Section 4).
// Returns a bit mask, bit k set when axis k is reachable.
unsigned directForceAxes(const Allocation& allocation);

}  // namespace rigidlift::control
