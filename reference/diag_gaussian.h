// Diagonal-Gaussian policies N(μ, diag(σ²)) (assumption (B2); Alg. 3 line 8, θ_t = (μ_t, σ_t)).
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace mnemo {

struct DiagGaussian {
  Eigen::VectorXd mean;  ///< μ
  Eigen::VectorXd std;   ///< σ, every entry finite and > 0

  Eigen::Index dim() const { return mean.size(); }
  // Throws InvalidArgument "<field>.mean" / "<field>.std" on empty, mismatched, non-finite or
  // non-positive entries.
  void Validate(std::string_view field = "gaussian") const;
};

// Throws unless a and b are valid and of one dimension.
void RequireSameDim(const DiagGaussian& a,
                    const DiagGaussian& b,
                    std::string_view field_a,
                    std::string_view field_b);

}  // namespace mnemo
