// Weighted control allocation, Section 3.3 (eqs. 22-34).
#include <cmath>

#include "control/allocation.hpp"
#include "linear_algebra.hpp"
#include "team_fixtures.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::control;

namespace {

struct Built {
    TeamModel model;
    Allocation alloc;
};

Built build(const TeamDescription& t, AllocationParams p = {}) {
    Built b;
    b.model = buildTeamModel(t);
    b.alloc = computeAllocation(b.model.effectiveness, test::stackedWeights(t), t.vehicle_count, p);
    return b;
}

Eigen::MatrixXd usedA(const Built& b) {
    return b.model.effectiveness.leftCols(4 * b.model.vehicle_count);
}

// A deterministic pseudo-random wrench (no RNG state shared between tests).
Wrench sampleWrench(int k) {
    Wrench w;
    for (int i = 0; i < 6; ++i) w(i) = std::sin(1.7 * (i + 1) + 3.1 * k) * (i < 3 ? 10.0 : 1.0);
    return w;
}

}  // namespace

TEST_GROUP(Allocation){};

TEST(Allocation, FourVehicleCaseOneIsInvertibleWithExactDeterminant) {
    // Section 3.3 Case 1 quotes det(A W^-1 A^T) = 0.01 for this team. That figure
    // comes from eq. 25, which keeps only first-order terms in phi_i, theta_i
    // and so sets the horizontal-force block of the Gram matrix to zero. The
    // exact Gram matrix keeps the sin^2 terms: its force-x and force-y diagonal
    // entries are sin^2(0.1) + sin^2(0.05) ~ 0.0125 each, which holds the
    // determinant up. Exact value, computed independently (numpy, eq. 6 with
    // eq. 21 rotations): 0.0374148.
    const Built b = build(test::paperFour());
    DOUBLES_EQUAL(0.0374148, b.alloc.gram_det, 1e-6);
    CHECK_EQUAL(6, b.alloc.gram_rank);
    CHECK(b.alloc.mode == AllocationMode::kExact);
    CHECK_EQUAL(0b111u, directForceAxes(b.alloc));

    // Reproduce the paper's figure: linearise G in the mounting angles
    // (G_lin = G(0) + dG/ds at s = 0 for angles scaled by s), as eq. 25 does.
    auto gramScaled = [](double s) {
        TeamDescription t = test::paperFour(0.1 * s, -0.05 * s);
        t.vehicles[0].rotation = rotationFromRollPitchYaw(0.1 * s, 0, 0);
        t.vehicles[1].rotation = rotationFromRollPitchYaw(-0.05 * s, 0, 0);
        return build(t).alloc.gram;
    };
    const double h = 1e-6;
    const Mat6 g_lin = gramScaled(0.0) + (gramScaled(h) - gramScaled(-h)) / (2 * h);
    // 0.010764: the paper's "0.01" to the one significant digit it prints.
    DOUBLES_EQUAL(0.010764, g_lin.determinant(), 2e-6);
}

TEST(Allocation, FourVehicleCaseOneBecomesSingularWithoutPitch) {
    // theta_3 = theta_4 = 0: no thrust axis has an x component, so force x is
    // unreachable and G has rank 5 (the paper: "will be irreversible").
    const Built b = build(test::paperFour(0.0, 0.0));
    CHECK_EQUAL(5, b.alloc.gram_rank);
    CHECK(b.alloc.gram_det < 1e-12);
    CHECK(b.alloc.mode == AllocationMode::kDamped);
    CHECK_EQUAL(0b110u, directForceAxes(b.alloc));
}

TEST(Allocation, ExactBranchReproducesReachableWrench) {
    const Built b = build(test::paperFour());
    const Eigen::MatrixXd a = usedA(b);
    for (int k = 0; k < 20; ++k) {
        const Wrench w = sampleWrench(k);
        InputVector u;
        allocate(b.alloc, w, u);
        const Wrench achieved = a * u.head(16);
        // eq. 23 holds to 1e-9 relative (G's condition number is ~800, round-off ~1e-13).
        CHECK((achieved - w).norm() <= 1e-9 * w.norm());
        DOUBLES_EQUAL(0.0, u.tail(kMaxInputs - 16).norm(), 0.0);
    }
}

