#include "agents/mappo/networks.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <string>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/init.h"
#include "agents/nn/layer_norm.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kMappoNetworksMagic[] = "MNEMO-MN";
constexpr std::uint32_t kMappoNetworksVersion = 1;

using Eigen::Index;

}  // namespace

void MappoNetOptions::Validate(std::string_view field) const {
  const std::string f(field);
  auto at_least_one = [&](int v, const char* member) {
    if (v < 1) ThrowInvalid(f + "." + member, fmt::format("must be >= 1 (got {})", v));
  };
  at_least_one(input_dim, "input_dim");
  at_least_one(hidden_size, "hidden_size");
  at_least_one(hidden_layers, "hidden_layers");
  at_least_one(output_dim, "output_dim");
}

double ActivationGain(nn::Activation a) {
  switch (a) {
    case nn::Activation::kTanh:
      return 5.0 / 3.0;  // torch.nn.init.calculate_gain("tanh")
    case nn::Activation::kRelu:
      return std::sqrt(2.0);  // calculate_gain("relu")
    case nn::Activation::kLeakyRelu:
      return std::sqrt(2.0 / (1.0 + 0.01 * 0.01));  // calculate_gain("leaky_relu", 0.01)
    case nn::Activation::kIdentity:
      return 1.0;
  }
  return 1.0;
}

MappoNet::MappoNet(MappoNetOptions options) : options_((options.Validate(), std::move(options))) {
  Index n = 0;
  const int in = options_.input_dim, h = options_.hidden_size;
  if (options_.feature_norm) {
    fn_gamma_ = n;
    fn_beta_ = n + in;
    n += 2 * in;
  }
  for (int l = 0; l < options_.hidden_layers; ++l) {
    Block b;
    b.in = l == 0 ? in : h;
    b.out = h;
    b.w = n;
    n += Index{b.out} * b.in;
    b.b = n;
    n += b.out;
    b.gamma = n;
    n += b.out;
    b.beta = n;
    n += b.out;
    blocks_.push_back(b);
  }
  head_w_ = n;
  n += Index{options_.output_dim} * h;
  head_b_ = n;
  n += options_.output_dim;
  params_.setZero(n);
  grads_.setZero(n);
  // LayerNorms start at γ = 1, β = 0 even before InitOrthogonal.
  if (options_.feature_norm) params_.segment(fn_gamma_, in).setOnes();
  for (const Block& b : blocks_) params_.segment(b.gamma, b.out).setOnes();
  act_.resize(blocks_.size());
  hat_.resize(blocks_.size());
  r_.resize(blocks_.size());
  y_.resize(blocks_.size());
}

void MappoNet::InitOrthogonal(double hidden_gain, double output_gain, Rng& rng) {
  RequireNonNegative(hidden_gain, "mappo.network.hidden_gain");
  RequireNonNegative(output_gain, "mappo.network.output_gain");
  const int in = options_.input_dim;
  if (options_.feature_norm)
    nn::LayerNormInit(params_.segment(fn_gamma_, in), params_.segment(fn_beta_, in));
  for (const Block& b : blocks_) {
    nn::InitOrthogonal(P(b.w, b.out, b.in), hidden_gain, rng);  // orthogonal, gain per activation
    params_.segment(b.b, b.out).setZero();                      // bias 0
    nn::LayerNormInit(params_.segment(b.gamma, b.out), params_.segment(b.beta, b.out));
  }
  nn::InitOrthogonal(P(head_w_, options_.output_dim, options_.hidden_size), output_gain, rng);
  params_.segment(head_b_, options_.output_dim).setZero();
}

void MappoNet::EnsureCapacity(Index batch) {
  if (batch <= capacity_) return;
  const int in = options_.input_dim, h = options_.hidden_size;
  in_.resize(Index{in} * batch);
  in_hat_.resize(Index{in} * batch);
  in_r_.resize(batch);
  for (std::size_t l = 0; l < blocks_.size(); ++l) {
    act_[l].resize(Index{h} * batch);
    hat_[l].resize(Index{h} * batch);
    r_[l].resize(batch);
    y_[l].resize(Index{h} * batch);
  }
  out_.resize(Index{options_.output_dim} * batch);
  delta_.resize(Index{std::max(h, in)} * batch);
  delta2_.resize(Index{std::max(h, in)} * batch);
  ones_.setOnes(batch);
  capacity_ = batch;
}

