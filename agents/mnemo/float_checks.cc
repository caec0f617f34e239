#include "agents/mnemo/float_checks.h"

#include <fmt/format.h>

#include <cmath>

#include "agents/mnemo/gradient_memory.h"
#include "core/errors.h"

namespace mnemo::batched {

void RequireFiniteFloat(const Eigen::Ref<const Eigen::MatrixXf>& x, std::string_view field) {
  for (Eigen::Index c = 0; c < x.cols(); ++c)
    for (Eigen::Index r = 0; r < x.rows(); ++r)
      if (!std::isfinite(x(r, c)))
        ThrowInvalid(field, fmt::format("entry ({}, {}) must be finite (got {})", r, c,
                                        FormatNumber(x(r, c))));
}

void RequireColumnsFloat32Safe(const Eigen::Ref<const Eigen::MatrixXf>& x, std::string_view field) {
  RequireFiniteFloat(x, field);
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    double sq = 0.0;
    for (Eigen::Index r = 0; r < x.rows(); ++r)
      sq += static_cast<double>(x(r, c)) * static_cast<double>(x(r, c));
    if (!(sq <= kMaxSquaredNorm))
      ThrowInvalid(field, fmt::format("column {} has squared norm {} > {}, too large for float32; "
                                      "rescale",
                                      c, FormatNumber(sq), FormatNumber(kMaxSquaredNorm)));
  }
}

}  // namespace mnemo::batched
