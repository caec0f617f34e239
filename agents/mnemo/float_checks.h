// Input checks for float32 matrices of the batched Mnemo operators (core/errors.h's Require* take
// double matrices; converting would allocate). Each throws InvalidArgument("<field>: ...") naming
// the offending column and value.
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace mnemo::batched {

// Every entry finite.
void RequireFiniteFloat(const Eigen::Ref<const Eigen::MatrixXf>& x, std::string_view field);

// Every entry finite and every column's ‖x‖² (in double) at most kMaxSquaredNorm.
void RequireColumnsFloat32Safe(const Eigen::Ref<const Eigen::MatrixXf>& x, std::string_view field);

}  // namespace mnemo::batched
