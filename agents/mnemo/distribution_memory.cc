#include "agents/mnemo/distribution_memory.h"

#include <fmt/format.h>

#include <cmath>
#include <istream>
#include <limits>
#include <ostream>
#include <string>

#include "agents/buffers/record_tag.h"
#include "agents/mnemo/float_checks.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;

constexpr char kDistributionMemoryMagic[] = "MNEMO-PM";
constexpr std::uint32_t kDistributionMemoryVersion = 1;

Index ValueDim(PolicyKind kind, Index action_dim) {
  RequireNonEmpty(action_dim, "action_dim");
  return kind == PolicyKind::kDiagGaussian ? 2 * action_dim : action_dim;  // [μ, σ] or p
}

// The Gaussian items' checks: finite means, finite positive stds, ‖μ‖² + ‖σ‖² bounded.
void RequireGaussianItems(const Eigen::Ref<const Eigen::MatrixXf>& means,
                          const Eigen::Ref<const Eigen::MatrixXf>& stds) {
  RequireColumnsFloat32Safe(means, "means");
  RequireColumnsFloat32Safe(stds, "stds");
  for (Index j = 0; j < stds.cols(); ++j) {
    double sq = 0.0;
    for (Index r = 0; r < stds.rows(); ++r) {
      const float s = stds(r, j);
      if (!(s > 0.0f))
        ThrowInvalid("stds", fmt::format("column {} row {}: must be > 0 (got {})", j, r,
                                         FormatNumber(static_cast<double>(s))));
      sq += static_cast<double>(s) * s + static_cast<double>(means(r, j)) * means(r, j);
    }
    if (sq > kMaxSquaredNorm)
      ThrowInvalid("means", fmt::format("column {}: ‖μ‖² + ‖σ‖² = {} exceeds {}", j,
                                        FormatNumber(sq), FormatNumber(kMaxSquaredNorm)));
  }
}

void RequireProbabilityColumns(const Eigen::Ref<const Eigen::MatrixXf>& probs) {
  RequireFiniteFloat(probs, "probs");
  const double tol = ProbabilitySumTolerance(probs.rows());
  for (Index j = 0; j < probs.cols(); ++j) {
    double sum = 0.0;
    for (Index r = 0; r < probs.rows(); ++r) {
      const float p = probs(r, j);
      if (p < 0.0f)
        ThrowInvalid("probs", fmt::format("column {} row {}: must be >= 0 (got {})", j, r,
                                          FormatNumber(static_cast<double>(p))));
      sum += p;
    }
    if (!(std::abs(sum - 1.0) <= tol))
      ThrowInvalid("probs", fmt::format("column {}: must sum to 1 within {} (got sum {})", j,
                                        FormatNumber(tol), FormatNumber(sum)));
  }
}

}  // namespace

double ProbabilitySumTolerance(Eigen::Index n) {
  return 1e-5 + 4.0 * static_cast<double>(n) * 0x1p-24;
}

DistributionMemory::DistributionMemory(PolicyKind kind,
                                       Eigen::Index state_dim,
                                       Eigen::Index action_dim,
                                       EvolutionTraceOptions options)
    : kind_(kind),
      action_dim_(action_dim),
      items_(state_dim, ValueDim(kind, action_dim), options) {}

void DistributionMemory::Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
                                const Eigen::Ref<const Eigen::MatrixXf>& means,
                                const Eigen::Ref<const Eigen::MatrixXf>& stds) {
  if (kind_ != PolicyKind::kDiagGaussian)
    ThrowInvalid("kind", "this memory holds categorical items: insert (states, probs)");
  RequireSize(states.rows(), state_dim(), "states rows");
  RequireSize(means.rows(), action_dim_, "means rows");
  RequireSize(stds.rows(), action_dim_, "stds rows");
  RequireSize(means.cols(), states.cols(), "means cols");
  RequireSize(stds.cols(), states.cols(), "stds cols");
  RequireColumnsFloat32Safe(states, "states");
  RequireGaussianItems(means, stds);
  const Index n = states.cols();
  if (staging_.rows() != 2 * action_dim_ || staging_.cols() < n)
    staging_.resize(2 * action_dim_, n);             // grows once per batch size
  staging_.topLeftCorner(action_dim_, n) = means;    // θ_i = (μ_i, ·), Alg. 3 line 8
  staging_.bottomLeftCorner(action_dim_, n) = stds;  // θ_i = (·, σ_i)
  items_.Insert(states, staging_.leftCols(n));       // Alg. 3 line 12: push (s_t, θ_t)
}

void DistributionMemory::Insert(const Eigen::Ref<const Eigen::MatrixXf>& states,
                                const Eigen::Ref<const Eigen::MatrixXf>& probs) {
  if (kind_ != PolicyKind::kCategorical)
    ThrowInvalid("kind", "this memory holds Gaussian items: insert (states, means, stds)");
  RequireSize(states.rows(), state_dim(), "states rows");
  RequireSize(probs.rows(), action_dim_, "probs rows");
  RequireSize(probs.cols(), states.cols(), "probs cols");
  RequireColumnsFloat32Safe(states, "states");
  RequireProbabilityColumns(probs);
  items_.Insert(states, probs);  // Alg. 3 line 12: push (s_t, p_t)
}