nn::ConstMatrixMap MappoNet::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x) {
  const int in = options_.input_dim, h = options_.hidden_size;
  if (x.rows() != in || x.cols() < 1)
    ThrowInvalid("mappo.network.input",
                 fmt::format("shape {}x{}, expected {}xB, B >= 1", x.rows(), x.cols(), in));
  const Index b = x.cols();
  EnsureCapacity(b);
  batch_ = b;
  // x₀ = LayerNorm(x) (feature normalisation), or x itself
  nn::MatrixMap x0 = View(in_, in, b);
  if (options_.feature_norm) {
    nn::LayerNormForward(x, params_.segment(fn_gamma_, in), params_.segment(fn_beta_, in),
                         nn::kLayerNormEps, View(in_hat_, in, b), in_r_.head(b), x0);
  } else {
    x0 = x;
  }
  for (std::size_t l = 0; l < blocks_.size(); ++l) {
    const Block& k = blocks_[l];
    const nn::ConstMatrixMap prev =
        l == 0 ? nn::ConstMatrixMap(in_.data(), in, b) : nn::ConstMatrixMap(y_[l - 1].data(), h, b);
    nn::MatrixMap a = View(act_[l], h, b);
    nn::LinearForward(P(k.w, k.out, k.in), params_.segment(k.b, k.out), prev, a, gemm_);  // z
    nn::ActivateInPlace(options_.activation, a);                                          // act(z)
    nn::LayerNormForward(a, params_.segment(k.gamma, h), params_.segment(k.beta, h),
                         nn::kLayerNormEps, View(hat_[l], h, b), r_[l].head(b),
                         View(y_[l], h, b));  // LayerNorm(act(z))
  }
  nn::MatrixMap y = View(out_, options_.output_dim, b);
  nn::LinearForward(P(head_w_, options_.output_dim, h),
                    params_.segment(head_b_, options_.output_dim),
                    nn::ConstMatrixMap(y_.back().data(), h, b), y, gemm_);  // head
  return output();
}

void MappoNet::Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy) {
  const int in = options_.input_dim, h = options_.hidden_size, out = options_.output_dim;
  const Index b = batch_;
  MNEMO_CHECK(b >= 1 && dy.rows() == out && dy.cols() == b);
  const auto ones = ones_.head(b);
  // head: dW = δ yᵀ, db = δ 1, dy_L = Wᵀ δ
  nn::ConstMatrixMap top(y_.back().data(), h, b);
  nn::LinearParamGrad(dy, top, ones, false, G(head_w_, out, h), grads_.segment(head_b_, out),
                      gemm_);
  float* g_data = delta_.data();  // dL/d(block output), then dL/dz, of the current block
  float* spare = delta2_.data();
  nn::LinearInputGrad(P(head_w_, out, h), dy, nn::MatrixMap(g_data, h, b), gemm_);
  for (std::size_t li = blocks_.size(); li-- > 0;) {
    const Block& k = blocks_[li];
    nn::MatrixMap g(g_data, h, b);
    // LayerNorm backward (in place: g ← dL/d act), then the activation's (g ← dL/dz)
    nn::LayerNormBackward(g, View(hat_[li], h, b), r_[li].head(b), params_.segment(k.gamma, h),
                          false, grads_.segment(k.gamma, h), grads_.segment(k.beta, h), g);
    nn::ActivationBackwardInPlace(options_.activation, View(act_[li], h, b), g);
    const nn::ConstMatrixMap prev = li == 0 ? nn::ConstMatrixMap(in_.data(), in, b)
                                            : nn::ConstMatrixMap(y_[li - 1].data(), h, b);
    nn::LinearParamGrad(g, prev, ones, false, G(k.w, k.out, k.in), grads_.segment(k.b, k.out),
                        gemm_);
    if (li == 0 && !options_.feature_norm) break;  // dL/dx is not needed
    nn::MatrixMap gx(spare, k.in, b);
    nn::LinearInputGrad(P(k.w, k.out, k.in), g, gx, gemm_);  // dL/d(block input) = Wᵀ δ
    if (li == 0) {
      // the feature norm's γ, β (dL/dx itself is not needed: written over gx)
      nn::LayerNormBackward(gx, View(in_hat_, in, b), in_r_.head(b), params_.segment(fn_gamma_, in),
                            false, grads_.segment(fn_gamma_, in), grads_.segment(fn_beta_, in), gx);
    } else {
      std::swap(g_data, spare);
    }
  }
}

void MappoNet::Save(std::ostream& out) const {
  WriteRecordTag(out, kMappoNetworksMagic, kMappoNetworksVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(options_.input_dim));
  w.U32(static_cast<std::uint32_t>(options_.hidden_size));
  w.U32(static_cast<std::uint32_t>(options_.hidden_layers));
  w.U32(static_cast<std::uint32_t>(options_.output_dim));
  w.U32(static_cast<std::uint32_t>(options_.activation));
  w.U32(options_.feature_norm ? 1u : 0u);
  w.U64(static_cast<std::uint64_t>(params_.size()));
  w.F32s(params_.data(), static_cast<std::size_t>(params_.size()));
}

void MappoNet::Load(std::istream& in) {
  ReadRecordTag(in, kMappoNetworksMagic, kMappoNetworksVersion, "mappo.network");
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(options_.input_dim), "mappo.network.input_dim", "network");
  r.ExpectU32(static_cast<std::uint32_t>(options_.hidden_size), "mappo.network.hidden_size",
              "network");
  r.ExpectU32(static_cast<std::uint32_t>(options_.hidden_layers), "mappo.network.hidden_layers",
              "network");
  r.ExpectU32(static_cast<std::uint32_t>(options_.output_dim), "mappo.network.output_dim",
              "network");
  r.ExpectU32(static_cast<std::uint32_t>(options_.activation), "mappo.network.activation",
              "network");
  r.ExpectU32(options_.feature_norm ? 1u : 0u, "mappo.network.feature_norm", "network");
  r.ExpectU64(static_cast<std::uint64_t>(params_.size()), "mappo.network.num_params", "network");
  Eigen::VectorXf p(params_.size());
  r.F32s(p.data(), static_cast<std::size_t>(p.size()), "mappo.network.params");
  params_ = std::move(p);
}

}  // namespace mnemo::agents
