#pragma once
// Fixed-size linear-algebra types used throughout helitrack. Fixed sizes keep every control step free of heap
// allocation.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace helitrack {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat2 = Eigen::Matrix2d;
using Mat3 = Eigen::Matrix3d;

// The same shapes over any scalar type: the model's equations are written once, for double and for the forward-mode
// AutoDiff scalar of its exact Jacobians (model/plant_jacobian.hpp).
template <typename Scalar>
using Vec2Of = Eigen::Matrix<Scalar, 2, 1>;
template <typename Scalar>
using Vec3Of = Eigen::Matrix<Scalar, 3, 1>;
template <typename Scalar>
using Vec4Of = Eigen::Matrix<Scalar, 4, 1>;
template <typename Scalar>
using Mat3Of = Eigen::Matrix<Scalar, 3, 3>;

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace helitrack