Eigen::VectorXf DistributionMemory::State(std::size_t logical) const {
  return items_.keys().row(static_cast<Index>(items_.Slot(logical))).transpose();
}

Eigen::VectorXf DistributionMemory::Mean(std::size_t logical) const {
  MNEMO_CHECK(kind_ == PolicyKind::kDiagGaussian) << "Mean of a categorical memory";
  return items_.values()
      .row(static_cast<Index>(items_.Slot(logical)))
      .head(action_dim_)
      .transpose();
}

Eigen::VectorXf DistributionMemory::Std(std::size_t logical) const {
  MNEMO_CHECK(kind_ == PolicyKind::kDiagGaussian) << "Std of a categorical memory";
  return items_.values()
      .row(static_cast<Index>(items_.Slot(logical)))
      .tail(action_dim_)
      .transpose();
}

Eigen::VectorXf DistributionMemory::Probs(std::size_t logical) const {
  MNEMO_CHECK(kind_ == PolicyKind::kCategorical) << "Probs of a Gaussian memory";
  return items_.values().row(static_cast<Index>(items_.Slot(logical))).transpose();
}

void DistributionMemory::Save(std::ostream& out) const {
  agents::WriteRecordTag(out, kDistributionMemoryMagic, kDistributionMemoryVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(kind_));
  w.U64(static_cast<std::uint64_t>(state_dim()));
  w.U64(static_cast<std::uint64_t>(action_dim_));
  w.U64(items_.capacity());
  w.U32(static_cast<std::uint32_t>(items_.options().eviction));
  w.U64(items_.options().seed);
  const std::size_t n = items_.size();
  const bool ring = items_.options().eviction == Eviction::kFifo && n == items_.capacity() && n > 0;
  w.U64(n);
  w.U64(ring ? items_.Slot(0) : 0);  // the FIFO's oldest slot
  w.U64(items_.pushes());
  Eigen::VectorXf row_s(state_dim()), row_v(items_.action_dim());
  for (std::size_t slot = 0; slot < n; ++slot) {
    row_s = items_.keys().row(static_cast<Index>(slot)).transpose();
    row_v = items_.values().row(static_cast<Index>(slot)).transpose();
    w.F32s(row_s.data(), static_cast<std::size_t>(row_s.size()));
    w.F32s(row_v.data(), static_cast<std::size_t>(row_v.size()));
  }
  nn::BinaryWriter(out).String(items_.rng().Save());
}

void DistributionMemory::Load(std::istream& in) {
  const std::string record = "distribution_memory";
  agents::ReadRecordTag(in, kDistributionMemoryMagic, kDistributionMemoryVersion, record);
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(kind_), record + ".kind", "memory");
  r.ExpectU64(static_cast<std::uint64_t>(state_dim()), record + ".state_dim", "memory");
  r.ExpectU64(static_cast<std::uint64_t>(action_dim_), record + ".action_dim", "memory");
  r.ExpectU64(items_.capacity(), record + ".capacity", "memory");
  r.ExpectU32(static_cast<std::uint32_t>(items_.options().eviction), record + ".eviction",
              "memory");
  r.ExpectU64(items_.options().seed, record + ".seed", "memory");
  const std::uint64_t n = r.U64(record + ".size");
  if (n > items_.capacity())
    ThrowInvalid(record + ".size",
                 fmt::format("must be <= capacity {} (got {})", items_.capacity(), n));
  const std::uint64_t head = r.U64(record + ".head");
  const std::uint64_t pushes = r.U64(record + ".pushes");
  Eigen::MatrixXf keys(state_dim(), static_cast<Index>(n));
  Eigen::MatrixXf values(items_.action_dim(), static_cast<Index>(n));
  for (Index slot = 0; slot < keys.cols(); ++slot) {
    r.F32s(keys.col(slot).data(), static_cast<std::size_t>(keys.rows()), record + ".states");
    r.F32s(values.col(slot).data(), static_cast<std::size_t>(values.rows()), record + ".values");
  }
  const std::string rng_state = nn::BinaryReader(in).String(record + ".rng");
  // The items must be what Insert accepts.
  try {
    if (kind_ == PolicyKind::kDiagGaussian)
      RequireGaussianItems(values.topRows(action_dim_), values.bottomRows(action_dim_));
    else
      RequireProbabilityColumns(values);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(record + "." + e.what());
  }
  // Everything read and checked: restore into a copy, then commit.
  GradientMemory items = items_;
  items.RestoreState(keys, values, static_cast<std::size_t>(head), pushes);
  items.rng().Restore(rng_state, record + ".rng");
  items_ = std::move(items);
}

const char* ToString(PolicyKind kind) {
  switch (kind) {
    case PolicyKind::kDiagGaussian:
      return "gaussian";
    case PolicyKind::kCategorical:
      return "categorical";
  }
  return "?";
}

PolicyKind ParsePolicyKind(std::string_view name, std::string_view field) {
  if (name == "gaussian") return PolicyKind::kDiagGaussian;
  if (name == "categorical") return PolicyKind::kCategorical;
  ThrowInvalid(field, fmt::format("must be gaussian or categorical (got \"{}\")", name));
}

}  // namespace mnemo::batched