TEST(Allocation, SolutionIsTheWeightedLeastNormOne) {
    // Optimality of eq. 22 under eq. 23: u minimises u^T W u iff W u lies in
    // range(A^T), i.e. u^T W n = 0 for every n in null(A). Use unequal weights.
    TeamDescription t = test::paperFour();
    t.vehicles[0].weight = Vec4(0.5, 10.0, 1.0, 2.0);
    t.vehicles[2].weight = Vec4(3.0, 1.0, 4.0, 0.2);
    const Built b = build(t);
    const Eigen::MatrixXd a = usedA(b);
    const Eigen::MatrixXd null_space = test::nullSpace(a);
    CHECK_EQUAL(16 - 6, null_space.cols());
    const Eigen::VectorXd w_diag = test::stackedWeights(t).head(16);
    const Wrench wrench = sampleWrench(3);
    InputVector u;
    allocate(b.alloc, wrench, u);
    const Eigen::VectorXd wu = w_diag.cwiseProduct(u.head(16));
    DOUBLES_EQUAL(0.0, (null_space.transpose() * wu).norm(), 1e-10 * wu.norm());
    // And any other feasible input costs more.
    const double cost = u.head(16).dot(wu);
    for (int k = 0; k < 10; ++k) {
        const Eigen::VectorXd other = u.head(16) + 0.1 * null_space.col(k);
        CHECK(other.dot(w_diag.cwiseProduct(other)) > cost);
    }
}

TEST(Allocation, ParallelPlanesAgreeWithEquationThirtyFour) {
    // Case 2: phi_i = theta_i = 0, four vehicles on a rectangle (so that
    // sum x_i = sum y_i = sum x_i y_i = 0 and the Gram matrix is the diagonal of
    // eq. 33), with different yaws. Eq. 32-34 omit the W^-1 of eq. 27; with
    // w_i = diag(w1, w2, w2, w2) the allocation is
    //   u_i = w_i^-1 Ahat_i^T D^-1 [f_3, tau]
    //   D = diag(n/w1, sum (w2 y_i^2 + w1)/(w1 w2), sum (w2 x_i^2 + w1)/(w1 w2), n/w2),
    // which for w1 = w2 = 1 is eq. 34 literally. f_x and f_y are unreachable and dropped.
    const double w1 = 0.5, w2 = 2.0;
    TeamDescription t = test::paperFour();
    const double xs[4] = {0.6, -0.6, -0.6, 0.6}, ys[4] = {0.4, 0.4, -0.4, -0.4},
                 yaws[4] = {0.0, 0.5, -1.0, M_PI_2};
    for (int i = 0; i < 4; ++i) {
        t.vehicles[i].position_design = Vec3(xs[i], ys[i], 0.0);
        t.vehicles[i].rotation = rotationFromRollPitchYaw(0.0, 0.0, yaws[i]);
        t.vehicles[i].weight = Vec4(w1, w2, w2, w2);
    }
    const Built b = build(t);
    CHECK(b.alloc.mode == AllocationMode::kDamped);
    CHECK_EQUAL(4, b.alloc.gram_rank);
    CHECK_EQUAL(0b100u, directForceAxes(b.alloc));

    double sx = 0, sy = 0;
    for (int i = 0; i < 4; ++i) {
        sx += (w2 * xs[i] * xs[i] + w1) / (w1 * w2);
        sy += (w2 * ys[i] * ys[i] + w1) / (w1 * w2);
    }
    const Vec4 d(4 / w1, sy, sx, 4 / w2);
    const Wrench wrench = (Wrench() << 3.0, -2.0, 20.0, 0.4, -0.3, 0.1).finished();
    InputVector u;
    allocate(b.alloc, wrench, u);
    for (int i = 0; i < 4; ++i) {
        Eigen::Matrix4d ahat;
        const double c = std::cos(yaws[i]), s = std::sin(yaws[i]);
        ahat << 1, 0, 0, 0, ys[i], c, -s, 0, -xs[i], s, c, 0, 0, 0, 0, 1;  // eq. 29
        const Vec4 expected = Vec4(1 / w1, 1 / w2, 1 / w2, 1 / w2).asDiagonal() * ahat.transpose() *
                              d.cwiseInverse().asDiagonal() * wrench.tail<4>();
        // delta = 1e-9 against eigenvalues >= 2: relative deviation <= 1e-9 / 2.
        DOUBLES_EQUAL(0.0, (u.segment<4>(4 * i) - expected).norm(), 1e-8 * expected.norm());
    }
}

