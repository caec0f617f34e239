#include "reference/diag_gaussian.h"

#include <string>

#include "core/errors.h"

namespace mnemo {

void DiagGaussian::Validate(std::string_view field) const {
  const std::string mean_field = std::string(field) + ".mean";
  const std::string std_field = std::string(field) + ".std";
  RequireNonEmpty(mean.size(), mean_field);
  // σ has one entry per coordinate of μ ((B2): Σ = diag(σ_1², …, σ_d²)).
  RequireSize(std.size(), mean.size(), std_field);
  RequireFinite(mean, mean_field);
  // σ_j finite and > 0, so that N(μ, diag σ²) has a density.
  RequireAllPositive(std, std_field);
}

void RequireSameDim(const DiagGaussian& a,
                    const DiagGaussian& b,
                    std::string_view field_a,
                    std::string_view field_b) {
  a.Validate(field_a);
  b.Validate(field_b);
  RequireSize(b.dim(), a.dim(), std::string(field_b) + ".mean");
}

}  // namespace mnemo
