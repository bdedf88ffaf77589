// The bounded allocator (issue 10): eq. 27 exactly inside the rotor bounds, the
// optimality (KKT) conditions of its box-constrained problem at the solution,
// bounds never exceeded, and the stated priority when the wrench is out of reach.
#include <cmath>

#include "control/bounded_allocation.hpp"
#include "control/mixer.hpp"
#include "team_fixtures.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::control;

namespace {

constexpr double kRotorMax = 6.5;   // N, 26 N / 4 (qdrone-pair.toml)
constexpr double kRotorMin = 0.23;  // N, about the idle command's thrust

// The QDrone's X mixer (board arm 0.14 m, k = 0.016 m, PX4 order).
Mat4 qdroneRotors() {
    MixerParams p;
    p.max_thrust = 26.0;
    p.arm_length = 0.14;
    p.yaw_moment_per_thrust = 0.016;
    return Mixer(p).effectiveness();
}

struct Setup {
    TeamModel model;
    Allocation paper;
    InputVector weights;
    BoundedAllocator allocator;
    explicit Setup(const TeamDescription& t, int iterations = kBoundedAllocationMaxIterations,
                   double t_min = kRotorMin, double t_max = kRotorMax)
        : model(buildTeamModel(t)),
          paper(computeAllocation(model.effectiveness, test::stackedWeights(t), t.vehicle_count,
                                  AllocationParams{})),
          weights(test::stackedWeights(t)),
          allocator(model.effectiveness, weights, paper, qdroneRotors(),
                    BoundedAllocationParams{t_min, t_max, iterations}) {}
    double weight() const { return model.mass * 9.81; }
};

Wrench hover(const Setup& s) {
    Wrench w = Wrench::Zero();
    w(2) = s.weight();
    return w;
}

// KKT conditions of  min (B T - v)^T Lambda^-1 (B T - v) + T^T Q T  over the box,
// evaluated from the allocator's public matrices: the gradient
// B^T Lambda^-1 (B T - v) + Q T is zero on free rotors, >= 0 at t_min and <= 0
// at t_max. Returns the largest violation relative to the gradient's scale.
double kktViolation(const BoundedAllocator& a, int n, const Wrench& v, const RotorThrusts& t) {
    const auto& b = a.rotorEffectiveness();
    const Wrench residual = b * t - v;
    const Wrench weighted = residual.cwiseQuotient(a.damping());
    double scale = 0.0, worst = 0.0;
    for (int i = 0; i < n; ++i) {
        const Vec4 ti = t.segment<4>(4 * i);
        const Vec4 g = b.block<6, 4>(0, 4 * i).transpose() * weighted + a.costBlock(i) * ti;
        // The two terms cancel on a free rotor; round-off is relative to them.
        scale = std::max({scale, (a.costBlock(i) * ti).cwiseAbs().maxCoeff(),
                          (b.block<6, 4>(0, 4 * i).transpose() * weighted).cwiseAbs().maxCoeff()});
        for (int r = 0; r < 4; ++r) {
            // A rotor out is fixed at 0 by definition: no condition on it.
            if (a.rotorsOut()[i] & (1 << r)) continue;
            const double tr = ti(r);
            const double lo = a.params().min_rotor_thrust, hi = a.params().max_rotor_thrust;
            double violation = 0.0;
            if (tr <= lo + 1e-9)
                violation = std::max(0.0, -g(r));
            else if (tr >= hi - 1e-9)
                violation = std::max(0.0, g(r));
            else
                violation = std::abs(g(r));
            worst = std::max(worst, violation);
        }
    }
    return worst / std::max(scale, 1e-12);
}

void checkWithinBounds(const RotorThrusts& t, int n, const RotorsOut& out = RotorsOut{}) {
    for (int k = 0; k < 4 * n; ++k) {
        if (out[k / 4] & (1 << (k % 4))) {
            DOUBLES_EQUAL(0.0, t(k), 0.0);  // a rotor out gets exactly nothing
            continue;
        }
        CHECK(t(k) >= kRotorMin - 1e-12);
        CHECK(t(k) <= kRotorMax + 1e-12);
    }
}

// Teams of n QDrones on a ring of radius 0.6 m, each tilted 0.15 rad outward
// and yawed to face out (triangle-3 / quad-4 generalised), with a 1 kg payload.
TeamDescription ring(int n) {
    TeamDescription t;
    t.payload_mass = 1.0;
    t.payload_inertia = Vec3(0.1, 0.1, 0.2).asDiagonal();
    t.airframe_mass = 1.121;
    t.airframe_inertia = Vec3(0.01, 0.0082, 0.0148).asDiagonal();
    t.max_thrust = 26.0;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        test::addVehicle(t, Vec3(0.6 * std::cos(a), 0.6 * std::sin(a), 0.0),
                         Vec3(0.0, 0.15, std::remainder(a, 2 * M_PI)), Vec4(0.5, 10, 1, 1));
    }
    return t;
}

}  // namespace

