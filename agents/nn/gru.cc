#include "agents/nn/gru.h"

#include <string>

#include "agents/nn/elementwise.h"
#include "agents/nn/init.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

using Index = Eigen::Index;

// σ(a) = ½ + ½ tanh(a/2) in place over n contiguous floats: the vectorised tanh of elementwise.h
// (within 4 ulp) instead of a scalar exp per entry.
void SigmoidInPlace(float* a, Index n) {
  for (Index k = 0; k < n; ++k) a[k] *= 0.5f;  // a/2
  elementwise::Tanh(a, static_cast<std::size_t>(n));
  for (Index k = 0; k < n; ++k) a[k] = 0.5f + 0.5f * a[k];  // ½ + ½ tanh(a/2)
}

}  // namespace

void GruOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (input_dim < 1)
    ThrowInvalid(f + ".input_dim", "must be >= 1 (got " + std::to_string(input_dim) + ")");
  if (hidden_dim < 1)
    ThrowInvalid(f + ".hidden_dim", "must be >= 1 (got " + std::to_string(hidden_dim) + ")");
}

Gru::Gru(GruOptions options) : options_(options) {
  options_.Validate();
  const Index h3 = Index{3} * hidden_dim();
  whh_offset_ = h3 * input_dim();                 // after weight_ih (3H × in)
  bih_offset_ = whh_offset_ + h3 * hidden_dim();  // after weight_hh (3H × H)
  bhh_offset_ = bih_offset_ + h3;                 // after bias_ih (3H)
  params_ = Eigen::VectorXf::Zero(bhh_offset_ + h3);
  grads_ = Eigen::VectorXf::Zero(params_.size());
}

void Gru::EnsureCapacity(Index steps, Index batch) {
  const Index h = hidden_dim();
  const Index columns = steps * batch;
  if (columns > capacity_) {
    capacity_ = columns;
    x_.resize(Index{input_dim()} * columns);
    masks_.resize(columns);
    gates_.resize(3 * h * columns);
    hn_.resize(h * columns);
    hm_.resize(h * columns);
    out_.resize(h * columns);
    dgi_.resize(3 * h * columns);
    dgh_.resize(3 * h * columns);
    dx_.resize(Index{input_dim()} * columns);
    ones_ = Eigen::VectorXf::Ones(columns);
  }
  if (batch > batch_capacity_) {
    batch_capacity_ = batch;
    gh_.resize(3 * h * batch);
    dh_.resize(h * batch);
    dhm_.resize(h * batch);
  }
}

