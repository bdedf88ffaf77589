// Eigen's heavier decompositions, the control tests' reference computations,
// instantiated once in linear_algebra.cpp rather than in every test file that
// checks a pole or a null space. Under the sanitizers at -O1 each of these
// instantiations cost 30 to 50 s of build (EigenSolver<Matrix3d> 48 s,
// MatrixExponential 30 s, measured with g++ 12 here); linear_algebra.cpp is
// built at -O0 under the sanitizers (tests/CMakeLists.txt): it is Eigen's
// code, not ours, and it only computes the tests' expected values.
#pragma once

#include <Eigen/Core>

#include "control/math.hpp"

namespace rigidlift::test {

// exp(A), Eigen's scaling-and-squaring Pade (unsupported/MatrixFunctions).
control::Mat3 matrixExponential(const control::Mat3& a);
// The (complex) eigenvalues of a general 3 x 3 matrix.
Eigen::Vector3cd eigenvalues(const control::Mat3& a);
// The eigenvalues of a symmetric matrix, ascending.
control::Vec3 symmetricEigenvalues(const control::Mat3& a);
double smallestSymmetricEigenvalue(const Eigen::Matrix2d& a);
// An orthonormal basis of the null space of a (rows < cols, full row rank),
// as columns: the last cols - rows right singular vectors.
Eigen::MatrixXd nullSpace(const Eigen::MatrixXd& a);

}  // namespace rigidlift::test