TEST(Allocation, DampedBranchResidualIsBoundedByDelta) {
    // Damped branch: A K b = G (G + delta I)^-1 b = V diag(l/(l+delta)) V^T b, so
    // the residual is V diag(delta/(l+delta)) V^T b. For b in range(G) only l > 0
    // terms appear and |b - A K b| <= delta/(l_min+ + delta) |b| <= (delta/l_min+) |b|,
    // l_min+ the smallest non-zero eigenvalue of G.
    const TeamDescription t = test::qdronePair();
    const Built b = build(t);
    CHECK(b.alloc.mode == AllocationMode::kDamped);
    CHECK_EQUAL(5, b.alloc.gram_rank);
    CHECK_EQUAL(0b110u, directForceAxes(b.alloc));  // thrust contributes to y (Section 4)
    const double lambda_min_plus = b.alloc.gram_eigenvalues(1);  // ascending; (0) is the null one
    CHECK(lambda_min_plus > 1e-3);
    const Eigen::MatrixXd a = usedA(b);
    for (int k = 0; k < 20; ++k) {
        Wrench w = sampleWrench(k);
        w -= unreachablePart(b.alloc, w);
        InputVector u;
        allocate(b.alloc, w, u);
        const double residual = (a * u.head(8) - w).norm();
        const double bound = 1e-9 / lambda_min_plus * w.norm();
        CHECK(residual <= bound * (1.0 + 1e-6) + 1e-13 * w.norm());
    }
    // The paper's delta is far from tight: a larger delta shows the bound is attained.
    const Built loose = build(t, AllocationParams{1e-6, 1e-4});
    Wrench w = sampleWrench(5);
    w -= unreachablePart(loose.alloc, w);
    InputVector u;
    allocate(loose.alloc, w, u);
    const double residual = (usedA(loose) * u.head(8) - w).norm();
    CHECK(residual <= 1e-4 / loose.alloc.gram_eigenvalues(1) * w.norm());
    CHECK(residual > 1e-4 / loose.alloc.gram_eigenvalues(5) * w.norm() * 0.1);
}

TEST(Allocation, UnreachableBodyXForceIsDroppedWithoutBlowingUp) {
    // The qdrone pair's thrust axes have no x component: a body-x force is in
    // G's null space. Eq. 27's damped inverse multiplies it by 1/delta = 1e9, but
    // A^T annihilates it, so only round-off (~1e-16 * 1e9) reaches u.
    const Built b = build(test::qdronePair());
    Wrench fx = Wrench::Zero();
    fx(0) = 10.0;
    InputVector u;
    allocate(b.alloc, fx, u);
    CHECK(u.norm() < 1e-5);
    // Mixed with hover, the x part changes the inputs by no more than that.
    Wrench hover = Wrench::Zero();
    hover(2) = 2.695 * 9.81;
    InputVector u_hover, u_mixed;
    allocate(b.alloc, hover, u_hover);
    allocate(b.alloc, hover + fx, u_mixed);
    CHECK((u_mixed - u_hover).norm() < 1e-5);
    // Hover: both vehicles push up, the total force is m g along z.
    CHECK(u_hover(0) > 0.0 && u_hover(4) > 0.0);
    const Wrench achieved = usedA(b) * u_hover.head(8);
    DOUBLES_EQUAL(2.695 * 9.81, achieved(2), 1e-6);
}

TEST(Allocation, SingleVehicleCannotProduceSixAxes) {
    // Section 3.3: det(A_i w_i^-1 A_i^T) = 0 for one quadrotor; rank is 4.
    TeamDescription t = test::qdronePair();
    t.vehicle_count = 1;
    const Built b = build(t);
    CHECK_EQUAL(4, b.alloc.gram_rank);
    CHECK(b.alloc.mode == AllocationMode::kDamped);
}
