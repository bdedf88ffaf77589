#include "control/allocation.hpp"

#include <Eigen/Eigenvalues>

namespace rigidlift::control {

Allocation computeAllocation(const EffectivenessMatrix& effectiveness, const InputVector& weights,
                             int vehicle_count, const AllocationParams& params) {
    Allocation out;
    out.vehicle_count = vehicle_count;
    const int m = kInputsPerVehicle * vehicle_count;

    // W^-1 A^T, one column of A^T scaled per input (W is diagonal, eq. 22).
    AllocationMatrix winv_at = AllocationMatrix::Zero();
    for (int j = 0; j < m; ++j) winv_at.row(j) = effectiveness.col(j).transpose() / weights(j);

    // G = A W^-1 A^T = sum_i A_i w_i^-1 A_i^T (Section 3.3, after eq. 24).
    out.gram.noalias() = effectiveness * winv_at;
    out.gram = 0.5 * (out.gram + out.gram.transpose()).eval();

    Eigen::SelfAdjointEigenSolver<Mat6> eig(out.gram);
    // G is positive semi-definite; round-off can leave tiny negative eigenvalues.
    out.gram_eigenvalues = eig.eigenvalues().cwiseMax(0.0);
    out.gram_eigenvectors = eig.eigenvectors();
    out.gram_det = out.gram_eigenvalues.prod();
    const double largest = out.gram_eigenvalues.maxCoeff();
    out.gram_rank = 0;
    for (int k = 0; k < 6; ++k) {
        if (out.gram_eigenvalues(k) > kGramRankTolerance * largest) ++out.gram_rank;
    }

    // eq. 27: the exact branch inverts G, the damped one G + delta I.
    out.mode = out.gram_det > params.epsilon ? AllocationMode::kExact : AllocationMode::kDamped;
    const double damping = out.mode == AllocationMode::kExact ? 0.0 : params.delta;
    Vec6 inverse_eigenvalues;
    for (int k = 0; k < 6; ++k) inverse_eigenvalues(k) = 1.0 / (out.gram_eigenvalues(k) + damping);
    const Mat6 gram_inverse = out.gram_eigenvectors * inverse_eigenvalues.asDiagonal() *
                              out.gram_eigenvectors.transpose();
    out.matrix.noalias() = winv_at * gram_inverse;
    return out;
}

Wrench unreachablePart(const Allocation& allocation, const Wrench& wrench) {
    const double largest = allocation.gram_eigenvalues.maxCoeff();
    Wrench part = Wrench::Zero();
    for (int k = 0; k < 6; ++k) {
        if (allocation.gram_eigenvalues(k) <= kGramRankTolerance * largest) {
            const Vec6 v = allocation.gram_eigenvectors.col(k);
            part += v * v.dot(wrench);
        }
    }
    return part;
}

unsigned directForceAxes(const Allocation& allocation) {
    unsigned mask = 0;
    for (int axis = 0; axis < 3; ++axis) {
        Wrench force = Wrench::Zero();
        force(axis) = 1.0;
        // A unit force is reachable when its null-space part is negligible;
        // 1e-6 sits far above round-off (1e-15) and far below any physical tilt.
        if (unreachablePart(allocation, force).norm() < 1e-6) mask |= 1u << axis;
    }
    return mask;
}

}  // namespace rigidlift::control
