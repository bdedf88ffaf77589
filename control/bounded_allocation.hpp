// System-level allocation that knows the actuators (issue 10): the 6-D wrench
// [f; tau] to the 4n rotor thrusts T, each held to [t_min, t_max].
//
// Eq. 22's cost u^T W u with u_i = M_i T_i (M_i the vehicle's mixer
// effectiveness: rows f_i, tau_i; one column per rotor) is, in rotor space,
//     T^T Q T,   Q = blockdiag(M_i^T W_i M_i),
// and the wrench is B T with B = A blockdiag(M_i) (A of eqs. 5-6). Since M_i is
// invertible the map T <-> u is one to one, so without bounds the minimiser of
// T^T Q T subject to B T = v is exactly eq. 27's u, mapped by M_i^-1.
//
// 1. Fast path: T* = blockdiag(M_i^-1) K v with eq. 27's K (either branch). When
//    every rotor of T* lies within its bounds, T* is the answer: inside the
//    bounds this allocator is eq. 27 exactly.
// 2. Otherwise the wrench is (partly) out of reach, and a stated priority
//    decides what gives. The box-constrained weighted least squares
//        min  (B T - v)^T P (B T - v) + gamma T^T Q T,   t_min <= T <= t_max,
//    is solved by a primal active-set method (Haerkegaard, CDC 2002) with a
//    fixed iteration bound, warm-started from the previous tick's active set.
//    Written with Lambda = gamma P^-1, its unconstrained minimiser is
//        T = Q^-1 B^T (G + Lambda)^-1 v,   G = B Q^-1 B^T = A W^-1 A^T,
//    i.e. eq. 27's damped branch with a diagonal damping Lambda; each
//    iteration solves one 6 x 6 system of that form over the free rotors.
//    Lambda is tiny (1e-8 to 1e-5 of G's largest eigenvalue), so the regulariser
//    acts only where the wrench is unreachable, and the ratio of its entries is
//    the priority: a low-priority axis's error costs 1000 times less.
//
// Priority (high first): roll and pitch torque and the collective (body z)
// force, then body-lateral force (x, y) and yaw torque. Roll and pitch torques
// keep the team upright, and losing them is the flip; the collective thrust keeps
// it in the air. A body-lateral force is a second way to move sideways, and the
// costliest: a rolled pair makes it by differential thrust whose roll moment the
// vehicles' own small torques must cancel (docs/robustness.md). Give it up and
// the attitude loop still tilts the whole team towards f_d (eq. 15). Yaw has the
// least authority (rotor drag) and the slowest dynamics.
//
// Rotors out (setRotorsOut): a rotor whose ESC has gone silent, or no longer
// follows its command, delivers nothing, so it is held at 0 and never freed;
// the other rotors make the wrench without it (the fast path is skipped: eq.
// 27 would spend the wrench on it). Sending it 0 also makes the model true
// when only the ESC's reports were lost: an ESC that still hears its
// commands stops the rotor. PX4 treats a failed motor the same way, as a
// column taken out of its effectiveness matrix.
//
// No heap, no exceptions: every matrix is fixed-size and precomputed per
// vehicle for each of the 16 subsets of its free rotors.
#pragma once

#include <array>
#include <cstdint>

#include "control/allocation.hpp"

namespace rigidlift::control {

using Mat4 = Eigen::Matrix4d;
// Rotor thrusts T = [T_1; ...; T_n] (N), four per vehicle; entries past 4n stay zero.
using RotorThrusts = Eigen::Matrix<double, kMaxInputs, 1>;

inline constexpr int kRotorsPerVehicle = 4;
inline constexpr int kRotorSubsets = 1 << kRotorsPerVehicle;
// Iteration bound of the active-set solver. Each iteration frees or fixes one
// rotor; from a warm start the solver needs one to three (bench: typical and
// worst case at this bound, n = 2, 4, 8).
inline constexpr int kBoundedAllocationMaxIterations = 12;
// Lambda relative to G's largest eigenvalue, by wrench axis [fx fy fz tx ty tz].
inline constexpr double kPriorityHigh = 1e-8;
inline constexpr double kPriorityLow = 1e-5;

// Per vehicle (allocation order), bit r set: rotor r (the mixer's, 0..3) is out.
using RotorsOut = std::array<std::uint8_t, kMaxVehicles>;

struct BoundedAllocationParams {
    double min_rotor_thrust = 0.0;  // N, t_min (airborne: the idle command's thrust)
    double max_rotor_thrust = 0.0;  // N, t_max = max_thrust / 4
    int max_iterations = kBoundedAllocationMaxIterations;
};

struct BoundedAllocationOutput {
    RotorThrusts thrust = RotorThrusts::Zero();  // T, each within [t_min, t_max]; 0 if out
    InputVector u = InputVector::Zero();         // u_i = M_i T_i, what each mixer is sent
    Wrench achieved = Wrench::Zero();            // B T
    Wrench unallocated = Wrench::Zero();         // demand - achieved
    // The part of the demand no input can make (null space of G, e.g. body x on
    // the paper's pair): not a saturation, and not counted in `saturated`.
    Wrench unreachable = Wrench::Zero();
    bool exact = false;      // T* was within bounds: eq. 27 exactly
    bool saturated = false;  // the bounds changed the answer
    bool converged = false;  // the active set is optimal (always true when exact)
    int iterations = 0;
    bool fault = false;  // non-finite demand or invalid set-up: the last output held
};

class BoundedAllocator {
  public:
    // A, W (eq. 22, 4n weights), eq. 27's allocation, and one airframe's mixer
    // effectiveness M (the team flies one airframe type).
    // Invalid (allocates nothing) until assigned a constructed one.
    BoundedAllocator() = default;
    BoundedAllocator(const EffectivenessMatrix& effectiveness, const InputVector& weights,
                     const Allocation& paper, const Mat4& rotor_effectiveness,
                     const BoundedAllocationParams& params);

