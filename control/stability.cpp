#include "control/stability.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace rigidlift::control {

std::array<AxisPoles, 3> positionPoles(const Vec3& kp, const Vec3& ki, const Vec3& kd,
                                       double mass) {
    std::array<AxisPoles, 3> out{};
    for (int axis = 0; axis < 3; ++axis) {
        Mat3 a;
        a << 0, 1, 0, 0, 0, 1, -ki(axis) / mass, -(kp(axis) + ki(axis)) / mass, -kd(axis) / mass;
        Eigen::EigenSolver<Mat3> eig(a, false);
        for (int k = 0; k < 3; ++k) out[axis][k] = eig.eigenvalues()(k);
        std::sort(out[axis].begin(), out[axis].end(),
                  [](const std::complex<double>& p, const std::complex<double>& q) {
                      return p.real() != q.real() ? p.real() < q.real() : p.imag() < q.imag();
                  });
    }
    return out;
}

std::array<AxisPoles, 3> sampledPositionPoles(const Vec3& kp, const Vec3& ki, const Vec3& kd,
                                              double mass, double dt) {
    std::array<AxisPoles, 3> out{};
    const double t = dt;
    Mat3 f;
    f << 1, t, t * t / 2, 0, 1, t, 0, 0, 1;
    const Vec3 g(t * t * t / 6, t * t / 2, t);
    for (int axis = 0; axis < 3; ++axis) {
        const Eigen::RowVector3d k(ki(axis) / mass, (kp(axis) + ki(axis)) / mass, kd(axis) / mass);
        Eigen::EigenSolver<Mat3> eig(Mat3(f - g * k), false);
        for (int j = 0; j < 3; ++j) out[axis][j] = eig.eigenvalues()(j);
        std::sort(out[axis].begin(), out[axis].end(),
                  [](const std::complex<double>& p, const std::complex<double>& q) {
                      return std::abs(p) < std::abs(q);
                  });
    }
    return out;
}

std::array<std::array<std::complex<double>, 2>, 3> attitudeLinearPoles(double k_r, double k_omega,
                                                                       const Mat3& inertia) {
    const Vec3 lambda = Eigen::SelfAdjointEigenSolver<Mat3>(inertia).eigenvalues();
    std::array<std::array<std::complex<double>, 2>, 3> out{};
    for (int k = 0; k < 3; ++k) {
        // lambda s^2 + k_Omega s + 2 k_R = 0
        const double a = lambda(k), b = k_omega, c = 2.0 * k_r;
        const std::complex<double> root = std::sqrt(std::complex<double>(b * b - 4 * a * c, 0.0));
        out[k][0] = (-b - root) / (2 * a);
        out[k][1] = (-b + root) / (2 * a);
    }
    return out;
}

namespace {
// J' = S^(-1/2) J S^(-1/2): the inertia whose scalar-gain loop has the poles of
// J with eq. 19's feedback scaled by S = diag(axis_scale) (stability.hpp).
Mat3 scaledInertia(const Mat3& inertia, const Vec3& axis_scale) {
    const Vec3 inv_sqrt = axis_scale.cwiseSqrt().cwiseInverse();
    return inv_sqrt.asDiagonal() * inertia * inv_sqrt.asDiagonal();
}
}  // namespace

std::array<std::array<std::complex<double>, 2>, 3> attitudeLinearPoles(double k_r, double k_omega,
                                                                       const Mat3& inertia,
                                                                       const Vec3& axis_scale) {
    return attitudeLinearPoles(k_r, k_omega, scaledInertia(inertia, axis_scale));
}

std::array<std::array<std::complex<double>, 2>, 3> sampledAttitudePoles(double k_r, double k_omega,
                                                                        const Mat3& inertia,
                                                                        const Vec3& axis_scale,
                                                                        double dt) {
    const Vec3 lambda =
        Eigen::SelfAdjointEigenSolver<Mat3>(scaledInertia(inertia, axis_scale)).eigenvalues();
    std::array<std::array<std::complex<double>, 2>, 3> out{};
    for (int k = 0; k < 3; ++k) {
        // F - G K = [1 - dt^2 k_R / lambda, dt - dt^2 k_Omega / (2 lambda);
        //            -2 dt k_R / lambda,    1 - dt k_Omega / lambda]
        const double a = lambda(k);
        const double m00 = 1.0 - dt * dt * k_r / a, m01 = dt - dt * dt * k_omega / (2.0 * a);
        const double m10 = -2.0 * dt * k_r / a, m11 = 1.0 - dt * k_omega / a;
        const double trace = m00 + m11, det = m00 * m11 - m01 * m10;
        const std::complex<double> root =
            std::sqrt(std::complex<double>(trace * trace - 4.0 * det, 0.0));
        out[k][0] = (trace - root) / 2.0;
        out[k][1] = (trace + root) / 2.0;
    }
    return out;
}

}  // namespace rigidlift::control
