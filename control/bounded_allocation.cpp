#include "control/bounded_allocation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace rigidlift::control {

namespace {

// A rotor within this of a bound counts as inside it (round-off of M^-1 K v).
constexpr double kBoundTolerance = 1e-9;  // N

}  // namespace

BoundedAllocator::BoundedAllocator(const EffectivenessMatrix& effectiveness,
                                   const InputVector& weights, const Allocation& paper,
                                   const Mat4& rotor_effectiveness,
                                   const BoundedAllocationParams& params)
    : params_(params), n_(paper.vehicle_count), m_(rotor_effectiveness), paper_(paper) {
    Eigen::FullPivLU<Mat4> lu(m_);
    valid_ = n_ >= 1 && n_ <= kMaxVehicles && lu.rank() == kRotorsPerVehicle &&
             std::isfinite(params.min_rotor_thrust) && std::isfinite(params.max_rotor_thrust) &&
             params.min_rotor_thrust >= 0.0 && params.max_rotor_thrust > params.min_rotor_thrust &&
             params.max_iterations >= 1;
    for (int k = 0; valid_ && k < kInputsPerVehicle * n_; ++k) valid_ = weights(k) > 0.0;
    if (!valid_) return;
    const Mat4 m_inverse = lu.inverse();
    for (int i = 0; i < n_; ++i) {
        const int c = kInputsPerVehicle * i;
        const Vec4 w = weights.segment<4>(c);
        // eq. 22 in rotor space: u_i^T W_i u_i = T_i^T (M^T W_i M) T_i.
        q_[i] = m_.transpose() * w.asDiagonal() * m_;
        b_.block<6, 4>(0, c) = effectiveness.block<6, 4>(0, c) * m_;
        fast_.block<4, 6>(c, 0) = m_inverse * paper.matrix.block<4, 6>(c, 0);
        const Eigen::Matrix<double, 6, 4> bi = b_.block<6, 4>(0, c);
        for (int mask = 0; mask < kRotorSubsets; ++mask) {
            Subset& s = subsets_[i][mask];
            int free[kRotorsPerVehicle];
            int k = 0;
            for (int r = 0; r < kRotorsPerVehicle; ++r)
                if (mask & (1 << r)) free[k++] = r;
            if (k == 0) continue;
            // Invert the principal sub-block Q_FF (SPD) and embed it.
            Eigen::Matrix4d sub = Eigen::Matrix4d::Identity();
            for (int a = 0; a < k; ++a)
                for (int b = 0; b < k; ++b) sub(a, b) = q_[i](free[a], free[b]);
            const Eigen::Matrix4d sub_inverse = sub.inverse();
            for (int a = 0; a < k; ++a)
                for (int b = 0; b < k; ++b) s.q_inverse(free[a], free[b]) = sub_inverse(a, b);
            s.e = s.q_inverse * bi.transpose();
            s.g = bi * s.e;
            s.g = (0.5 * (s.g + s.g.transpose())).eval();
        }
    }
    // Lambda: the priority as damping, scaled to G so it means the same for any team.
    const double scale = std::max(paper.gram_eigenvalues.maxCoeff(), 1e-12);
    lambda_ << kPriorityLow, kPriorityLow, kPriorityHigh, kPriorityHigh, kPriorityHigh,
        kPriorityLow;
    lambda_ *= scale;
    reset();
}

void BoundedAllocator::reset() noexcept {
    bound_.fill(kFree);
    warm_ = false;
    out_ = BoundedAllocationOutput{};
}

bool BoundedAllocator::within(double t) const noexcept {
    return t >= params_.min_rotor_thrust - kBoundTolerance &&
           t <= params_.max_rotor_thrust + kBoundTolerance;
}

double BoundedAllocator::boundValue(Bound b) const noexcept {
    if (b == kOut) return 0.0;
    return b == kUpper ? params_.max_rotor_thrust : params_.min_rotor_thrust;
}

void BoundedAllocator::setRotorsOut(const RotorsOut& out) noexcept {
    if (out == rotors_out_) return;
    rotors_out_ = out;
    any_out_ = false;
    for (int i = 0; i < n_; ++i) any_out_ = any_out_ || (rotors_out_[i] & 0x0F) != 0;
    warm_ = false;
}