ConstMatrixMap Gru::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                            const Eigen::Ref<const Eigen::MatrixXf>& h0,
                            const Eigen::Ref<const Eigen::MatrixXf>& masks) {
  const Index h = hidden_dim();
  const Index h3 = 3 * h;
  const Index b_rows = h0.cols();
  MNEMO_CHECK(b_rows >= 1 && h0.rows() == h) << "Gru::Forward: h0 is " << h0.rows() << "×"
                                             << h0.cols() << ", expected " << h << "×B with B >= 1";
  MNEMO_CHECK(x.rows() == input_dim() && x.cols() >= b_rows && x.cols() % b_rows == 0)
      << "Gru::Forward: x is " << x.rows() << "×" << x.cols() << ", expected " << input_dim()
      << "×(T·" << b_rows << ") with T >= 1";
  const Index steps = x.cols() / b_rows;
  MNEMO_CHECK(masks.rows() == steps && masks.cols() == b_rows)
      << "Gru::Forward: masks are " << masks.rows() << "×" << masks.cols() << ", expected " << steps
      << "×" << b_rows << " (T×B)";
  // h0 first, into its own buffer: h0 may be final_state() of the previous call, a view into out_,
  // which EnsureCapacity may reallocate and step 0 overwrites.
  if (h0_.size() < h * b_rows) h0_.resize(h * b_rows);
  MatrixMap(h0_.data(), h, b_rows) = h0;
  EnsureCapacity(steps, b_rows);
  steps_ = steps;
  batch_ = b_rows;
  const Index columns = steps * b_rows;

  MatrixMap xs(x_.data(), input_dim(), columns);
  xs = x;  // kept for dL/dW_ih = δ_i xᵀ
  for (Index t = 0; t < steps; ++t)
    for (Index b = 0; b < b_rows; ++b) masks_[t * b_rows + b] = masks(t, b);
  // gates ← W_i x + b_i for every step at once (rows r | z | n); the gates overwrite it below
  LinearForward(weight_ih(), bias_ih(), xs, MatrixMap(gates_.data(), h3, columns), gemm_);

  for (Index t = 0; t < steps; ++t) {
    const Index col0 = t * b_rows;  // first column of step t
    float* hm = hm_.data() + col0 * h;
    // h = m_t ⊙ h_{t−1} (h_{−1} = h0): the mask is applied before the step
    for (Index b = 0; b < b_rows; ++b) {
      const float m = masks_[col0 + b];
      const float* prev = t == 0 ? h0_.data() + b * h : out_.data() + (col0 - b_rows + b) * h;
      for (Index i = 0; i < h; ++i) hm[b * h + i] = m * prev[i];
    }
    // gh = W_hh h + b_hh (rows r | z | n)
    MatrixMap gh(gh_.data(), h3, b_rows);
    LinearForward(weight_hh(), bias_hh(), ConstMatrixMap(hm, h, b_rows), gh, gemm_);
    for (Index b = 0; b < b_rows; ++b) {
      float* g = gates_.data() + (col0 + b) * h3;
      const float* ghb = gh_.data() + b * h3;
      float* hn = hn_.data() + (col0 + b) * h;
      const float* hmb = hm + b * h;
      float* out = out_.data() + (col0 + b) * h;
      for (Index k = 0; k < 2 * h; ++k) g[k] += ghb[k];  // a_r, a_z = W_i x + b_i + W_h h + b_h
      SigmoidInPlace(g, 2 * h);                          // r = σ(a_r), z = σ(a_z)
      const float* r = g;
      const float* z = g + h;
      float* n = g + 2 * h;
      for (Index i = 0; i < h; ++i) {
        hn[i] = ghb[2 * h + i];  // W_hn h + b_hn (kept for dL/dr)
        n[i] += r[i] * hn[i];    // a_n = W_in x + b_in + r ⊙ (W_hn h + b_hn)
      }
      elementwise::Tanh(n, static_cast<std::size_t>(h));  // n = tanh(a_n)
      for (Index i = 0; i < h; ++i)
        out[i] = (1.0f - z[i]) * n[i] + z[i] * hmb[i];  // h_t = (1 − z) ⊙ n + z ⊙ h
    }
  }
  return output();
}