    bool valid() const noexcept { return valid_; }
    // Forget the warm start (e.g. at take-off).
    void reset() noexcept;
    const BoundedAllocationOutput& allocate(const Wrench& demand) noexcept;

    // B = A blockdiag(M_i), 6 x 4n: wrench = B T.
    const Eigen::Matrix<double, 6, kMaxInputs>& rotorEffectiveness() const noexcept { return b_; }
    // Q's block for vehicle i: M^T W_i M.
    const Mat4& costBlock(int i) const noexcept { return q_[i]; }
    const Vec6& damping() const noexcept { return lambda_; }
    const BoundedAllocationParams& params() const noexcept { return params_; }
    // New rotor bounds from the next allocate() (nothing is derived from them;
    // the warm start is projected onto them as every solve's first step).
    void setParams(const BoundedAllocationParams& params) noexcept { params_ = params; }
    // From the next allocate(): these rotors are held at 0 (see the header).
    // A change forgets the warm start.
    void setRotorsOut(const RotorsOut& out) noexcept;
    const RotorsOut& rotorsOut() const noexcept { return rotors_out_; }

  private:
    // kOut: a rotor out, fixed at 0 for good.
    enum Bound : std::uint8_t { kFree = 0, kLower = 1, kUpper = 2, kOut = 3 };
    struct Subset {
        Mat4 q_inverse = Mat4::Zero();                        // (Q_FF)^-1, zero outside F
        Eigen::Matrix<double, 4, 6> e = decltype(e)::Zero();  // (Q_FF)^-1 B_F^T
        Mat6 g = Mat6::Zero();                                // B_F (Q_FF)^-1 B_F^T
    };

    int freeMask(int vehicle) const noexcept;
    void refreshVehicle(int vehicle) noexcept;
    void refreshAll() noexcept;
    void changeVehicle(int vehicle) noexcept;
    // The equality-constrained optimum over the free rotors, the bound ones fixed;
    // eta is the scaled multiplier (B T - v = Lambda eta).
    void solveFree(const Wrench& demand, RotorThrusts& optimum, Vec6& eta) const noexcept;
    bool within(double t) const noexcept;
    double boundValue(Bound b) const noexcept;
    void finish(const Wrench& demand) noexcept;

    BoundedAllocationParams params_;
    int n_ = 0;
    bool valid_ = false;
    Mat4 m_ = Mat4::Zero();
    std::array<Mat4, kMaxVehicles> q_{};
    Eigen::Matrix<double, 6, kMaxInputs> b_ = decltype(b_)::Zero();
    AllocationMatrix fast_ = AllocationMatrix::Zero();  // blockdiag(M^-1) K
    Allocation paper_;
    Vec6 lambda_ = Vec6::Zero();
    std::array<std::array<Subset, kRotorSubsets>, kMaxVehicles> subsets_{};

    std::array<Bound, kMaxInputs> bound_{};
    // The sub-problem's per-vehicle shares and their sums (solveFree).
    std::array<int, kMaxVehicles> mask_{};
    std::array<Vec4, kMaxVehicles> d_{};
    std::array<Wrench, kMaxVehicles> bd_{};
    Mat6 gram_sum_ = Mat6::Zero();
    Wrench bd_sum_ = Wrench::Zero();
    bool warm_ = false;
    RotorsOut rotors_out_{};
    bool any_out_ = false;
    BoundedAllocationOutput out_{};
};

}  // namespace rigidlift::control