int BoundedAllocator::freeMask(int vehicle) const noexcept {
    int mask = 0;
    for (int r = 0; r < kRotorsPerVehicle; ++r)
        if (bound_[kRotorsPerVehicle * vehicle + r] == kFree) mask |= 1 << r;
    return mask;
}

void BoundedAllocator::refreshVehicle(int i) noexcept {
    // Vehicle i's share of the sub-problem (see solveFree): its free subset,
    // d_i = -(Q_FF)^-1 Q_FB T_B + T_B, and B_i d_i.
    const int c = kRotorsPerVehicle * i;
    mask_[i] = freeMask(i);
    Vec4 fixed = Vec4::Zero();
    for (int r = 0; r < kRotorsPerVehicle; ++r)
        if (bound_[c + r] != kFree) fixed(r) = boundValue(bound_[c + r]);
    d_[i] = -subsets_[i][mask_[i]].q_inverse * (q_[i] * fixed) + fixed;
    bd_[i].noalias() = b_.block<6, 4>(0, c) * d_[i];
}

void BoundedAllocator::refreshAll() noexcept {
    gram_sum_.setZero();
    bd_sum_.setZero();
    for (int i = 0; i < n_; ++i) {
        refreshVehicle(i);
        gram_sum_ += subsets_[i][mask_[i]].g;
        bd_sum_ += bd_[i];
    }
}

void BoundedAllocator::changeVehicle(int i) noexcept {
    // One rotor moved on or off a bound: only its vehicle's share changes.
    gram_sum_ -= subsets_[i][mask_[i]].g;
    bd_sum_ -= bd_[i];
    refreshVehicle(i);
    gram_sum_ += subsets_[i][mask_[i]].g;
    bd_sum_ += bd_[i];
}

void BoundedAllocator::solveFree(const Wrench& demand, RotorThrusts& optimum,
                                 Vec6& eta) const noexcept {
    // Over the free set F with the bound rotors T_B fixed (see the header):
    //   (G_F + Lambda) eta = B_F d + B_B T_B - v,   d = -(Q_FF)^-1 Q_FB T_B,
    //   T_F = d - (Q_FF)^-1 B_F^T eta,
    // with G_F = sum_i G_i(F_i) and B_F d + B_B T_B = sum_i B_i d_i kept as
    // running sums. G_F + Lambda is SPD (Lambda > 0): Cholesky, no pivoting.
    Mat6 s = gram_sum_;
    s.diagonal() += lambda_;
    eta = s.llt().solve(bd_sum_ - demand);
    for (int i = 0; i < n_; ++i) {
        optimum.segment<4>(kRotorsPerVehicle * i).noalias() = d_[i] - subsets_[i][mask_[i]].e * eta;
    }
}

