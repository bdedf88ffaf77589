#include "control/team_model.hpp"

namespace rigidlift::control {

Eigen::Matrix<double, 6, 4> vehicleEffectiveness(const Mat3& rotation, const Vec3& offset) {
    // eq. 6: A_i = [R_i z_bi, 0; r_i^x R_i z_bi, R_i], z_bi = [0, 0, 1]^T.
    const Vec3 thrust_axis = rotation.col(2);
    Eigen::Matrix<double, 6, 4> a = Eigen::Matrix<double, 6, 4>::Zero();
    a.block<3, 1>(0, 0) = thrust_axis;
    a.block<3, 1>(3, 0) = offset.cross(thrust_axis);
    a.block<3, 3>(3, 1) = rotation;
    return a;
}

TeamModel buildTeamModel(const TeamDescription& team) {
    TeamModel model;
    const int n = team.vehicle_count;
    model.vehicle_count = n;

    // m = m_p + n m_q (Section 2) and the CoM C as the mass-weighted mean.
    model.mass = team.payload_mass + n * team.airframe_mass;
    Vec3 first_moment = team.payload_mass * team.payload_center;
    for (int i = 0; i < n; ++i)
        first_moment += team.airframe_mass * team.vehicles[i].position_design;
    model.com_design = first_moment / model.mass;

    // eq. A.2: J'_p = J_p - m_p r_p^x r_p^x, with r_p from C to the payload CoM.
    model.payload_offset = team.payload_center - model.com_design;
    const Mat3 rp = skew(model.payload_offset);
    model.inertia = team.payload_inertia - team.payload_mass * rp * rp;

    for (int i = 0; i < n; ++i) {
        const VehicleMount& v = team.vehicles[i];
        const Vec3 ri = v.position_design - model.com_design;
        model.offsets[i] = ri;
        model.rotations[i] = v.rotation;
        // eq. A.1: J'_i = R_i J_i R_i^T - m_q r_i^x r_i^x; eq. A.3 sums them.
        const Mat3 rx = skew(ri);
        model.inertia += v.rotation * team.airframe_inertia * v.rotation.transpose() -
                         team.airframe_mass * rx * rx;
        model.effectiveness.block<6, 4>(0, kInputsPerVehicle * i) =
            vehicleEffectiveness(v.rotation, ri);
    }
    // Symmetrise against round-off so eigen-solvers see an exactly symmetric J.
    model.inertia = 0.5 * (model.inertia + model.inertia.transpose()).eval();
    return model;
}

double liftMargin(const TeamDescription& team, const TeamModel& model) {
    double lift = 0.0;
    for (int i = 0; i < team.vehicle_count; ++i) lift += model.rotations[i](2, 2) * team.max_thrust;
    return lift / (model.mass * team.gravity);
}

}  // namespace rigidlift::control
