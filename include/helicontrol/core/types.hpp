// Fixed-size Eigen aliases shared by the whole library.
//
// Every class and function of helicontrol is templated on the scalar `S`: `float` for firmware,
// `double` for simulation. Sizes are fixed at compile time, so nothing here allocates.
#pragma once

#include <Eigen/Core>

namespace helicontrol {

template <typename S> using Vec2 = Eigen::Matrix<S, 2, 1>;
template <typename S> using Vec3 = Eigen::Matrix<S, 3, 1>;
template <typename S> using Vec4 = Eigen::Matrix<S, 4, 1>;
template <typename S> using Vec6 = Eigen::Matrix<S, 6, 1>;
template <typename S> using Mat2 = Eigen::Matrix<S, 2, 2>;
template <typename S> using Mat3 = Eigen::Matrix<S, 3, 3>;
template <typename S> using Mat4 = Eigen::Matrix<S, 4, 4>;

}  // namespace helicontrol
