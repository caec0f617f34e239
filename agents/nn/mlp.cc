#include "agents/nn/mlp.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

using Eigen::Index;

// Columns [begin, end) of a rows × B matrix stored in `storage` (contiguous: column-major).
MatrixMap Columns(Eigen::VectorXf& storage, Index rows, Index begin, Index end) {
  return {storage.data() + rows * begin, rows, end - begin};
}
ConstMatrixMap ConstColumns(const Eigen::VectorXf& storage, Index rows, Index begin, Index end) {
  return {storage.data() + rows * begin, rows, end - begin};
}

}  // namespace

void RequireHiddenSizes(const std::vector<int>& hidden, const std::string& field) {
  if (hidden.empty()) ThrowInvalid(field, "needs at least one hidden layer (got none)");
  for (std::size_t l = 0; l < hidden.size(); ++l)
    if (hidden[l] < 1)
      ThrowInvalid(field + "[" + std::to_string(l) + "]",
                   "must be >= 1 (got " + std::to_string(hidden[l]) + ")");
}

void MlpOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (input_dim < 1)
    ThrowInvalid(f + ".input_dim", "must be >= 1 (got " + std::to_string(input_dim) + ")");
  if (output_dim < 1)
    ThrowInvalid(f + ".output_dim", "must be >= 1 (got " + std::to_string(output_dim) + ")");
  if (conv) {
    conv->Validate(f + ".conv");
    if (input_dim != conv->input_size())
      ThrowInvalid(f + ".input_dim",
                   "must equal conv channels·height·width = " + std::to_string(conv->input_size()) +
                       " (got " + std::to_string(input_dim) + ")");
  }
  for (std::size_t i = 0; i < hidden.size(); ++i)
    if (hidden[i] < 1)
      ThrowInvalid(f + ".hidden[" + std::to_string(i) + "]",
                   "must be >= 1 (got " + std::to_string(hidden[i]) + ")");
  if (head != OutputHead::kScaledTanh) {
    if (!action_low.empty() || !action_high.empty())
      ThrowInvalid(f + ".action_low", "bounds are only used by the scaled_tanh head (head is " +
                                          std::string(OutputHeadName(head)) + ")");
    return;
  }
  const auto n = static_cast<std::size_t>(output_dim);
  if (action_low.size() != n)
    ThrowInvalid(f + ".action_low", "needs output_dim = " + std::to_string(n) +
                                        " entries (got size " + std::to_string(action_low.size()) +
                                        ")");
  if (action_high.size() != n)
    ThrowInvalid(f + ".action_high", "needs output_dim = " + std::to_string(n) +
                                         " entries (got size " +
                                         std::to_string(action_high.size()) + ")");
  for (std::size_t i = 0; i < n; ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    RequireFinite(action_low[i], f + ".action_low" + idx);
    RequireFinite(action_high[i], f + ".action_high" + idx);
    if (!(action_low[i] < action_high[i]))
      ThrowInvalid(f + ".action_high" + idx, "must exceed action_low" + idx + " = " +
                                                 FormatNumber(action_low[i]) + " (got " +
                                                 FormatNumber(action_high[i]) + ")");
  }
}

Mlp::Mlp(MlpOptions options) : options_(std::move(options)) {
  options_.Validate();
  // Layer l maps in_[l] → out_[l]; widths: input (the conv's output with a conv stage),
  // hidden..., output. The conv's W and b come first in θ.
  std::vector<int> widths = {options_.conv ? options_.conv->output_size() : options_.input_dim};
  widths.insert(widths.end(), options_.hidden.begin(), options_.hidden.end());
  widths.push_back(options_.output_dim);
  Index offset = options_.conv ? options_.conv->num_params() : 0;
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    in_.push_back(widths[l]);
    out_.push_back(widths[l + 1]);
    w_offset_.push_back(offset);
    offset += Index{widths[l]} * widths[l + 1];
    b_offset_.push_back(offset);
    offset += widths[l + 1];
  }
  params_ = Eigen::VectorXf::Zero(offset);
  grads_ = Eigen::VectorXf::Zero(offset);
  act_.resize(in_.size());
  delta_.resize(in_.size());
  if (options_.head == OutputHead::kScaledTanh) {
    const Index n = options_.output_dim;
    centre_.resize(n);
    half_range_.resize(n);
    low_ = Eigen::Map<const Eigen::VectorXf>(options_.action_low.data(), n);
    high_ = Eigen::Map<const Eigen::VectorXf>(options_.action_high.data(), n);
    for (Index i = 0; i < n; ++i) {
      // c = (high + low)/2, r = (high − low)/2, in double then rounded once
      const double lo = options_.action_low[i];
      const double hi = options_.action_high[i];
      centre_(i) = static_cast<float>(0.5 * (hi + lo));
      half_range_(i) = static_cast<float>(0.5 * (hi - lo));
    }
  }
}