const BoundedAllocationOutput& BoundedAllocator::allocate(const Wrench& demand) noexcept {
    if (!valid_ || !demand.allFinite()) {
        out_.fault = true;
        return out_;
    }
    out_.fault = false;
    const int m = kRotorsPerVehicle * n_;
    // 1. eq. 27 exactly, when it fits (never with a rotor out: eq. 27 uses it).
    RotorThrusts t;
    t.noalias() = fast_ * demand;  // rows past 4n are zero
    bool fits = !any_out_;
    for (int k = 0; k < m; ++k) fits = fits && within(t(k));
    if (fits) {
        out_.thrust = t;
        out_.exact = true;
        out_.saturated = false;
        out_.converged = true;
        out_.iterations = 0;
        bound_.fill(kFree);
        warm_ = false;
        finish(demand);
        return out_;
    }

    // 2. Active set. Start: the previous tick's active set if there is one,
    //    else the bounds T* violates; the free rotors at T* clipped (feasible).
    for (int k = 0; k < m; ++k) {
        if (rotors_out_[k / kRotorsPerVehicle] & (1 << (k % kRotorsPerVehicle))) {
            bound_[k] = kOut;
        } else if (!warm_) {
            bound_[k] = t(k) < params_.min_rotor_thrust
                            ? kLower
                            : (t(k) > params_.max_rotor_thrust ? kUpper : kFree);
        }
        t(k) = bound_[k] == kFree
                   ? std::clamp(t(k), params_.min_rotor_thrust, params_.max_rotor_thrust)
                   : boundValue(bound_[k]);
    }
    refreshAll();
    RotorThrusts optimum = RotorThrusts::Zero();
    Vec6 eta = Vec6::Zero();
    bool converged = false;
    int iteration = 0;
    while (iteration < params_.max_iterations && !converged) {
        ++iteration;
        solveFree(demand, optimum, eta);
        // Step from t towards the sub-problem's optimum, as far as the bounds allow.
        double alpha = 1.0;
        int blocking = -1;
        Bound blocking_bound = kFree;
        for (int k = 0; k < m; ++k) {
            if (bound_[k] != kFree) continue;
            const double step = optimum(k) - t(k);
            if (optimum(k) < params_.min_rotor_thrust - kBoundTolerance && step < 0.0) {
                const double a = (params_.min_rotor_thrust - t(k)) / step;
                if (a < alpha) alpha = a, blocking = k, blocking_bound = kLower;
            } else if (optimum(k) > params_.max_rotor_thrust + kBoundTolerance && step > 0.0) {
                const double a = (params_.max_rotor_thrust - t(k)) / step;
                if (a < alpha) alpha = a, blocking = k, blocking_bound = kUpper;
            }
        }
        for (int k = 0; k < m; ++k)
            if (bound_[k] == kFree) t(k) += std::max(alpha, 0.0) * (optimum(k) - t(k));
        if (blocking >= 0) {
            bound_[blocking] = blocking_bound;
            t(blocking) = boundValue(blocking_bound);
            changeVehicle(blocking / kRotorsPerVehicle);
            continue;
        }
        // At the sub-problem's optimum: the gradient of the cost, B^T eta + Q T
        // (times gamma), tells whether a bound rotor wants to come off its bound.
        int release = -1;
        double worst = 0.0;
        for (int i = 0; i < n_; ++i) {
            const int c = kRotorsPerVehicle * i;
            const Vec4 pull = b_.block<6, 4>(0, c).transpose() * eta;
            const Vec4 cost = q_[i] * t.segment<4>(c);
            const Vec4 gradient = pull + cost;
            // Round-off relative to the two terms that cancel on a free rotor.
            const double tolerance =
                1e-9 * (pull.cwiseAbs().maxCoeff() + cost.cwiseAbs().maxCoeff());
            for (int r = 0; r < kRotorsPerVehicle; ++r) {
                const int k = c + r;
                // At the lower bound the cost must not fall as T grows (g >= 0),
                // at the upper bound not as it shrinks (g <= 0).
                const double violation = bound_[k] == kLower   ? -gradient(r)
                                         : bound_[k] == kUpper ? gradient(r)
                                                               : 0.0;
                if (violation > tolerance && violation > worst) worst = violation, release = k;
            }
        }
        if (release < 0) {
            converged = true;
        } else {
            bound_[release] = kFree;
            changeVehicle(release / kRotorsPerVehicle);
        }
    }
    for (int k = 0; k < m; ++k) {
        t(k) = bound_[k] == kOut
                   ? 0.0
                   : std::clamp(t(k), params_.min_rotor_thrust, params_.max_rotor_thrust);
    }
    out_.thrust = t;
    out_.exact = false;
    out_.converged = converged;
    out_.iterations = iteration;
    warm_ = true;
    finish(demand);
    // With a rotor out this path runs every tick: saturated only while some
    // rotor of those left sits on a bound, or the rotors left cannot make
    // what the full set could (e.g. a vehicle's yaw with one rotor gone).
    // The tolerance is well above what the priority's damping leaves
    // (kPriorityLow relative) on a reachable wrench.
    bool on_bound = false;
    for (int k = 0; k < m; ++k) on_bound = on_bound || bound_[k] == kLower || bound_[k] == kUpper;
    const double lost = (out_.unallocated - out_.unreachable).norm();
    out_.saturated = !any_out_ || on_bound || lost > 1e-3 * std::max(demand.norm(), 1.0);
    return out_;
}

void BoundedAllocator::finish(const Wrench& demand) noexcept {
    out_.u.setZero();
    for (int i = 0; i < n_; ++i) {
        const int c = kRotorsPerVehicle * i;
        out_.u.segment<4>(c) = m_ * out_.thrust.segment<4>(c);
    }
    out_.achieved.noalias() = b_ * out_.thrust;
    out_.unallocated = demand - out_.achieved;
    out_.unreachable = unreachablePart(paper_, demand);
}

}  // namespace rigidlift::control
