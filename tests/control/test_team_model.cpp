// Team model: Section 2 (eqs. 5-7) and Appendix A (eqs. A.1-A.3).
#include <cmath>

#include "control/team_model.hpp"
#include "team_fixtures.hpp"

// CppUTest last: its leak detector redefines `new` for everything after it.
#include <CppUTest/TestHarness.h>

using namespace rigidlift;
using namespace rigidlift::control;

namespace {

// Point-mass parallel-axis term in its textbook form m (|r|^2 I - r r^T): an
// independent check on the paper's -m r^x r^x.
Mat3 parallelAxis(double m, const Vec3& r) {
    return m * (r.squaredNorm() * Mat3::Identity() - r * r.transpose());
}

}  // namespace

TEST_GROUP(TeamModel){};

TEST(TeamModel, MassAndCentreOfMassAreMassWeighted) {
    TeamDescription t;
    t.payload_mass = 2.0;
    t.payload_inertia = Vec3(0.1, 0.1, 0.1).asDiagonal();
    t.payload_center = Vec3(0.0, 0.0, 0.3);
    t.airframe_mass = 1.0;
    t.airframe_inertia = Vec3(0.01, 0.01, 0.02).asDiagonal();
    test::addVehicle(t, Vec3(1.0, 0.0, 0.0), Vec3::Zero(), Vec4::Ones());
    test::addVehicle(t, Vec3(0.0, 2.0, 0.0), Vec3::Zero(), Vec4::Ones());
    const TeamModel m = buildTeamModel(t);
    DOUBLES_EQUAL(4.0, m.mass, 1e-15);
    // C = (2*[0,0,0.3] + [1,0,0] + [0,2,0]) / 4 = [0.25, 0.5, 0.15]
    DOUBLES_EQUAL(0.25, m.com_design.x(), 1e-15);
    DOUBLES_EQUAL(0.5, m.com_design.y(), 1e-15);
    DOUBLES_EQUAL(0.15, m.com_design.z(), 1e-15);
    // Every r_i is about C: the first moment about C vanishes.
    const Vec3 moment = t.payload_mass * m.payload_offset + m.offsets[0] + m.offsets[1];
    DOUBLES_EQUAL(0.0, moment.norm(), 1e-14);
}