void Mlp::EnsureCapacity(Index batch) {
  if (batch <= capacity_) return;
  capacity_ = batch;
  x_.resize(Index{input_dim()} * batch);
  for (int l = 0; l < num_layers(); ++l) act_[l].resize(Index{out_[l]} * batch);
  if (options_.head == OutputHead::kScaledTanh) tanh_.resize(Index{output_dim()} * batch);
  for (int l = 0; l < num_layers(); ++l) delta_[l].resize(Index{out_[l]} * batch);
  dx_.resize(Index{input_dim()} * batch);
  ones_ = Eigen::VectorXf::Ones(batch);
  if (const Conv2dShape* s = conv()) {
    conv_patches_.resize(Index{s->patch_size()} * s->positions() * batch);
    conv_dpatches_.resize(conv_patches_.size());
    conv_act_.resize(Index{s->output_size()} * batch);
    conv_delta_.resize(conv_act_.size());
    conv_ones_ = Eigen::VectorXf::Ones(Index{s->positions()} * batch);
  }
}

ConstMatrixMap Mlp::Forward(const Eigen::Ref<const Eigen::MatrixXf>& x) {
  PrepareBatch(x.cols());
  ForwardColumns(x, 0, x.cols(), gemm_);
  return output();
}

void Mlp::PrepareBatch(Index batch) {
  MNEMO_CHECK(batch >= 1) << "Mlp::Forward: empty batch";
  EnsureCapacity(batch);
  batch_ = batch;
}

void Mlp::ForwardColumns(const Eigen::Ref<const Eigen::MatrixXf>& x,
                         Index begin,
                         Index end,
                         GemmWorkspace& ws) {
  MNEMO_CHECK(x.rows() == input_dim())
      << "Mlp::Forward: x has " << x.rows() << " rows, expected " << input_dim();
  MNEMO_CHECK(x.cols() == batch_ && 0 <= begin && begin <= end && end <= batch_)
      << "Mlp::ForwardColumns: columns [" << begin << ", " << end << ") of a " << x.cols()
      << "-column input, prepared batch " << batch_;
  if (begin == end) return;
  const Conv2dShape* s = conv();
  if (s) {
    // h_c = act(conv(x)), the patches kept for dL/dW_c (conv2d.h)
    const Index p = s->positions();
    MatrixMap h = Columns(conv_act_, s->output_size(), begin, end);
    Conv2dForward(*s, conv_weight(), conv_bias(), x.middleCols(begin, end - begin),
                  Columns(conv_patches_, s->patch_size(), begin * p, end * p), h, ws);
    ActivateInPlace(options_.activation, h);
  } else {
    Columns(x_, input_dim(), begin, end) = x.middleCols(begin, end - begin);  // for dL/dW₀ = δ₀ xᵀ
  }
  const Eigen::VectorXf& input0 = s ? conv_act_ : x_;  // the first Linear's input
  const int last = num_layers() - 1;
  for (int l = 0; l <= last; ++l) {
    ConstMatrixMap h_prev = ConstColumns(l == 0 ? input0 : act_[l - 1], in_[l], begin, end);
    const bool scaled_head = l == last && options_.head == OutputHead::kScaledTanh;
    // z_l = W_l h_{l−1} + b_l (the head's z goes to tanh_, its output a to act_)
    MatrixMap z = Columns(scaled_head ? tanh_ : act_[l], out_[l], begin, end);
    LinearForward(weight(l), bias(l), h_prev, z, ws);
    if (l < last) {
      ActivateInPlace(options_.activation, z);  // h_l = act(z_l)
    } else if (options_.head == OutputHead::kTanh) {
      ActivateInPlace(Activation::kTanh, z);  // y = tanh z
    } else if (scaled_head) {
      ScaledTanhForward(centre_, half_range_, low_, high_, z,
                        Columns(act_[l], out_[l], begin, end));  // y = c + r tanh z
    }
  }
}

