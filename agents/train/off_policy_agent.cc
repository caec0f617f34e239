#include "agents/train/off_policy_agent.h"

#include <cmath>
#include <limits>
#include <utility>

#include "agents/ddpg/ddpg.h"
#include "agents/td3/td3.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

bool Finite(const nn::Mlp& net) {
  return net.params().allFinite();
}

// ∇_a Q(s, μ(s)) for one observation: actor forward, critic forward on [s; μ(s)], critic backward
// with dL/dQ = 1 and no parameter gradient; the action rows of dL/dx are the answer.
class SingleStateGradient {
 public:
  SingleStateGradient(int obs_dim, int action_dim)
      : obs_dim_(obs_dim), input_(obs_dim + action_dim, 1), one_(1, 1) {
    one_.setOnes();
  }

  void Compute(nn::Mlp& actor,
               nn::Mlp& critic,
               const Eigen::Ref<const Eigen::VectorXd>& obs,
               Eigen::Ref<Eigen::VectorXd> gradient) {
    input_.topRows(obs_dim_) = obs.cast<float>();
    input_.bottomRows(input_.rows() - obs_dim_) = actor.Forward(input_.topRows(obs_dim_));
    critic.Forward(input_);
    critic.Backward(one_, nn::ParamGrad::kSkip, /*want_input_grad=*/true);
    gradient = critic.input_grad().bottomRows(input_.rows() - obs_dim_).cast<double>();
  }

 private:
  int obs_dim_;
  Eigen::MatrixXf input_;  // [s; μ(s)], (obs + act) × 1
  Eigen::MatrixXf one_;    // dL/dQ = 1
};

class TD3Agent final : public OffPolicyAgent {
 public:
  TD3Agent(int obs_dim,
           const Eigen::VectorXd& low,
           const Eigen::VectorXd& high,
           const TD3Options& options,
           Rng& init_rng)
      : td3_(obs_dim, low, high, options, init_rng),
        single_(obs_dim, static_cast<int>(low.size())) {}

  void RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) override {
    td3_.RandomAction(rng, action);
  }
  void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
               Rng& rng,
               Eigen::Ref<Eigen::VectorXd> action) override {
    td3_.Explore(obs, rng, action);
  }
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    td3_.Act(obs, action);
  }
  UpdateRecord Update(const ReplayBatch& batch,
                      Rng& rng,
                      ActionGradientTransform* transform) override {
    const TD3UpdateStats s = td3_.Update(batch, rng, transform);
    return {s.qf1_loss, s.qf2_loss, s.qf1_mean, s.qf2_mean, s.actor_updated, s.actor_loss};
  }
  void ActionGradientAt(const Eigen::Ref<const Eigen::VectorXd>& obs,
                        Eigen::Ref<Eigen::VectorXd> gradient) override {
    single_.Compute(td3_.actor(), td3_.qf1(), obs, gradient);
  }
  bool AllFinite() const override {
    auto& t = const_cast<TD3&>(td3_);
    return Finite(t.actor()) && Finite(t.qf1()) && Finite(t.qf2()) && Finite(t.actor_target()) &&
           Finite(t.qf1_target()) && Finite(t.qf2_target());
  }
  bool HasSecondCritic() const override { return true; }
  void Save(std::ostream& out) const override { td3_.Save(out); }
  void Load(std::istream& in) override { td3_.Load(in); }
  int batch_size() const override { return td3_.options().batch_size; }
  std::int64_t buffer_size() const override { return td3_.options().buffer_size; }
  std::int64_t learning_starts() const override { return td3_.options().learning_starts; }

 private:
  TD3 td3_;
  SingleStateGradient single_;
};

class DDPGAgent final : public OffPolicyAgent {
 public:
  DDPGAgent(int obs_dim,
            const Eigen::VectorXd& low,
            const Eigen::VectorXd& high,
            const DDPGOptions& options,
            Rng& init_rng)
      : ddpg_(obs_dim, low, high, options, init_rng),
        single_(obs_dim, static_cast<int>(low.size())) {}

  void RandomAction(Rng& rng, Eigen::Ref<Eigen::VectorXd> action) override {
    ddpg_.RandomAction(rng, action);
  }
  void Explore(const Eigen::Ref<const Eigen::VectorXd>& obs,
               Rng& rng,
               Eigen::Ref<Eigen::VectorXd> action) override {
    ddpg_.Explore(obs, rng, action);
  }
  void Act(const Eigen::Ref<const Eigen::VectorXd>& obs,
           Eigen::Ref<Eigen::VectorXd> action) override {
    ddpg_.Act(obs, action);
  }
  UpdateRecord Update(const ReplayBatch& batch,
                      Rng& rng,
                      ActionGradientTransform* transform) override {
    const DDPGUpdateStats s = ddpg_.Update(batch, rng, transform);
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    return {s.qf1_loss, kNone, s.qf1_mean, kNone, s.actor_updated, s.actor_loss};
  }
  void ActionGradientAt(const Eigen::Ref<const Eigen::VectorXd>& obs,
                        Eigen::Ref<Eigen::VectorXd> gradient) override {
    single_.Compute(ddpg_.actor(), ddpg_.qf1(), obs, gradient);
  }
  bool AllFinite() const override {
    auto& d = const_cast<DDPG&>(ddpg_);
    return Finite(d.actor()) && Finite(d.qf1()) && Finite(d.actor_target()) &&
           Finite(d.qf1_target());
  }
  bool HasSecondCritic() const override { return false; }
  void Save(std::ostream& out) const override { ddpg_.Save(out); }
  void Load(std::istream& in) override { ddpg_.Load(in); }
  int batch_size() const override { return ddpg_.options().batch_size; }
  std::int64_t buffer_size() const override { return ddpg_.options().buffer_size; }
  std::int64_t learning_starts() const override { return ddpg_.options().learning_starts; }

 private:
  DDPG ddpg_;
  SingleStateGradient single_;
};

}  // namespace

std::unique_ptr<OffPolicyAgent> MakeOffPolicyAgent(const TrainConfig& config,
                                                   int obs_dim,
                                                   const Eigen::VectorXd& action_low,
                                                   const Eigen::VectorXd& action_high,
                                                   Rng& init_rng) {
  switch (config.algo) {
    case Algo::kTd3:
      return std::make_unique<TD3Agent>(obs_dim, action_low, action_high, config.td3, init_rng);
    case Algo::kDdpg:
      return std::make_unique<DDPGAgent>(obs_dim, action_low, action_high, config.ddpg, init_rng);
    case Algo::kPpo:    // on-policy: agents/train/on_policy_trainer.h
    case Algo::kMappo:  // on-policy, multi-agent: agents/train/mappo_trainer.h
      break;
  }
  MNEMO_CHECK(false) << "unknown Algo " << static_cast<int>(config.algo);
  return nullptr;
}

}  // namespace mnemo::agents