void Gru::Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                   const Eigen::Ref<const Eigen::MatrixXf>& dh_final,
                   ParamGrad param_grad,
                   bool want_input_grad) {
  MNEMO_CHECK(steps_ >= 1) << "Gru::Backward before Forward";
  const Index h = hidden_dim();
  const Index h3 = 3 * h;
  const Index b_rows = batch_;
  const Index columns = steps_ * b_rows;
  MNEMO_CHECK(dy.rows() == h && dy.cols() == columns)
      << "Gru::Backward: dy is " << dy.rows() << "×" << dy.cols() << ", expected " << h << "×"
      << columns;
  MNEMO_CHECK(dh_final.cols() == 0 || (dh_final.rows() == h && dh_final.cols() == b_rows))
      << "Gru::Backward: dh_final is " << dh_final.rows() << "×" << dh_final.cols() << ", expected "
      << h << "×" << b_rows << " or no columns";

  MatrixMap dh(dh_.data(), h, b_rows);  // dL/dh_t, carried backwards
  if (dh_final.cols() == 0) {
    dh.setZero();
  } else {
    dh = dh_final;
  }
  MatrixMap dhm(dhm_.data(), h, b_rows);
  for (Index t = steps_ - 1; t >= 0; --t) {
    const Index col0 = t * b_rows;
    dh += dy.middleCols(col0, b_rows);  // dL/dh_t: the output's own gradient plus the future's
    for (Index b = 0; b < b_rows; ++b) {
      const float* g = gates_.data() + (col0 + b) * h3;
      const float* r = g;
      const float* z = g + h;
      const float* n = g + 2 * h;
      const float* hn = hn_.data() + (col0 + b) * h;
      const float* hm = hm_.data() + (col0 + b) * h;
      const float* d = dh_.data() + b * h;
      float* di = dgi_.data() + (col0 + b) * h3;
      float* dg = dgh_.data() + (col0 + b) * h3;
      float* dhmb = dhm_.data() + b * h;
      for (Index i = 0; i < h; ++i) {
        const float dn = d[i] * (1.0f - z[i]);         // ∂h_t/∂n = 1 − z
        const float dz = d[i] * (hm[i] - n[i]);        // ∂h_t/∂z = h − n
        const float da_n = dn * (1.0f - n[i] * n[i]);  // tanh' = 1 − n²
        const float dr = da_n * hn[i];                 // ∂a_n/∂r = W_hn h + b_hn
        const float da_r = dr * r[i] * (1.0f - r[i]);  // σ' = r (1 − r)
        const float da_z = dz * z[i] * (1.0f - z[i]);  // σ' = z (1 − z)
        di[i] = da_r;                                  // dL/d(W_ir x + b_ir)
        di[h + i] = da_z;                              // dL/d(W_iz x + b_iz)
        di[2 * h + i] = da_n;                          // dL/d(W_in x + b_in)
        dg[i] = da_r;                                  // dL/d(W_hr h + b_hr)
        dg[h + i] = da_z;                              // dL/d(W_hz h + b_hz)
        dg[2 * h + i] = da_n * r[i];                   // dL/d(W_hn h + b_hn) = da_n ⊙ r
        dhmb[i] = d[i] * z[i];                         // ∂h_t/∂h = z (the direct path)
      }
    }
    // dL/dh = z ⊙ dL/dh_t + W_hhᵀ δ_h (δ_h = dgh of step t)
    Gemm(Trans::kYes, Trans::kNo, weight_hh(), ConstMatrixMap(dgh_.data() + col0 * h3, h3, b_rows),
         1.0f, dhm, gemm_);
    // dL/dh_{t−1} = m_t ⊙ dL/dh (h = m_t ⊙ h_{t−1}); at t = 0 this is dL/dh0
    for (Index b = 0; b < b_rows; ++b) {
      const float m = masks_[col0 + b];
      for (Index i = 0; i < h; ++i) dh_[b * h + i] = m * dhm_[b * h + i];
    }
  }

  const ConstMatrixMap dgi(dgi_.data(), h3, columns);
  if (param_grad != ParamGrad::kSkip) {
    const bool accumulate = param_grad == ParamGrad::kAccumulate;
    const auto ones = ones_.head(columns);
    // dL/dW_ih = Σ_t δ_i,t x_tᵀ, dL/db_ih = Σ_t δ_i,t; the same for W_hh with h = m_t ⊙ h_{t−1}
    LinearParamGrad(dgi, ConstMatrixMap(x_.data(), input_dim(), columns), ones, accumulate,
                    weight_ih_grad(), bias_ih_grad(), gemm_);
    LinearParamGrad(ConstMatrixMap(dgh_.data(), h3, columns),
                    ConstMatrixMap(hm_.data(), h, columns), ones, accumulate, weight_hh_grad(),
                    bias_hh_grad(), gemm_);
  }
  if (want_input_grad)  // dL/dx_t = W_ihᵀ δ_i,t
    LinearInputGrad(weight_ih(), dgi, MatrixMap(dx_.data(), input_dim(), columns), gemm_);
}

void InitGruOrthogonal(Gru& gru, Rng& rng) {
  InitOrthogonal(gru.weight_ih(), 1.0, rng);  // one orthogonal 3H × in matrix, gain 1
  InitOrthogonal(gru.weight_hh(), 1.0, rng);  // one orthogonal 3H × H matrix, gain 1
  gru.bias_ih().setZero();
  gru.bias_hh().setZero();
}

}  // namespace mnemo::nn