void Mlp::Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                   ParamGrad param_grad,
                   bool want_input_grad) {
  MNEMO_CHECK(batch_ >= 1) << "Mlp::Backward before Forward";
  if (param_grad == ParamGrad::kSkip && !want_input_grad) return;
  BackwardColumns(dy, 0, batch_, want_input_grad, gemm_);
  ParamGradPart(0, 1, param_grad, gemm_);
}

void Mlp::BackwardColumns(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                          Index begin,
                          Index end,
                          bool want_input_grad,
                          GemmWorkspace& ws) {
  MNEMO_CHECK(batch_ >= 1) << "Mlp::Backward before Forward";
  MNEMO_CHECK(dy.rows() == output_dim() && dy.cols() == batch_)
      << "Mlp::Backward: dy is " << dy.rows() << "×" << dy.cols() << ", expected " << output_dim()
      << "×" << batch_;
  MNEMO_CHECK(0 <= begin && begin <= end && end <= batch_)
      << "Mlp::BackwardColumns: columns [" << begin << ", " << end << ") of " << batch_;
  if (begin == end) return;
  const int last = num_layers() - 1;
  // δ_L = dL/dz_L from dL/dy through the head.
  MatrixMap delta = Columns(delta_[last], output_dim(), begin, end);
  delta = dy.middleCols(begin, end - begin);
  if (options_.head == OutputHead::kTanh) {
    ActivationBackwardInPlace(Activation::kTanh, Columns(act_[last], output_dim(), begin, end),
                              delta);
  } else if (options_.head == OutputHead::kScaledTanh) {
    ScaledTanhBackwardInPlace(half_range_, Columns(tanh_, output_dim(), begin, end), delta);
  }
  for (int l = last; l >= 1; --l) {
    // dL/dh_{l−1} = W_lᵀ δ_l, then δ_{l−1} = dL/dh_{l−1} ⊙ act'(h_{l−1})
    MatrixMap g = Columns(delta_[l - 1], in_[l], begin, end);
    LinearInputGrad(weight(l), Columns(delta_[l], out_[l], begin, end), g, ws);
    ActivationBackwardInPlace(options_.activation, Columns(act_[l - 1], in_[l], begin, end), g);
  }
  const Conv2dShape* s = conv();
  if (!s) {
    if (want_input_grad)  // dL/dx = W_0ᵀ δ_0
      LinearInputGrad(weight(0), Columns(delta_[0], out_[0], begin, end),
                      Columns(dx_, in_[0], begin, end), ws);
    return;
  }
  // δ_c = W_0ᵀ δ_0 ⊙ act'(h_c), then dL/dx = col2im(W_cᵀ δ_c)
  MatrixMap g = Columns(conv_delta_, in_[0], begin, end);
  LinearInputGrad(weight(0), Columns(delta_[0], out_[0], begin, end), g, ws);
  ActivationBackwardInPlace(options_.activation, Columns(conv_act_, in_[0], begin, end), g);
  if (want_input_grad) {
    const Index p = s->positions();
    Conv2dInputGrad(*s, conv_weight(), g,
                    Columns(conv_dpatches_, s->patch_size(), begin * p, end * p),
                    Columns(dx_, input_dim(), begin, end), ws);
  }
}