TEST(TeamModel, InertiaIsParallelAxisSumAboutCom) {
    TeamDescription t;
    t.payload_mass = 2.0;
    t.payload_inertia = Vec3(0.1, 0.2, 0.3).asDiagonal();
    t.payload_center = Vec3(0.0, 0.0, 0.3);
    t.airframe_mass = 1.0;
    t.airframe_inertia = Vec3(0.01, 0.02, 0.03).asDiagonal();
    // Yawed 90 deg: the vehicle's x inertia appears on the system's y axis.
    test::addVehicle(t, Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.0, M_PI_2), Vec4::Ones());
    test::addVehicle(t, Vec3(0.0, 2.0, 0.0), Vec3::Zero(), Vec4::Ones());
    const TeamModel m = buildTeamModel(t);
    const Vec3 c(0.25, 0.5, 0.15);
    const Mat3 yawed = Vec3(0.02, 0.01, 0.03).asDiagonal();
    const Mat3 expected = t.payload_inertia + parallelAxis(2.0, Vec3(0, 0, 0.3) - c) + yawed +
                          parallelAxis(1.0, Vec3(1, 0, 0) - c) + t.airframe_inertia +
                          parallelAxis(1.0, Vec3(0, 2, 0) - c);
    DOUBLES_EQUAL(0.0, (m.inertia - expected).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(TeamModel, QdronePairInertiaMatchesHandComputation) {
    // Table 1 with r_1 = -r_2 = [0.022, 0.56, -0.001] (C at the origin by
    // symmetry), vehicles rolled -0.102 / 0.107 rad. Worked out with
    // J = J_p + sum Rx(phi_i) J_q Rx(phi_i)^T + m_q (|r|^2 I - r r^T) per vehicle:
    //   Jxx = 0.0561 + 0.01*2 + 2*1.121*(0.56^2 + 0.001^2)            = 0.779193442
    //   Jxy = -2*1.121*0.022*0.56                                       = -0.02762144
    //   Jyy = 0.00006 + sum(0.0082 c^2 + 0.0148 s^2) + 2*1.121*(0.022^2 + 0.001^2) = 0.0176910741
    //   Jzz = 0.0561 + sum(0.0082 s^2 + 0.0148 c^2) + 2*1.121*(0.022^2 + 0.56^2)   = 0.7897326239
    const TeamModel m = buildTeamModel(test::qdronePair());
    DOUBLES_EQUAL(2.695, m.mass, 1e-12);
    DOUBLES_EQUAL(0.0, m.com_design.norm(), 1e-15);
    DOUBLES_EQUAL(0.779193442, m.inertia(0, 0), 1e-9);
    DOUBLES_EQUAL(-0.02762144, m.inertia(0, 1), 1e-9);
    DOUBLES_EQUAL(0.0176910741, m.inertia(1, 1), 1e-9);
    DOUBLES_EQUAL(0.7897326239, m.inertia(2, 2), 1e-9);
    DOUBLES_EQUAL(m.inertia(1, 2), m.inertia(2, 1), 0.0);
}

TEST(TeamModel, EffectivenessColumnsFollowEquationsSixAndSeven) {
    // One vehicle with all three mounting angles: the thrust column of A_i is
    // R_i z_b, i.e. eq. 7's third column, and its moment r_i x (R_i z_b).
    const double phi = 0.2, theta = -0.15, psi = 0.7;
    const Mat3 r = rotationFromRollPitchYaw(phi, theta, psi);
    const Vec3 offset(0.3, -0.4, 0.05);
    const auto a = vehicleEffectiveness(r, offset);
    const Vec3 thrust_axis(
        std::sin(psi) * std::sin(phi) + std::cos(psi) * std::sin(theta) * std::cos(phi),
        -std::cos(psi) * std::sin(phi) + std::sin(psi) * std::sin(theta) * std::cos(phi),
        std::cos(theta) * std::cos(phi));
    DOUBLES_EQUAL(0.0, (a.block<3, 1>(0, 0) - thrust_axis).norm(), 1e-15);
    DOUBLES_EQUAL(0.0, (a.block<3, 1>(3, 0) - offset.cross(thrust_axis)).norm(), 1e-15);
    DOUBLES_EQUAL(0.0, (a.block<3, 3>(3, 1) - r).norm(), 1e-15);
    DOUBLES_EQUAL(0.0, (a.block<3, 3>(0, 1)).norm(), 0.0);  // rotor torques give no force
}

TEST(TeamModel, RotationFollowsEquationTwentyOne) {
    const double phi = 0.3, theta = 0.2, psi = -1.1;
    const Mat3 r = rotationFromRollPitchYaw(phi, theta, psi);
    const double cf = std::cos(phi), sf = std::sin(phi), ct = std::cos(theta), st = std::sin(theta),
                 cp = std::cos(psi), sp = std::sin(psi);
    DOUBLES_EQUAL(cp * ct, r(0, 0), 1e-15);
    DOUBLES_EQUAL(-sp * cf + cp * st * sf, r(0, 1), 1e-15);
    DOUBLES_EQUAL(sp * ct, r(1, 0), 1e-15);
    DOUBLES_EQUAL(-st, r(2, 0), 1e-15);
    DOUBLES_EQUAL(ct * sf, r(2, 1), 1e-15);
    DOUBLES_EQUAL(ct * cf, r(2, 2), 1e-15);
    const Vec3 back = rollPitchYawFromRotation(r);
    DOUBLES_EQUAL(phi, back.x(), 1e-14);
    DOUBLES_EQUAL(theta, back.y(), 1e-14);
    DOUBLES_EQUAL(psi, back.z(), 1e-14);
}

TEST(TeamModel, LiftMarginIsSectionTwoTakeOffCheck) {
    // (cos(0.102) + cos(0.107)) * 26 N / (2.695 kg * 9.81 m/s^2) = 1.95613
    const TeamDescription t = test::qdronePair();
    DOUBLES_EQUAL(1.956134, liftMargin(t, buildTeamModel(t)), 1e-6);
}
