#include "agents/nn/conv2d.h"

#include <string>

#include "agents/nn/layers.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

using Eigen::Index;

// The F × (B·positions) view of an output_size × B matrix (the same bytes).
MatrixMap PositionsView(const Conv2dShape& s, Eigen::Ref<Eigen::MatrixXf> y) {
  MNEMO_CHECK(y.outerStride() == y.rows()) << "conv2d: output must be contiguous";
  return {y.data(), s.filters, y.cols() * s.positions()};
}
ConstMatrixMap PositionsView(const Conv2dShape& s, const Eigen::Ref<const Eigen::MatrixXf>& y) {
  MNEMO_CHECK(y.outerStride() == y.rows()) << "conv2d: dL/dy must be contiguous";
  return {y.data(), s.filters, y.cols() * s.positions()};
}

void CheckPatches(const Conv2dShape& s, Index rows, Index cols, Index batch, Index stride) {
  MNEMO_CHECK(rows == s.patch_size() && cols == batch * s.positions() && stride == rows)
      << "conv2d: patches are " << rows << "×" << cols << ", expected " << s.patch_size() << "×"
      << batch * s.positions() << " contiguous";
}

}  // namespace

void Conv2dShape::Validate(std::string_view field) const {
  const std::string f(field);
  auto at_least = [&](int v, int lo, const char* member, const std::string& what) {
    if (v < lo)
      ThrowInvalid(f + "." + member, "must be >= " + what + " (got " + std::to_string(v) + ")");
  };
  at_least(channels, 1, "channels", "1");
  at_least(filters, 1, "filters", "1");
  at_least(kernel, 1, "kernel", "1");
  at_least(height, kernel, "height", "kernel = " + std::to_string(kernel));
  at_least(width, kernel, "width", "kernel = " + std::to_string(kernel));
}

void Im2Col(const Conv2dShape& s,
            const Eigen::Ref<const Eigen::MatrixXf>& x,
            Eigen::Ref<Eigen::MatrixXf> patches) {
  MNEMO_CHECK(x.rows() == s.input_size())
      << "conv2d: x has " << x.rows() << " rows, expected " << s.input_size();
  CheckPatches(s, patches.rows(), patches.cols(), x.cols(), patches.outerStride());
  const int C = s.channels, W = s.width, k = s.kernel, OH = s.out_height(), OW = s.out_width();
  for (Index b = 0; b < x.cols(); ++b) {
    const float* xb = x.col(b).data();
    for (int i = 0; i < OH; ++i)
      for (int j = 0; j < OW; ++j) {
        // column b·OH·OW + i·OW + j; row (c·k + u)·k + v holds x[c, i + u, j + v]
        float* p = patches.col(b * s.positions() + i * OW + j).data();
        for (int c = 0; c < C; ++c)
          for (int u = 0; u < k; ++u)
            for (int v = 0; v < k; ++v) *p++ = xb[((i + u) * W + (j + v)) * C + c];
      }
  }
}

void Col2Im(const Conv2dShape& s,
            const Eigen::Ref<const Eigen::MatrixXf>& dpatches,
            Eigen::Ref<Eigen::MatrixXf> dx) {
  MNEMO_CHECK(dx.rows() == s.input_size())
      << "conv2d: dx has " << dx.rows() << " rows, expected " << s.input_size();
  CheckPatches(s, dpatches.rows(), dpatches.cols(), dx.cols(), dpatches.outerStride());
  const int C = s.channels, W = s.width, k = s.kernel, OH = s.out_height(), OW = s.out_width();
  dx.setZero();
  for (Index b = 0; b < dx.cols(); ++b) {
    float* xb = dx.col(b).data();
    for (int i = 0; i < OH; ++i)
      for (int j = 0; j < OW; ++j) {
        // dL/dx[c, i + u, j + v] += dL/dP[(c·k + u)·k + v, b·OH·OW + i·OW + j]
        const float* p = dpatches.col(b * s.positions() + i * OW + j).data();
        for (int c = 0; c < C; ++c)
          for (int u = 0; u < k; ++u)
            for (int v = 0; v < k; ++v) xb[((i + u) * W + (j + v)) * C + c] += *p++;
      }
  }
}

void Conv2dForward(const Conv2dShape& s,
                   const Eigen::Ref<const Eigen::MatrixXf>& w,
                   const Eigen::Ref<const Eigen::VectorXf>& b,
                   const Eigen::Ref<const Eigen::MatrixXf>& x,
                   Eigen::Ref<Eigen::MatrixXf> patches,
                   Eigen::Ref<Eigen::MatrixXf> y,
                   GemmWorkspace& ws) {
  MNEMO_CHECK(w.rows() == s.filters && w.cols() == s.patch_size() && b.size() == s.filters)
      << "conv2d: W is " << w.rows() << "×" << w.cols() << " and b " << b.size() << ", expected "
      << s.filters << "×" << s.patch_size() << " and " << s.filters;
  MNEMO_CHECK(y.rows() == s.output_size() && y.cols() == x.cols())
      << "conv2d: y is " << y.rows() << "×" << y.cols() << ", expected " << s.output_size() << "×"
      << x.cols();
  Im2Col(s, x, patches);                                  // P = im2col(x)
  LinearForward(w, b, patches, PositionsView(s, y), ws);  // Z = W P + b 1ᵀ (Z ≡ y)
}

void Conv2dParamGrad(const Conv2dShape& s,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     const Eigen::Ref<const Eigen::MatrixXf>& patches,
                     const Eigen::Ref<const Eigen::VectorXf>& ones,
                     bool accumulate,
                     Eigen::Ref<Eigen::MatrixXf> dw,
                     Eigen::Ref<Eigen::VectorXf> db,
                     GemmWorkspace& ws) {
  MNEMO_CHECK(delta.rows() == s.output_size())
      << "conv2d: dL/dy has " << delta.rows() << " rows, expected " << s.output_size();
  CheckPatches(s, patches.rows(), patches.cols(), delta.cols(), patches.outerStride());
  MNEMO_CHECK(ones.size() == patches.cols())
      << "conv2d: ones has " << ones.size() << " entries, expected " << patches.cols();
  // dL/dW = δ Pᵀ, dL/db = δ 1, summed over every sample and output position
  LinearParamGrad(PositionsView(s, delta), patches, ones, accumulate, dw, db, ws);
}

void Conv2dInputGrad(const Conv2dShape& s,
                     const Eigen::Ref<const Eigen::MatrixXf>& w,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     Eigen::Ref<Eigen::MatrixXf> dpatches,
                     Eigen::Ref<Eigen::MatrixXf> dx,
                     GemmWorkspace& ws) {
  MNEMO_CHECK(delta.rows() == s.output_size() && dx.cols() == delta.cols())
      << "conv2d: dL/dy is " << delta.rows() << "×" << delta.cols() << ", expected "
      << s.output_size() << "×" << dx.cols();
  LinearInputGrad(w, PositionsView(s, delta), dpatches, ws);  // dL/dP = Wᵀ δ
  Col2Im(s, dpatches, dx);                                    // dL/dx = col2im(dL/dP)
}

}  // namespace mnemo::nn
