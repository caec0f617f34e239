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
constexpr std::uint32_t kMappoNetworksVersion = 2;  // v2: the recurrent flag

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
  if (options_.recurrent) {
    gru_net_.emplace(nn::GruOptions{h, h});  // rnn.rnn: GRU(h → h)
    gru_ = n;
    n += gru_net_->num_params();
    rn_gamma_ = n;  // rnn.norm
    rn_beta_ = n + h;
    n += 2 * h;
    no_dh_.resize(h, 0);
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
  if (options_.recurrent) params_.segment(rn_gamma_, h).setOnes();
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
  if (options_.recurrent) {  // rnn.rnn (weight_ih, then weight_hh; biases 0), rnn.norm
    nn::InitGruOrthogonal(*gru_net_, rng);
    params_.segment(gru_, gru_net_->num_params()) = gru_net_->params();
    const int h = options_.hidden_size;
    nn::LayerNormInit(params_.segment(rn_gamma_, h), params_.segment(rn_beta_, h));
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
  if (options_.recurrent) {
    rn_hat_.resize(Index{h} * batch);
    rn_r_.resize(batch);
    rn_y_.resize(Index{h} * batch);
  }
  out_.resize(Index{options_.output_dim} * batch);
  delta_.resize(Index{std::max(h, in)} * batch);
  delta2_.resize(Index{std::max(h, in)} * batch);
  ones_.setOnes(batch);
  capacity_ = batch;
}

void MappoNet::ForwardBase(const Eigen::Ref<const Eigen::MatrixXf>& x) {
  const int in = options_.input_dim, h = options_.hidden_size;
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
}

nn::ConstMatrixMap MappoNet::ForwardHead(const float* top) {
  const int h = options_.hidden_size;
  nn::MatrixMap y = View(out_, options_.output_dim, batch_);
  nn::LinearForward(P(head_w_, options_.output_dim, h),
                    params_.segment(head_b_, options_.output_dim),
                    nn::ConstMatrixMap(top, h, batch_), y, gemm_);  // head
  return output();
}

nn::ConstMatrixMap MappoNet::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x) {
  const int in = options_.input_dim;
  if (options_.recurrent)
    ThrowInvalid("mappo.network.recurrent",
                 "a recurrent network needs hidden states and masks: Forward(x, h0, masks)");
  if (x.rows() != in || x.cols() < 1)
    ThrowInvalid("mappo.network.input",
                 fmt::format("shape {}x{}, expected {}xB, B >= 1", x.rows(), x.cols(), in));
  ForwardBase(x);
  return ForwardHead(y_.back().data());
}

nn::ConstMatrixMap MappoNet::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                                     const Eigen::Ref<const Eigen::MatrixXf>& h0,
                                     const Eigen::Ref<const Eigen::MatrixXf>& masks) {
  const int in = options_.input_dim, h = options_.hidden_size;
  if (!options_.recurrent)
    ThrowInvalid("mappo.network.recurrent",
                 "an MLP network takes no hidden states: Forward(x) (got Forward(x, h0, masks))");
  const Index rows = h0.cols();
  if (x.rows() != in || rows < 1 || h0.rows() != h || x.cols() < rows || x.cols() % rows != 0 ||
      masks.rows() != x.cols() / rows || masks.cols() != rows)
    ThrowInvalid(
        "mappo.network.input",
        fmt::format("x {}x{}, h0 {}x{}, masks {}x{}; expected x {}x(T·B), h0 {}xB, "
                    "masks TxB, B >= 1",
                    x.rows(), x.cols(), h0.rows(), h0.cols(), masks.rows(), masks.cols(), in, h));
  ForwardBase(x);
  const Index b = batch_;
  gru_net_->params() = params_.segment(gru_, gru_net_->num_params());  // the copy (see the top)
  const nn::ConstMatrixMap g =
      gru_net_->Forward(nn::ConstMatrixMap(y_.back().data(), h, b), h0, masks);
  nn::LayerNormForward(g, params_.segment(rn_gamma_, h), params_.segment(rn_beta_, h),
                       nn::kLayerNormEps, View(rn_hat_, h, b), rn_r_.head(b),
                       View(rn_y_, h, b));  // rnn.norm on the output features
  return ForwardHead(rn_y_.data());
}

nn::ConstMatrixMap MappoNet::final_state() const {
  MNEMO_CHECK(options_.recurrent);
  return gru_net_->final_state();
}

void MappoNet::Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy) {
  const int in = options_.input_dim, h = options_.hidden_size, out = options_.output_dim;
  const Index b = batch_;
  MNEMO_CHECK(b >= 1 && dy.rows() == out && dy.cols() == b);
  const auto ones = ones_.head(b);
  // head: dW = δ yᵀ, db = δ 1, dy_L = Wᵀ δ
  nn::ConstMatrixMap top(options_.recurrent ? rn_y_.data() : y_.back().data(), h, b);
  nn::LinearParamGrad(dy, top, ones, false, G(head_w_, out, h), grads_.segment(head_b_, out),
                      gemm_);
  float* g_data = delta_.data();  // dL/d(block output), then dL/dz, of the current block
  float* spare = delta2_.data();
  nn::LinearInputGrad(P(head_w_, out, h), dy, nn::MatrixMap(g_data, h, b), gemm_);
  if (options_.recurrent) {
    // rnn.norm (g ← dL/d GRU output, in place), then BPTT (dL/d base output = its input grad)
    nn::MatrixMap g(g_data, h, b);
    nn::LayerNormBackward(g, View(rn_hat_, h, b), rn_r_.head(b), params_.segment(rn_gamma_, h),
                          false, grads_.segment(rn_gamma_, h), grads_.segment(rn_beta_, h), g);
    gru_net_->Backward(g, no_dh_, nn::ParamGrad::kOverwrite, true);
    grads_.segment(gru_, gru_net_->num_params()) = gru_net_->grads();
    g = gru_net_->input_grad();
  }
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
  w.U32(options_.recurrent ? 1u : 0u);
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
  r.ExpectU32(options_.recurrent ? 1u : 0u, "mappo.network.recurrent", "network");
  r.ExpectU64(static_cast<std::uint64_t>(params_.size()), "mappo.network.num_params", "network");
  Eigen::VectorXf p(params_.size());
  r.F32s(p.data(), static_cast<std::size_t>(p.size()), "mappo.network.params");
  params_ = std::move(p);
}

}  // namespace mnemo::agents
