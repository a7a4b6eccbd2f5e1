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

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace helitrack
