#include "control/attitude_reference.hpp"

namespace rigidlift::control {

namespace {

// A scalar signal s(t) with its first two time derivatives at one instant.
// Arithmetic on these applies the product, quotient and chain rules, so a
// formula written once yields its value and exact derivatives.
struct Jet {
    double v = 0.0, d = 0.0, dd = 0.0;
};

Jet operator+(Jet a, Jet b) {
    return {a.v + b.v, a.d + b.d, a.dd + b.dd};
}
Jet operator-(Jet a, Jet b) {
    return {a.v - b.v, a.d - b.d, a.dd - b.dd};
}
Jet operator-(Jet a) {
    return {-a.v, -a.d, -a.dd};
}
Jet operator*(Jet a, Jet b) {
    return {a.v * b.v, a.d * b.v + a.v * b.d, a.dd * b.v + 2.0 * a.d * b.d + a.v * b.dd};
}
Jet operator*(double k, Jet a) {
    return {k * a.v, k * a.d, k * a.dd};
}
// 1/a: (1/a)' = -a'/a^2, (1/a)'' = -a''/a^2 + 2 a'^2/a^3.
Jet inverse(Jet a) {
    const double i = 1.0 / a.v;
    return {i, -a.d * i * i, (-a.dd + 2.0 * a.d * a.d * i) * i * i};
}
// s = sqrt(a): 2 s s' = a', 2 s'^2 + 2 s s'' = a''.
Jet sqrt(Jet a) {
    const double s = std::sqrt(a.v);
    const double sd = a.d / (2.0 * s);
    return {s, sd, (a.dd - 2.0 * sd * sd) / (2.0 * s)};
}

struct Jet3 {
    Jet x, y, z;
};

Jet3 scaled(const Jet3& a, Jet k) {
    return {a.x * k, a.y * k, a.z * k};
}
Jet norm(const Jet3& a) {
    return sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
}

Mat3 part(const Jet (&r)[3][3], int order) {
    Mat3 m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            m(i, j) = order == 0 ? r[i][j].v : (order == 1 ? r[i][j].d : r[i][j].dd);
    return m;
}

// Skew part of m, as a vector: vee((m - m^T) / 2).
Vec3 veeSkew(const Mat3& m) {
    return 0.5 * Vec3(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

AttitudeSetpoint level(double yaw, double yaw_rate, double yaw_acceleration) {
    AttitudeSetpoint s;
    s.rotation = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    s.angular_velocity = Vec3(0.0, 0.0, yaw_rate);
    s.angular_acceleration = Vec3(0.0, 0.0, yaw_acceleration);
    s.yaw = std::atan2(std::sin(yaw), std::cos(yaw));
    return s;
}

}  // namespace

bool attitudeReferenceParamsValid(const AttitudeReferenceParams& p) noexcept {
    return std::isfinite(p.max_tilt) && p.max_tilt > 0.0 && p.max_tilt < 0.5 * M_PI &&
           std::isfinite(p.min_force) && p.min_force > 0.0 && p.tilt_trim_rate >= 0.0 &&
           p.tilt_trim_rate <= kMaxTiltTrimRate;
}

AttitudeSetpoint attitudeSetpoint(const AttitudeReferenceParams& p,
                                  const AttitudeReferenceInput& in) noexcept {
    if (!in.force.allFinite() || !in.force_rate.allFinite() || !in.force_acceleration.allFinite() ||
        !std::isfinite(in.yaw) || !std::isfinite(in.yaw_rate) ||
        !std::isfinite(in.yaw_acceleration)) {
        AttitudeSetpoint s = std::isfinite(in.yaw) ? level(in.yaw, 0.0, 0.0) : AttitudeSetpoint{};
        s.fault = true;
        return s;
    }

    const Vec3& f = in.force;
    const double n = f.norm();
    const double h = f.head<2>().norm();
    if (n < p.min_force) {
        AttitudeSetpoint s = level(in.yaw, in.yaw_rate, in.yaw_acceleration);
        s.degenerate = true;
        return s;
    }

    const Jet3 force{{f.x(), in.force_rate.x(), in.force_acceleration.x()},
                     {f.y(), in.force_rate.y(), in.force_acceleration.y()},
                     {f.z(), in.force_rate.z(), in.force_acceleration.z()}};

    // The thrust direction b3 (R_d's third column) as a jet.
    Jet3 b3;
    const bool tilt_limited = f.z() < n * std::cos(p.max_tilt);
    if (!tilt_limited) {
        b3 = scaled(force, inverse(norm(force)));
    } else {
        if (h < p.min_force) {
            AttitudeSetpoint s = level(in.yaw, in.yaw_rate, in.yaw_acceleration);
            s.degenerate = true;
            s.tilt_limited = true;
            return s;
        }
        // Same heading as f_d's horizontal part, at max_tilt from world z.
        const Jet rho = sqrt(force.x * force.x + force.y * force.y);
        const Jet k = std::sin(p.max_tilt) * inverse(rho);
        b3 = {force.x * k, force.y * k, {std::cos(p.max_tilt), 0.0, 0.0}};
    }

    const double cy = std::cos(in.yaw), sy = std::sin(in.yaw);
    const double wd = in.yaw_rate, wdd = in.yaw_acceleration;
    const Jet spsi{sy, cy * wd, -sy * wd * wd + cy * wdd};
    const Jet cpsi{cy, -sy * wd, -cy * wd * wd - sy * wdd};

    // eq. 15's conditions (bracketed, see header), written with b3 = f_d/||f_d||:
    // sin(phi) = b1 s_psi - b2 c_psi; cos(phi) = sqrt(1 - sin^2) > 0 since
    // |sin(phi)| <= sin(tilt) < 1; tan(theta) = (b1 c_psi + b2 s_psi) / b3 and
    // (b1 c_psi + b2 s_psi)^2 + b3^2 = 1 - sin^2(phi) = cos^2(phi), so
    // sin(theta) = (b1 c_psi + b2 s_psi) / cos(phi), cos(theta) = b3 / cos(phi) > 0.
    const Jet sphi = b3.x * spsi - b3.y * cpsi;
    const Jet one{1.0, 0.0, 0.0};
    const Jet cphi = sqrt(one - sphi * sphi);
    const Jet inv_cphi = inverse(cphi);
    const Jet stheta = (b3.x * cpsi + b3.y * spsi) * inv_cphi;
    const Jet ctheta = b3.z * inv_cphi;

    // eq. 15.
    const Jet r[3][3] = {
        {cpsi * ctheta, -(spsi * cphi) + cpsi * stheta * sphi, spsi * sphi + cpsi * stheta * cphi},
        {spsi * ctheta, cpsi * cphi + spsi * stheta * sphi, -(cpsi * sphi) + spsi * stheta * cphi},
        {-stheta, ctheta * sphi, ctheta * cphi}};
    const Mat3 rd = part(r, 0), rd_dot = part(r, 1), rd_ddot = part(r, 2);

    AttitudeSetpoint s;
    s.rotation = rd;
    // R^T R' is skew up to round-off; its skew part is Omega^x.
    s.angular_velocity = veeSkew(rd.transpose() * rd_dot);
    // R^T R'' = Omega^x Omega^x + Omega'^x; the first term is symmetric.
    s.angular_acceleration = veeSkew(rd.transpose() * rd_ddot);
    s.roll = std::atan2(sphi.v, cphi.v);
    s.pitch = std::atan2(stheta.v, ctheta.v);
    s.yaw = std::atan2(sy, cy);
    s.tilt_limited = tilt_limited;
    return s;
}

}  // namespace rigidlift::control