TEST_GROUP(BoundedAllocation){};

TEST(BoundedAllocation, InsideTheBoundsItIsEquation27Exactly) {
    Setup s(test::qdronePair());
    CHECK(s.allocator.valid());
    Wrench v = hover(s);
    v(3) = 0.3;   // roll torque, N m
    v(4) = -0.2;  // pitch
    v(1) = 0.05;  // a little body-y force
    const BoundedAllocationOutput& out = s.allocator.allocate(v);
    CHECK(out.exact);
    CHECK_FALSE(out.saturated);
    InputVector u;
    allocate(s.paper, v, u);  // eq. 27
    CHECK((out.u - u).cwiseAbs().maxCoeff() < 1e-12);
    checkWithinBounds(out.thrust, 2);
    // The paper's pair cannot make body x force (Section 4): that part is
    // unreachable, not a saturation, and everything else is produced.
    // eq. 27's damped branch (the pair's G is singular) shifts the rest by
    // delta / lambda_min(G > 0) = 1e-9 / 0.0059, i.e. 2e-7 relative: 6e-6 N of 26 N.
    Wrench expect = v;
    expect(0) = 0.0;
    CHECK((out.achieved - expect).cwiseAbs().maxCoeff() < 1e-5);
}

TEST(BoundedAllocation, HoverSplitsEvenlyOnASymmetricTeam) {
    // Four identical vehicles placed symmetrically: each carries a quarter of
    // the weight projected on its tilted axis, and its four rotors share it.
    Setup s(ring(4));
    const BoundedAllocationOutput& out = s.allocator.allocate(hover(s));
    CHECK(out.exact);
    const double per_rotor = s.weight() / (16.0 * std::cos(0.15));
    for (int k = 0; k < 16; ++k) DOUBLES_EQUAL(per_rotor, out.thrust(k), 1e-9);
}

TEST(BoundedAllocation, BoundsHoldAndKktHoldsForWrenchesFarOutOfReach) {
    // A generous iteration bound: this checks the solution, not the budget.
    for (int n : {2, 3, 4, 8}) {
        Setup s(n == 2 ? test::qdronePair() : ring(n), 200);
        for (int k = 0; k < 200; ++k) {
            Wrench v = hover(s);
            // Up to +-100 % of the weight laterally and vertically, +-5 N m.
            for (int j = 0; j < 6; ++j)
                v(j) += std::sin(1.3 * (j + 1) + 2.7 * k) * (j < 3 ? s.weight() : 5.0);
            const BoundedAllocationOutput& out = s.allocator.allocate(v);
            CHECK_FALSE(out.fault);
            checkWithinBounds(out.thrust, n);
            CHECK(out.converged);
            CHECK(kktViolation(s.allocator, n, v, out.thrust) < 1e-6);
        }
    }
}

TEST(BoundedAllocation, InFlightTheWarmStartConvergesWithinTheBound) {
    // A flight-like demand: hover plus a lateral force and roll torque that
    // sweep in and out of reach over 2 s of 1 kHz ticks. With the warm start
    // nearly every tick converges within the bound, and a tick that does not
    // still returns rotor thrusts within their bounds (checked), finishing on
    // the following ticks.
    for (int n : {2, 4, 8}) {
        Setup s(n == 2 ? test::qdronePair() : ring(n));
        int converged = 0, saturated = 0;
        for (int k = 0; k < 2000; ++k) {
            Wrench v = hover(s);
            const double phase = 2.0 * M_PI * k / 1000.0;
            v(1) += 0.1 * s.weight() * std::sin(phase);
            v(3) += 2.0 * std::cos(1.3 * phase);
            v(4) += 1.0 * std::sin(0.7 * phase);
            const BoundedAllocationOutput& out = s.allocator.allocate(v);
            checkWithinBounds(out.thrust, n);
            CHECK(out.iterations <= kBoundedAllocationMaxIterations);
            converged += out.converged ? 1 : 0;
            saturated += out.saturated ? 1 : 0;
        }
        CHECK(saturated > 200);  // the sweep does leave the bounds
        CHECK(converged >= 2000 * 99 / 100);
    }
}