std::pair<Index, Index> Mlp::PartRows(Index rows, int part, int parts) {
  if (parts == 1 || rows < kMinSplitRows)
    return part == 0 ? std::pair<Index, Index>{0, rows} : std::pair<Index, Index>{rows, rows};
  // Boundaries on multiples of 16 rows (whole SIMD vectors of the products' row panels).
  auto boundary = [&](int p) { return p == parts ? rows : rows * p / parts / 16 * 16; };
  return {boundary(part), boundary(part + 1)};
}

void Mlp::ParamGradPart(int part, int parts, ParamGrad param_grad, GemmWorkspace& ws) {
  MNEMO_CHECK(parts >= 1 && 0 <= part && part < parts)
      << "Mlp::ParamGradPart: part " << part << " of " << parts;
  if (param_grad == ParamGrad::kSkip) return;
  const Index batch = batch_;
  const bool accumulate = param_grad == ParamGrad::kAccumulate;
  const Conv2dShape* s = conv();
  if (s && part == 0) {
    // dL/dW_c = δ_c Pᵀ, dL/db_c = δ_c 1 over every sample and position (whole, in part 0)
    const Index p = s->positions();
    Conv2dParamGrad(*s, ConstMatrixMap(conv_delta_.data(), s->output_size(), batch),
                    ConstMatrixMap(conv_patches_.data(), s->patch_size(), batch * p),
                    conv_ones_.head(batch * p), accumulate, conv_weight_grad(), conv_bias_grad(),
                    ws);
  }
  for (int l = 0; l < num_layers(); ++l) {
    const auto [r0, r1] = PartRows(out_[l], part, parts);
    if (r0 == r1) continue;
    // dL/dW_l = δ_l h_{l−1}ᵀ, dL/db_l = δ_l 1, rows [r0, r1)
    ConstMatrixMap d(delta_[l].data(), out_[l], batch);
    ConstMatrixMap h_prev =
        ConstColumns(l == 0 ? (s ? conv_act_ : x_) : act_[l - 1], in_[l], 0, batch);
    LinearParamGrad(d.middleRows(r0, r1 - r0), h_prev, ones_.head(batch), accumulate,
                    weight_grad(l).middleRows(r0, r1 - r0), bias_grad(l).segment(r0, r1 - r0), ws);
  }
}

void Mlp::RequireSameArchitecture(const Mlp& other, std::string_view field) const {
  const std::string f(field);
  const MlpOptions& a = options_;
  const MlpOptions& b = other.options_;
  auto differ = [&](const std::string& member, const std::string& mine, const std::string& theirs) {
    ThrowInvalid(f + "." + member,
                 "architectures differ (this network has " + mine + ", the other " + theirs + ")");
  };
  if (a.input_dim != b.input_dim)
    differ("input_dim", std::to_string(a.input_dim), std::to_string(b.input_dim));
  if (a.output_dim != b.output_dim)
    differ("output_dim", std::to_string(a.output_dim), std::to_string(b.output_dim));
  if (a.hidden != b.hidden)
    differ("hidden", std::to_string(a.hidden.size()) + " layers",
           std::to_string(b.hidden.size()) + " layers or other widths");
  if (a.activation != b.activation)
    differ("activation", std::string(ActivationName(a.activation)),
           std::string(ActivationName(b.activation)));
  if (a.head != b.head)
    differ("head", std::string(OutputHeadName(a.head)), std::string(OutputHeadName(b.head)));
  auto conv_name = [](const std::optional<Conv2dShape>& c) {
    if (!c) return std::string("no conv stage");
    return "conv " + std::to_string(c->channels) + "x" + std::to_string(c->height) + "x" +
           std::to_string(c->width) + " -> " + std::to_string(c->filters) + " filters " +
           std::to_string(c->kernel) + "x" + std::to_string(c->kernel);
  };
  if (a.conv != b.conv) differ("conv", conv_name(a.conv), conv_name(b.conv));
}

void Mlp::CopyParamsFrom(const Mlp& other) {
  RequireSameArchitecture(other, "mlp");
  params_ = other.params_;  // same size: no allocation
}

