#include "agents/mnemo/mnemo_pi.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>

#include "agents/buffers/record_tag.h"
#include "agents/nn/serialize.h"
#include "agents/ppo/categorical_policy.h"
#include "agents/ppo/ppo.h"
#include "agents/ppo/rollout_buffer.h"
#include "core/errors.h"
#include "reference/state_similarity.h"

namespace mnemo::agents {
namespace {

using Eigen::Index;

constexpr char kMnemoPiMagic[] = "MNEMO-PI";
constexpr std::uint32_t kMnemoPiVersion = 1;
// A column whose log-ratio log π_θ − ℓ exceeds this at Apply (or whose literal eq. 17 log-ratio
// does at preparation) keeps PPO's denominator and is counted as a failure: beyond e^30 the
// surrogate's gradient (ρ · Â / M · (a − μ)/σ²) leaves float's range after a few products, and
// one inf turns the global gradient-norm clip into NaN for every parameter.
constexpr double kMaxLogRatio = 30.0;
constexpr double kHalfLog2Pi = 0.91893853320467274178;  // ½ log 2π

batched::PolicyKind BatchedKind(PolicyKind kind) {
  return kind == PolicyKind::kDiagGaussian ? batched::PolicyKind::kDiagGaussian
                                           : batched::PolicyKind::kCategorical;
}

bool UsesAlignment(MnemoPiForm form) {
  return form == MnemoPiForm::kAlignRatio || form == MnemoPiForm::kAlignKLPenalty;
}

void WriteMatrix(nn::BinaryWriter& w, const Eigen::MatrixXf& m) {
  w.U64(static_cast<std::uint64_t>(m.rows()));
  w.U64(static_cast<std::uint64_t>(m.cols()));
  w.F32s(m.data(), static_cast<std::size_t>(m.size()));
}

// Reads a matrix of `rows` rows (any column count <= max_cols, which must be `cols` if cols >= 0).
Eigen::MatrixXf ReadMatrix(
    nn::BinaryReader& r, Index rows, Index cols, Index max_cols, const std::string& field) {
  const std::uint64_t got_rows = r.U64(field + ".rows");
  const std::uint64_t got_cols = r.U64(field + ".cols");
  if (got_rows != static_cast<std::uint64_t>(rows) && !(got_rows == 0 && got_cols == 0))
    ThrowInvalid(field, fmt::format("stored {} rows, this anchor has {}", got_rows, rows));
  if (cols >= 0 && got_cols != static_cast<std::uint64_t>(cols))
    ThrowInvalid(field, fmt::format("stored {} columns, expected {}", got_cols, cols));
  if (got_cols > static_cast<std::uint64_t>(max_cols))
    ThrowInvalid(field, fmt::format("implausible column count (got {})", got_cols));
  Eigen::MatrixXf m(static_cast<Index>(got_rows), static_cast<Index>(got_cols));
  r.F32s(m.data(), static_cast<std::size_t>(m.size()), field);
  return m;
}

// Entropy and the distances between π_θold (μ, σ) and an anchor (m, s), per coordinate summed.
struct PairStats {
  double w2_squared = 0.0, kl_anchor_old = 0.0, kl_old_anchor = 0.0, entropy = 0.0;
};

// log_sigma and log_s are log σ and log s in double (ℓ_j needed log s already, and σ is the same
// for every state), so that the diagnostics take no logarithm per state of their own.
PairStats GaussianPair(const Eigen::Ref<const Eigen::VectorXf>& mu,
                       const Eigen::Ref<const Eigen::VectorXf>& sigma,
                       const Eigen::Ref<const Eigen::VectorXd>& log_sigma,
                       const Eigen::Ref<const Eigen::VectorXf>& m,
                       const Eigen::Ref<const Eigen::VectorXf>& s,
                       const Eigen::Ref<const Eigen::VectorXd>& log_s) {
  PairStats p;
  for (Index k = 0; k < mu.size(); ++k) {
    const double a = mu(k), sa = sigma(k), b = m(k), sb = s(k);
    const double dm = a - b, ds = sa - sb;
    const double log_ratio = log_sigma(k) - log_s(k);  // log(σ / s)
    p.w2_squared += dm * dm + ds * ds;
    p.kl_anchor_old += log_ratio + (sb * sb + dm * dm) / (2.0 * sa * sa) - 0.5;
    p.kl_old_anchor += -log_ratio + (sa * sa + dm * dm) / (2.0 * sb * sb) - 0.5;
    p.entropy += 0.5 + kHalfLog2Pi + log_s(k);
  }
  return p;
}

double Kl(const Eigen::Ref<const Eigen::VectorXf>& p, const Eigen::Ref<const Eigen::VectorXf>& q) {
  double kl = 0.0;
  for (Index k = 0; k < p.size(); ++k) {
    const double pk = p(k), qk = q(k);
    if (pk <= 0.0) continue;
    if (qk <= 0.0) return std::numeric_limits<double>::infinity();
    kl += pk * std::log(pk / qk);
  }
  return kl;
}

PairStats CategoricalPair(const Eigen::Ref<const Eigen::VectorXf>& p_old,
                          const Eigen::Ref<const Eigen::VectorXf>& p_anchor) {
  PairStats s;
  double overlap = 0.0;
  for (Index k = 0; k < p_old.size(); ++k) {
    overlap += std::min<double>(p_old(k), p_anchor(k));
    const double a = p_anchor(k);
    if (a > 0.0) s.entropy -= a * std::log(a);
  }
  // OT_C with Alg. 3 line 22's cost: log 2 · (1 − Σ min); W₂ reported as its square root.
  s.w2_squared = std::log(2.0) * std::max(0.0, 1.0 - overlap);
  s.kl_anchor_old = Kl(p_anchor, p_old);
  s.kl_old_anchor = Kl(p_old, p_anchor);
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options.

RetrievalOptions MnemoPiOptions::DefaultRetrieval() {
  RetrievalOptions r;
  r.similarity.kernel = SimilarityKernel::kEuclidean;  // eq. 59: nearness in s bounds the bias
  r.weighting = Weighting::kSoftmax;                   // eq. 58 (Gaussian kernel with κ = −d²)
  r.temperature = 1.0;
  r.k = 16;  // top-k (App. F "optional"; Alg. 3 line 14 picks top-k without a value)
  r.k_min = 0;
  r.k_max = 0;
  return r;
}

MnemoPiOptions MnemoPiOptions::Default() {
  return MnemoPiOptions{};
}

MnemoPiOptions MnemoPiOptions::LiteralEq17() {
  MnemoPiOptions o = Default();
  o.form = MnemoPiForm::kLiteralEq17;
  o.history = HistoryForm::kMixture;  // eq. 14's π_hist = Σ w_i π_θi
  o.retrieval = RetrievalOptions{};   // mixed κ of eq. 19 (α = 0.5: line 1's "sim. mix α")
  o.retrieval.weighting = Weighting::kExpDistance;  // line 15
  o.retrieval.k = 16;                               // line 14: top-k (no value given)
  o.store_before_retrieval = true;                  // line 12 pushes before line 14 retrieves
  return o;
}

MnemoPiOptions MnemoPiOptions::LiteralAlg3() {
  MnemoPiOptions o = LiteralEq17();
  o.form = MnemoPiForm::kLiteralAlg3;
  o.history = HistoryForm::kBarycenter;  // line 18
  return o;
}

void MnemoPiOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (form != MnemoPiForm::kAlignRatio && form != MnemoPiForm::kAlignKLPenalty &&
      form != MnemoPiForm::kLiteralEq17 && form != MnemoPiForm::kLiteralAlg3)
    ThrowInvalid(f + ".form", fmt::format("is not a MnemoPiForm (got {})", static_cast<int>(form)));
  if (memory.capacity > std::numeric_limits<std::uint32_t>::max())
    ThrowInvalid(f + ".memory.capacity", fmt::format("must be < 2^32 (got {})", memory.capacity));
  if (memory.eviction != Eviction::kFifo && memory.eviction != Eviction::kReservoir)
    ThrowInvalid(f + ".memory.eviction",
                 fmt::format("is not an Eviction (got {})", static_cast<int>(memory.eviction)));
  WithFieldPrefix(f + ".retrieval.similarity", [&] { retrieval.similarity.Validate(); });
  WithFieldPrefix(f + ".retrieval", [&] { retrieval.Validate(); });
  if (history != HistoryForm::kBarycenter && history != HistoryForm::kMixture)
    ThrowInvalid(f + ".history",
                 fmt::format("is not a HistoryForm (got {})", static_cast<int>(history)));
  if (history == HistoryForm::kMixture && form != MnemoPiForm::kLiteralEq17)
    ThrowInvalid(f + ".history",
                 fmt::format("mixture is computable only with form literal_eq17 (eq. 15 with the "
                             "mixture has no Gaussian minimiser, eq15-closed-form.md D; Alg. 3 "
                             "samples the barycentre) (got mixture with form {})",
                             ToString(form)));
  alignment.Validate(f + ".alignment");
  if (alignment.kl != ProxKL::kForward && alignment.kl != ProxKL::kReverse)
    ThrowInvalid(f + ".alignment.kl",
                 fmt::format("is not a ProxKL (got {})", static_cast<int>(alignment.kl)));
  if (period < 1) ThrowInvalid(f + ".period", fmt::format("must be >= 1 (got {})", period));
  if (store_per_iteration > std::numeric_limits<std::uint32_t>::max())
    ThrowInvalid(f + ".store_per_iteration",
                 fmt::format("must be < 2^32 (got {})", store_per_iteration));
  if (!(std::isfinite(penalty_coef) && penalty_coef > 0.0))
    ThrowInvalid(f + ".penalty_coef",
                 fmt::format("must be finite and > 0 (got {})", FormatNumber(penalty_coef)));
  WithFieldPrefix(f + ".sinkhorn", [&] { sinkhorn.Validate(); });
  sample_fusion.Validate(f + ".sample_fusion");
}

const char* ToString(MnemoPiForm form) {
  switch (form) {
    case MnemoPiForm::kAlignRatio:
      return "align_ratio";
    case MnemoPiForm::kAlignKLPenalty:
      return "align_kl_penalty";
    case MnemoPiForm::kLiteralEq17:
      return "literal_eq17";
    case MnemoPiForm::kLiteralAlg3:
      return "literal_alg3";
  }
  return "unknown";
}

MnemoPiForm ParseMnemoPiForm(std::string_view name, std::string_view field) {
  for (MnemoPiForm f : {MnemoPiForm::kAlignRatio, MnemoPiForm::kAlignKLPenalty,
                        MnemoPiForm::kLiteralEq17, MnemoPiForm::kLiteralAlg3})
    if (name == ToString(f)) return f;
  ThrowInvalid(field, fmt::format("unknown form, expected align_ratio, align_kl_penalty, "
                                  "literal_eq17 or literal_alg3 (got {})",
                                  name));
}

// ---------------------------------------------------------------------------------------------
// MnemoPi.

MnemoPi::MnemoPi(PolicyKind kind, int obs_dim, int action_dim, MnemoPiOptions options)
    : kind_(kind),
      obs_dim_(RequireAtLeastOne(obs_dim, "mnemo_pi.obs_dim")),
      action_dim_(RequireAtLeastOne(action_dim, "mnemo_pi.action_dim")),
      options_((options.Validate(), std::move(options))),
      memory_(BatchedKind(kind), obs_dim_, action_dim_, options_.memory),
      fusion_rng_(options_.fusion_seed) {
  if (kind != PolicyKind::kDiagGaussian && kind != PolicyKind::kCategorical)
    ThrowInvalid("mnemo_pi.kind",
                 fmt::format("is not a PolicyKind (got {})", static_cast<int>(kind)));
  if (kind == PolicyKind::kCategorical) {
    if (options_.alignment.kl == ProxKL::kReverse && UsesAlignment(options_.form))
      ThrowInvalid("mnemo_pi.alignment.kl",
                   "the categorical alignment is eq. 15's forward KL only (got reverse)");
    if (options_.history == HistoryForm::kMixture)
      ThrowInvalid("mnemo_pi.history",
                   "a categorical π_hist is Σ w_i p_i (Alg. 3 line 21), set barycenter (got "
                   "mixture)");
  }
}

void MnemoPi::PrepareRollout(PPO& ppo, const RolloutBuffer& buffer, std::int64_t iteration) {
  if (iteration < 1)
    ThrowInvalid("mnemo_pi.iteration", fmt::format("must be >= 1 (got {})", iteration));
  if (ppo.kind() != kind_ || ppo.obs_dim() != obs_dim_ || ppo.action_dim() != action_dim_)
    ThrowInvalid("mnemo_pi.ppo",
                 fmt::format("the agent is {} with obs_dim {} and action_dim {}, this anchor was "
                             "built for {} with {} and {}",
                             ppo.kind() == PolicyKind::kDiagGaussian ? "gaussian" : "categorical",
                             ppo.obs_dim(), ppo.action_dim(),
                             kind_ == PolicyKind::kDiagGaussian ? "gaussian" : "categorical",
                             obs_dim_, action_dim_));
  if (buffer.obs_dim() != obs_dim_ || buffer.action_dim() != ppo.action_rows())
    ThrowInvalid("mnemo_pi.buffer",
                 fmt::format("has obs_dim {} and action rows {}, expected {} and {}",
                             buffer.obs_dim(), buffer.action_dim(), obs_dim_, ppo.action_rows()));
  const nn::ConstMatrixMap out = ppo.actor().Forward(buffer.obs());
  PrepareRollout(buffer.obs(), buffer.actions(), buffer.log_probs(), out, ppo.log_std(), iteration);
}

void MnemoPi::PrepareRollout(const Eigen::Ref<const Eigen::MatrixXf>& states,
                             const Eigen::Ref<const Eigen::MatrixXf>& actions,
                             const Eigen::Ref<const Eigen::MatrixXf>& log_probs,
                             const Eigen::Ref<const Eigen::MatrixXf>& distribution,
                             const Eigen::Ref<const Eigen::VectorXf>& log_std,
                             std::int64_t iteration) {
  if (iteration < 1)
    ThrowInvalid("mnemo_pi.iteration", fmt::format("must be >= 1 (got {})", iteration));
  const Index tn = states.cols();
  const bool gaussian_kind = kind_ == PolicyKind::kDiagGaussian;
  if (states.rows() != obs_dim_ || tn < 1 || actions.cols() != tn ||
      actions.rows() != (gaussian_kind ? action_dim_ : 1) || log_probs.rows() != 1 ||
      log_probs.cols() != tn || distribution.rows() != action_dim_ || distribution.cols() != tn ||
      log_std.size() != (gaussian_kind ? action_dim_ : 0))
    ThrowInvalid("mnemo_pi.rollout",
                 fmt::format("states {}x{}, actions {}x{}, log_probs {}x{}, distribution {}x{}, "
                             "log_std {}: expected obs_dim {}, action_dim {}, one column per step",
                             states.rows(), states.cols(), actions.rows(), actions.cols(),
                             log_probs.rows(), log_probs.cols(), distribution.rows(),
                             distribution.cols(), log_std.size(), obs_dim_, action_dim_));
  iteration_ = iteration;
  prepared_cols_ = tn;
  active_ = false;
  stats_ = MnemoPiStats{};
  stats_.iteration = iteration;

  // 1. π_θold at every rollout state.
  states_ = states;
  const auto& out = distribution;
  double entropy = 0.0;
  if (kind_ == PolicyKind::kDiagGaussian) {
    old_mean_ = out;
    const Eigen::VectorXf sigma = log_std.array().exp();
    old_std_.resize(action_dim_, tn);
    old_std_.colwise() = sigma;
    for (Index k = 0; k < action_dim_; ++k) entropy += 0.5 + kHalfLog2Pi + log_std(k);
  } else {
    old_log_softmax_.resize(action_dim_, tn);
    CategoricalLogSoftmax(out, old_log_softmax_);
    old_probs_ = old_log_softmax_.array().exp().matrix();
    double h = 0.0;
    for (Index j = 0; j < tn; ++j)
      for (Index k = 0; k < action_dim_; ++k) {
        const double p = old_probs_(k, j);
        if (p > 0.0) h -= p * static_cast<double>(old_log_softmax_(k, j));
      }
    entropy = h / static_cast<double>(tn);
  }
  stats_.policy_entropy = entropy;
  pending_store_ = true;
  if (options_.store_before_retrieval) {  // Alg. 3 line 12 before line 14
    StoreColumns();
    pending_store_ = false;
  }
  stats_.memory_size = static_cast<double>(memory_.size());

  // 2. The coupling (line 13).
  const bool on_period = iteration % options_.period == 0;
  const bool memory_off = UsesAlignment(options_.form) && std::isinf(options_.alignment.rho);
  if (on_period && !memory_.empty() && !memory_off) PrepareAnchors(actions, log_probs);
}

void MnemoPi::PrepareAnchors(const Eigen::Ref<const Eigen::MatrixXf>& acts,
                             const Eigen::Ref<const Eigen::MatrixXf>& old_logp) {
  const Index tn = prepared_cols_;
  const bool gaussian = kind_ == PolicyKind::kDiagGaussian;
  batched::RetrieveHistoryBatch(memory_, states_, options_.retrieval, options_.history,
                                retrieval_ws_, history_);
  if (history_.empty) return;
  anchor_logp_.resize(1, tn);
  std::int64_t failures = 0;

  if (options_.form == MnemoPiForm::kLiteralEq17) {
    // r_j = π_hist(a_j|s_j) / π_θold(a_j|s_j): prepared as d_j = log π_hist − log π_θold.
    if (gaussian) {
      batched::HistoryLogDensityBatch(memory_, history_, acts, hist_logp_);
    } else {
      action_index_ = acts.row(0).transpose().cast<int>();
      batched::HistoryLogDensityBatch(history_, action_index_, hist_logp_);
    }
    for (Index j = 0; j < tn; ++j) {
      const double d = static_cast<double>(hist_logp_(j)) - old_logp(0, j);
      if (!(std::isfinite(d) && d <= kMaxLogRatio)) {
        anchor_logp_(0, j) = 0.0f;  // PPO's ratio value at θ_old
        ++failures;
      } else {
        anchor_logp_(0, j) = static_cast<float>(d);
      }
    }
  } else {
    if (options_.form == MnemoPiForm::kLiteralAlg3) {
      if (gaussian)
        batched::Alg3GaussianSampleFuseBatch(history_, old_mean_, old_std_, options_.sample_fusion,
                                             fusion_rng_, align_ws_, align_);
      else
        batched::Alg3CategoricalFuseBatch(history_, old_probs_, options_.sinkhorn, align_ws_,
                                          align_);
    } else if (gaussian) {
      batched::AlignGaussianBatch(history_, old_mean_, old_std_, options_.alignment, align_ws_,
                                  align_);
    } else {
      batched::AlignCategoricalBatch(history_, old_probs_, options_.alignment, align_ws_, align_);
    }
    if (align_.memory_off) return;
    failures += align_.failures;
    // ℓ_j = log π^align(a_j|s_j) (or π^fuse), in double; log σ^align / log p^align for the
    // penalty.
    align_log_.resize(action_dim_, tn);
    if (gaussian) anchor_log_std_.resize(action_dim_, tn);
    for (Index j = 0; j < tn; ++j) {
      double l = 0.0;
      if (gaussian) {
        for (Index k = 0; k < action_dim_; ++k) {
          const double s = align_.std(k, j);
          const double z = (static_cast<double>(acts(k, j)) - align_.mean(k, j)) / s;
          const double log_s = std::log(s);
          align_log_(k, j) = static_cast<float>(log_s);
          anchor_log_std_(k, j) = log_s;
          l += -0.5 * z * z - log_s - kHalfLog2Pi;
        }
      } else {
        for (Index k = 0; k < action_dim_; ++k) {
          const double p = align_.probs(k, j);
          // A zero p^align where π_θ > 0 makes KL(π_θ ‖ π^align) infinite: floored for the
          // penalty's logarithm (and counted below when the action's own probability is 0).
          align_log_(k, j) = static_cast<float>(std::log(std::max(p, 1e-30)));
        }
        const auto a = static_cast<Index>(acts(0, j));
        l = std::log(static_cast<double>(align_.probs(a, j)));
      }
      if (!std::isfinite(l) || static_cast<float>(l) < -std::numeric_limits<float>::max()) {
        anchor_logp_(0, j) = old_logp(0, j);  // PPO's denominator for this column
        ++failures;
      } else {
        anchor_logp_(0, j) = static_cast<float>(l);
      }
    }
  }

  // Diagnostics: π_θold against the anchor (π^align / π^fuse, or eq. 17's π_hist).
  const Eigen::MatrixXf& am =
      options_.form == MnemoPiForm::kLiteralEq17 ? history_.mean : align_.mean;
  const Eigen::MatrixXf& as =
      options_.form == MnemoPiForm::kLiteralEq17 ? history_.std : align_.std;
  const Eigen::MatrixXf& ap =
      options_.form == MnemoPiForm::kLiteralEq17 ? history_.probs : align_.probs;
  double w2 = 0.0, kl_ao = 0.0, kl_oa = 0.0, h = 0.0, offset = 0.0, dist = 0.0, nearest = 0.0;
  // log s of the anchor: filled with ℓ_j above for the alignment forms, computed here for eq. 17's
  // π_hist; log σ_θold once (σ is the same at every state).
  Eigen::VectorXd log_sigma;
  if (gaussian) {
    if (options_.form == MnemoPiForm::kLiteralEq17)
      anchor_log_std_ = history_.std.cast<double>().array().log().matrix();
    log_sigma = old_std_.col(0).cast<double>().array().log().matrix();
  }
  for (Index j = 0; j < tn; ++j) {
    const PairStats p = gaussian ? GaussianPair(old_mean_.col(j), old_std_.col(j), log_sigma,
                                                am.col(j), as.col(j), anchor_log_std_.col(j))
                                 : CategoricalPair(old_probs_.col(j), ap.col(j));
    w2 += std::sqrt(p.w2_squared);
    kl_ao += p.kl_anchor_old;
    kl_oa += p.kl_old_anchor;
    h += p.entropy;
    offset += options_.form == MnemoPiForm::kLiteralEq17
                  ? std::abs(static_cast<double>(anchor_logp_(0, j)))
                  : std::abs(static_cast<double>(old_logp(0, j)) - anchor_logp_(0, j));
    dist += history_.retrieval.mean_distance(j);
    nearest += history_.retrieval.nearest_distance(j);
  }
  const double n = static_cast<double>(tn);
  stats_.w2 = w2 / n;
  stats_.kl_align_old = kl_ao / n;
  stats_.kl_old_align = kl_oa / n;
  stats_.anchor_entropy = h / n;
  stats_.anchor_log_ratio = offset / n;
  stats_.retrieval_distance = dist / n;
  stats_.nearest_distance = nearest / n;
  stats_.failures += failures;
  stats_.active = true;
  active_ = true;
}

void MnemoPi::Apply(const PolicyAnchorInput& in, PolicyAnchorOutput& out) {
  if (!active_) return;
  if (in.kind != kind_) ThrowInvalid("mnemo_pi.kind", "the minibatch is of another policy kind");
  const Index b = static_cast<Index>(in.indices.size());
  for (Index i = 0; i < b; ++i) {
    const int j = in.indices[static_cast<std::size_t>(i)];
    if (j < 0 || j >= prepared_cols_)
      ThrowInvalid("mnemo_pi.indices",
                   fmt::format("entry {} is {}, outside the prepared rollout [0, {})", i, j,
                               prepared_cols_));
  }
  switch (options_.form) {
    case MnemoPiForm::kAlignRatio:
    case MnemoPiForm::kLiteralAlg3:
      for (Index i = 0; i < b; ++i) {
        const float l = anchor_logp_(0, in.indices[static_cast<std::size_t>(i)]);
        if (static_cast<double>(in.log_probs(0, i)) - l > kMaxLogRatio) {
          ++stats_.failures;  // keeps π_θold (see kMaxLogRatio)
          continue;
        }
        out.ratio_log_probs(0, i) = l;
      }
      return;
    case MnemoPiForm::kLiteralEq17:
      // ρ = exp(log π_θ − (log π_θ − d)) = π_hist/π_θold, a constant of the loss.
      for (Index i = 0; i < b; ++i)
        out.ratio_log_probs(0, i) =
            in.log_probs(0, i) - anchor_logp_(0, in.indices[static_cast<std::size_t>(i)]);
      out.ratio_constant = true;
      return;
    case MnemoPiForm::kAlignKLPenalty:
      break;
  }
  // P = c · mean_i KL(π_θ(·|s_i) ‖ π^align(·|s_i)) and its gradient.
  const double scale = options_.penalty_coef / static_cast<double>(b);
  double total = 0.0;
  if (kind_ == PolicyKind::kDiagGaussian) {
    for (Index k = 0; k < action_dim_; ++k) {
      const double log_s = in.log_std(k, 0);
      const double var = std::exp(2.0 * log_s);
      double g_log_std = 0.0;
      for (Index i = 0; i < b; ++i) {
        const int j = in.indices[static_cast<std::size_t>(i)];
        const double sa = align_.std(k, j);
        const double inv_va = 1.0 / (sa * sa);
        const double dm = static_cast<double>(in.mean(k, i)) - align_.mean(k, j);
        total += align_log_(k, j) - log_s + 0.5 * (var + dm * dm) * inv_va - 0.5;
        out.grad_mean(k, i) += static_cast<float>(scale * dm * inv_va);
        g_log_std += var * inv_va - 1.0;
      }
      out.grad_log_std(k, 0) += static_cast<float>(scale * g_log_std);
    }
  } else {
    for (Index i = 0; i < b; ++i) {
      const int j = in.indices[static_cast<std::size_t>(i)];
      double kl = 0.0;
      for (Index k = 0; k < action_dim_; ++k) {
        const double ls = in.log_softmax(k, i);
        kl += std::exp(ls) * (ls - align_log_(k, j));
      }
      for (Index k = 0; k < action_dim_; ++k) {
        const double ls = in.log_softmax(k, i);
        out.grad_logits(k, i) +=
            static_cast<float>(scale * std::exp(ls) * (ls - align_log_(k, j) - kl));
      }
      total += kl;
    }
  }
  out.penalty_active = true;
  out.penalty = scale * total;
}

void MnemoPi::Store() {
  if (!pending_store_) return;
  StoreColumns();
  pending_store_ = false;
}

void MnemoPi::StoreColumns() {
  const Index tn = prepared_cols_;
  if (tn == 0) return;
  const std::size_t want = options_.store_per_iteration;
  const Index n =
      (want == 0 || want >= static_cast<std::size_t>(tn)) ? tn : static_cast<Index>(want);
  const Index rows = action_dim_;  // μ (σ) rows, or p rows
  store_states_.resize(obs_dim_, n);
  store_a_.resize(rows, n);
  if (kind_ == PolicyKind::kDiagGaussian) store_b_.resize(rows, n);
  for (Index i = 0; i < n; ++i) {
    const Index c = n == tn ? i : static_cast<Index>((static_cast<std::int64_t>(i) * tn) / n);
    store_states_.col(i) = states_.col(c);
    if (kind_ == PolicyKind::kDiagGaussian) {
      store_a_.col(i) = old_mean_.col(c);
      store_b_.col(i) = old_std_.col(c);
    } else {
      store_a_.col(i) = old_probs_.col(c);
    }
  }
  if (kind_ == PolicyKind::kDiagGaussian)
    memory_.Insert(store_states_, store_a_, store_b_);
  else
    memory_.Insert(store_states_, store_a_);
}

void MnemoPi::Save(std::ostream& out) const {
  WriteRecordTag(out, kMnemoPiMagic, kMnemoPiVersion);
  nn::BinaryWriter w(out);
  w.U32(kind_ == PolicyKind::kDiagGaussian ? 0 : 1);
  w.U32(static_cast<std::uint32_t>(obs_dim_));
  w.U32(static_cast<std::uint32_t>(action_dim_));
  w.U32(static_cast<std::uint32_t>(options_.form));
  w.U32(static_cast<std::uint32_t>(options_.history));
  memory_.Save(out);
  nn::BinaryWriter(out).String(fusion_rng_.Save());
  // The prepared rollout.
  w.I64(iteration_);
  w.I64(static_cast<std::int64_t>(prepared_cols_));
  w.U32(active_ ? 1 : 0);
  w.U32(pending_store_ ? 1 : 0);
  for (const Eigen::MatrixXf* m : {&states_, &old_mean_, &old_std_, &old_probs_, &old_log_softmax_,
                                   &anchor_logp_, &align_.mean, &align_.std, &align_log_})
    WriteMatrix(w, *m);
  // The stats (a resumed run logs the same).
  w.I64(stats_.iteration);
  w.U32(stats_.active ? 1 : 0);
  for (double x : {stats_.w2, stats_.kl_align_old, stats_.kl_old_align, stats_.retrieval_distance,
                   stats_.nearest_distance, stats_.memory_size, stats_.anchor_entropy,
                   stats_.policy_entropy, stats_.anchor_log_ratio})
    w.F64(x);
  w.I64(stats_.failures);
}

void MnemoPi::Load(std::istream& in) {
  ReadRecordTag(in, kMnemoPiMagic, kMnemoPiVersion, "mnemo_pi");
  nn::BinaryReader r(in);
  r.ExpectU32(kind_ == PolicyKind::kDiagGaussian ? 0 : 1, "mnemo_pi.kind", "anchor");
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim_), "mnemo_pi.obs_dim", "anchor");
  r.ExpectU32(static_cast<std::uint32_t>(action_dim_), "mnemo_pi.action_dim", "anchor");
  r.ExpectU32(static_cast<std::uint32_t>(options_.form), "mnemo_pi.form", "anchor");
  r.ExpectU32(static_cast<std::uint32_t>(options_.history), "mnemo_pi.history", "anchor");
  batched::DistributionMemory memory = memory_;
  WithFieldPrefix("mnemo_pi", [&] { memory.Load(in); });
  Rng rng;
  rng.Restore(nn::BinaryReader(in).String("mnemo_pi.fusion_rng"), "mnemo_pi.fusion_rng");
  const std::int64_t iteration = r.I64("mnemo_pi.iteration");
  const std::int64_t cols = r.I64("mnemo_pi.prepared_columns");
  constexpr std::int64_t kMaxCols = std::int64_t{1} << 31;
  if (iteration < 0 || cols < 0 || cols > kMaxCols)
    ThrowInvalid("mnemo_pi.prepared_columns",
                 fmt::format("implausible iteration {} / column count {}", iteration, cols));
  const bool active = r.U32("mnemo_pi.active") != 0;
  const bool pending = r.U32("mnemo_pi.pending_store") != 0;
  const bool g = kind_ == PolicyKind::kDiagGaussian;
  const Index c = static_cast<Index>(cols);
  Eigen::MatrixXf states = ReadMatrix(r, obs_dim_, c, c, "mnemo_pi.states");
  Eigen::MatrixXf old_mean = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.old_mean");
  Eigen::MatrixXf old_std = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.old_std");
  Eigen::MatrixXf old_probs = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.old_probs");
  Eigen::MatrixXf old_ls = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.old_log_softmax");
  Eigen::MatrixXf anchor_logp = ReadMatrix(r, 1, -1, c, "mnemo_pi.anchor_log_probs");
  Eigen::MatrixXf align_mean = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.align_mean");
  Eigen::MatrixXf align_std = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.align_std");
  Eigen::MatrixXf align_log = ReadMatrix(r, action_dim_, -1, c, "mnemo_pi.align_log");
  if (cols > 0 && (g ? old_mean.cols() != c || old_std.cols() != c : old_probs.cols() != c))
    ThrowInvalid("mnemo_pi.old_policy", "does not cover the prepared rollout");
  if (active &&
      (anchor_logp.cols() != c ||
       (options_.form == MnemoPiForm::kAlignKLPenalty &&
        (align_log.cols() != c || (g && (align_mean.cols() != c || align_std.cols() != c))))))
    ThrowInvalid("mnemo_pi.anchor_log_probs", "an active anchor does not cover the rollout");
  MnemoPiStats stats;
  stats.iteration = r.I64("mnemo_pi.stats.iteration");
  stats.active = r.U32("mnemo_pi.stats.active") != 0;
  for (double* x : {&stats.w2, &stats.kl_align_old, &stats.kl_old_align, &stats.retrieval_distance,
                    &stats.nearest_distance, &stats.memory_size, &stats.anchor_entropy,
                    &stats.policy_entropy, &stats.anchor_log_ratio})
    *x = r.F64("mnemo_pi.stats");
  stats.failures = r.I64("mnemo_pi.stats.failures");

  // Commit.
  memory_ = std::move(memory);
  fusion_rng_ = rng;
  iteration_ = iteration;
  prepared_cols_ = c;
  active_ = active;
  pending_store_ = pending;
  states_ = std::move(states);
  old_mean_ = std::move(old_mean);
  old_std_ = std::move(old_std);
  old_probs_ = std::move(old_probs);
  old_log_softmax_ = std::move(old_ls);
  anchor_logp_ = std::move(anchor_logp);
  align_.mean = std::move(align_mean);
  align_.std = std::move(align_std);
  align_log_ = std::move(align_log);
  stats_ = stats;
}

}  // namespace mnemo::agents