TEST(BoundedAllocation, KeepsTorqueAndCollectiveAndDropsLateralForceWhenOutOfReach) {
    // The pair makes body-y force only by differential thrust, whose roll moment
    // the vehicles' own torques must cancel: 2 N of it is far beyond their
    // authority. The torques and the collective thrust must survive; the
    // lateral force gives way.
    Setup s(test::qdronePair());
    Wrench v = hover(s);
    v(1) = 2.0;  // body y, N
    v(3) = 0.2;  // roll, N m
    v(4) = 0.1;  // pitch, N m
    const BoundedAllocationOutput& out = s.allocator.allocate(v);
    CHECK(out.saturated);
    CHECK(out.converged);
    checkWithinBounds(out.thrust, 2);
    DOUBLES_EQUAL(v(2), out.achieved(2), 1e-3 * s.weight());
    DOUBLES_EQUAL(v(3), out.achieved(3), 1e-3);
    DOUBLES_EQUAL(v(4), out.achieved(4), 1e-3);
    CHECK(out.achieved(1) < 0.9 * v(1));
    CHECK(out.achieved(1) > 0.0);  // what fits is still produced
    CHECK((out.unallocated - (v - out.achieved)).norm() < 1e-12);
}

TEST(BoundedAllocation, YawGivesWayBeforeRollAndPitch) {
    Setup s(ring(4));
    Wrench v = hover(s);
    v(3) = 1.0;   // roll, N m
    v(5) = 20.0;  // yaw, N m: far beyond the rotors' drag torque
    const BoundedAllocationOutput& out = s.allocator.allocate(v);
    CHECK(out.saturated);
    DOUBLES_EQUAL(v(3), out.achieved(3), 1e-3);
    DOUBLES_EQUAL(v(2), out.achieved(2), 1e-3 * s.weight());
    CHECK(out.achieved(5) < 0.9 * v(5));
    CHECK(out.achieved(5) > 0.0);
}

TEST(BoundedAllocation, WarmStartGivesTheColdStartAnswer) {
    Setup warm(test::qdronePair()), cold(test::qdronePair());
    for (int k = 0; k < 50; ++k) {
        Wrench v = hover(warm);
        v(1) = 1.5 + 0.02 * k;
        v(3) = 0.5 * std::sin(0.2 * k);
        const RotorThrusts a = warm.allocator.allocate(v).thrust;
        cold.allocator.reset();
        const RotorThrusts b = cold.allocator.allocate(v).thrust;
        CHECK((a - b).cwiseAbs().maxCoeff() < 1e-6);
    }
}

TEST(BoundedAllocation, MinimumThrustHoldsWhereEquation27WouldStopARotor) {
    Setup s(test::qdronePair());
    Wrench v = hover(s);
    v(3) = 6.0;  // roll torque that drives one vehicle's thrust below zero in eq. 27
    InputVector u;
    allocate(s.paper, v, u);
    const BoundedAllocationOutput& out = s.allocator.allocate(v);
    checkWithinBounds(out.thrust, 2);
    CHECK(out.thrust.head(8).minCoeff() >= kRotorMin - 1e-12);
}

TEST(BoundedAllocation, NonFiniteDemandHoldsTheLastOutput) {
    Setup s(test::qdronePair());
    const RotorThrusts before = s.allocator.allocate(hover(s)).thrust;
    Wrench bad = hover(s);
    bad(3) = std::nan("");
    const BoundedAllocationOutput& out = s.allocator.allocate(bad);
    CHECK(out.fault);
    CHECK((out.thrust - before).cwiseAbs().maxCoeff() == 0.0);
}

TEST(BoundedAllocation, InvalidBoundsAreRefused) {
    const TeamDescription t = test::qdronePair();
    const TeamModel model = buildTeamModel(t);
    const Allocation paper =
        computeAllocation(model.effectiveness, test::stackedWeights(t), 2, AllocationParams{});
    BoundedAllocator a(model.effectiveness, test::stackedWeights(t), paper, qdroneRotors(),
                       BoundedAllocationParams{5.0, 4.0, 10});
    CHECK_FALSE(a.valid());
    CHECK(a.allocate(Wrench::Zero()).fault);
}

