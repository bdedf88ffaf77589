#include "linear_algebra.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <unsupported/Eigen/MatrixFunctions>

namespace rigidlift::test {

control::Mat3 matrixExponential(const control::Mat3& a) {
    return a.exp();
}

Eigen::Vector3cd eigenvalues(const control::Mat3& a) {
    return Eigen::EigenSolver<control::Mat3>(a, false).eigenvalues();
}

control::Vec3 symmetricEigenvalues(const control::Mat3& a) {
    return Eigen::SelfAdjointEigenSolver<control::Mat3>(a, Eigen::EigenvaluesOnly).eigenvalues();
}

double smallestSymmetricEigenvalue(const Eigen::Matrix2d& a) {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(a, Eigen::EigenvaluesOnly)
        .eigenvalues()(0);
}

Eigen::MatrixXd nullSpace(const Eigen::MatrixXd& a) {
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
    return svd.matrixV().rightCols(a.cols() - a.rows());
}

}  // namespace rigidlift::test