void Mlp::Save(std::ostream& out) const {
  BinaryWriter w(out);
  const Conv2dShape* s = conv();
  w.Header(s ? RecordKind::kConvMlp : RecordKind::kMlp);
  w.U32(static_cast<std::uint32_t>(options_.input_dim));
  if (s)
    for (int v : {s->channels, s->height, s->width, s->filters, s->kernel})
      w.U32(static_cast<std::uint32_t>(v));
  w.U32(static_cast<std::uint32_t>(options_.hidden.size()));
  for (int h : options_.hidden) w.U32(static_cast<std::uint32_t>(h));
  w.U32(static_cast<std::uint32_t>(options_.output_dim));
  w.U32(static_cast<std::uint32_t>(options_.activation));
  w.U32(static_cast<std::uint32_t>(options_.head));
  w.U32(static_cast<std::uint32_t>(options_.action_low.size()));
  w.F32s(options_.action_low.data(), options_.action_low.size());
  w.F32s(options_.action_high.data(), options_.action_high.size());
  w.U64(static_cast<std::uint64_t>(params_.size()));
  w.F32s(params_.data(), static_cast<std::size_t>(params_.size()));
}

void Mlp::Load(std::istream& in) {
  BinaryReader r(in);
  const std::string net = "this network";
  const Conv2dShape* s = conv();
  r.Header(s ? RecordKind::kConvMlp : RecordKind::kMlp, "mlp");
  r.ExpectU32(static_cast<std::uint32_t>(options_.input_dim), "mlp.input_dim", net);
  if (s) {
    r.ExpectU32(static_cast<std::uint32_t>(s->channels), "mlp.conv.channels", net);
    r.ExpectU32(static_cast<std::uint32_t>(s->height), "mlp.conv.height", net);
    r.ExpectU32(static_cast<std::uint32_t>(s->width), "mlp.conv.width", net);
    r.ExpectU32(static_cast<std::uint32_t>(s->filters), "mlp.conv.filters", net);
    r.ExpectU32(static_cast<std::uint32_t>(s->kernel), "mlp.conv.kernel", net);
  }
  r.ExpectU32(static_cast<std::uint32_t>(options_.hidden.size()), "mlp.hidden.size", net);
  for (std::size_t i = 0; i < options_.hidden.size(); ++i)
    r.ExpectU32(static_cast<std::uint32_t>(options_.hidden[i]),
                "mlp.hidden[" + std::to_string(i) + "]", net);
  r.ExpectU32(static_cast<std::uint32_t>(options_.output_dim), "mlp.output_dim", net);
  r.ExpectU32(static_cast<std::uint32_t>(options_.activation), "mlp.activation", net);
  r.ExpectU32(static_cast<std::uint32_t>(options_.head), "mlp.head", net);
  const std::size_t n_bounds = options_.action_low.size();
  r.ExpectU32(static_cast<std::uint32_t>(n_bounds), "mlp.action_bounds.size", net);
  std::vector<float> low(n_bounds), high(n_bounds);
  r.F32s(low.data(), n_bounds, "mlp.action_low");
  r.F32s(high.data(), n_bounds, "mlp.action_high");
  for (std::size_t i = 0; i < n_bounds; ++i) {
    // Bounds compared as bits: the stored network must act on the same box.
    if (std::memcmp(&low[i], &options_.action_low[i], sizeof(float)) != 0)
      ThrowInvalid("mlp.action_low[" + std::to_string(i) + "]",
                   "stored " + FormatNumber(low[i]) + ", this network has " +
                       FormatNumber(options_.action_low[i]));
    if (std::memcmp(&high[i], &options_.action_high[i], sizeof(float)) != 0)
      ThrowInvalid("mlp.action_high[" + std::to_string(i) + "]",
                   "stored " + FormatNumber(high[i]) + ", this network has " +
                       FormatNumber(options_.action_high[i]));
  }
  r.ExpectU64(static_cast<std::uint64_t>(params_.size()), "mlp.params.size", net);
  Eigen::VectorXf loaded(params_.size());
  r.F32s(loaded.data(), static_cast<std::size_t>(loaded.size()), "mlp.params");
  params_.swap(loaded);  // commit only once everything has been read and checked
}

}  // namespace mnemo::nn