// Engine out: follower 2's rotor 4 (mixer index 3) silent, as in
// tests/faults/esc-silent-flight.toml. Hover with the roll and pitch torques
// a flight asks for is within reach of the seven rotors left (each at most
// 6.5 N, the team weighs 26.5 N): roll, pitch and the collective are made as
// asked, only the low-priority axes may give.
TEST(BoundedAllocation, ARotorOutGetsNothingAndTheOthersMakeTheWrench) {
    Setup s(test::qdronePair());
    RotorsOut out{};
    out[1] = 1 << 3;
    s.allocator.setRotorsOut(out);
    for (int k = 0; k < 50; ++k) {
        Wrench v = hover(s);
        v(3) = 0.3 * std::sin(0.7 * k);   // roll torque, N m
        v(4) = 0.2 * std::cos(1.1 * k);   // pitch
        v(1) = 0.05 * std::sin(1.9 * k);  // body y
        const BoundedAllocationOutput& a = s.allocator.allocate(v);
        CHECK_FALSE(a.exact);  // eq. 27 would spend the wrench on the dead rotor
        CHECK(a.converged);
        checkWithinBounds(a.thrust, 2, out);
        CHECK(kktViolation(s.allocator, 2, v, a.thrust) < 1e-6);
        // High priority axes: within 1e-8 relative (kPriorityHigh) of the demand.
        DOUBLES_EQUAL(v(2), a.achieved(2), 1e-5 * v(2));
        DOUBLES_EQUAL(v(3), a.achieved(3), 1e-4);
        DOUBLES_EQUAL(v(4), a.achieved(4), 1e-4);
        // The mixer of that vehicle, sent u_i, reproduces T_i with the dead rotor at 0.
        const Vec4 t1 = qdroneRotors().inverse() * a.u.segment<4>(4);
        DOUBLES_EQUAL(0.0, t1(3), 1e-9);
    }
}

// With a rotor out the allocator runs its active set every tick, so
// saturated must still mean authority lost: a lone quadrotor without rotor 4
// cannot make thrust with zero roll, pitch and yaw torque (rotor 2 goes to
// its bound, and yaw is left over), and the position loop must be told. A
// pair makes its hover wrench on seven rotors.
TEST(BoundedAllocation, WithARotorOutSaturatedMeansAuthorityLost) {
    Setup lone(ring(1));
    RotorsOut out{};
    out[0] = 1 << 3;
    lone.allocator.setRotorsOut(out);
    // 8 N up, no torque: well inside three rotors' 19.5 N, but not without yaw.
    Wrench up = Wrench::Zero();
    up(2) = 8.0;
    const BoundedAllocationOutput& a = lone.allocator.allocate(up);
    CHECK((a.unallocated - a.unreachable).norm() > 0.05);
    CHECK(a.saturated);
    Setup pair(test::qdronePair());
    out[0] = 0;
    out[1] = 1 << 3;
    pair.allocator.setRotorsOut(out);
    const BoundedAllocationOutput& b = pair.allocator.allocate(hover(pair));
    CHECK((b.unallocated - b.unreachable).norm() < 1e-3 * b.achieved.norm());
}

TEST(BoundedAllocation, WithTheRotorBackItIsEquation27Again) {
    Setup s(test::qdronePair());
    RotorsOut out{};
    out[0] = 1 << 1;
    s.allocator.setRotorsOut(out);
    const Wrench v = hover(s);
    CHECK_FALSE(s.allocator.allocate(v).exact);
    s.allocator.setRotorsOut(RotorsOut{});
    const BoundedAllocationOutput& a = s.allocator.allocate(v);
    CHECK(a.exact);
    InputVector u;
    allocate(s.paper, v, u);
    CHECK((a.u - u).cwiseAbs().maxCoeff() < 1e-12);
}

TEST(BoundedAllocation, RotorsOutHoldBoundsAndKktFarOutOfReach) {
    for (int n : {2, 4, 8}) {
        Setup s(n == 2 ? test::qdronePair() : ring(n), 200);
        for (int k = 0; k < 200; ++k) {
            RotorsOut out{};
            out[k % n] = static_cast<std::uint8_t>(1 << (k % 4));
            if (k % 3 == 0) out[(k + 1) % n] |= static_cast<std::uint8_t>(1 << ((k / 3) % 4));
            s.allocator.setRotorsOut(out);
            Wrench v = hover(s);
            for (int j = 0; j < 6; ++j)
                v(j) += std::sin(1.3 * (j + 1) + 2.7 * k) * (j < 3 ? 0.5 * s.weight() : 2.0);
            const BoundedAllocationOutput& a = s.allocator.allocate(v);
            CHECK_FALSE(a.fault);
            CHECK(a.converged);
            checkWithinBounds(a.thrust, n, out);
            CHECK(kktViolation(s.allocator, n, v, a.thrust) < 1e-6);
        }
    }
}
