// agents/nn save/load: bit-exact round trips of networks and Adam states (and identical
// continuation after a load), and refusal of records that do not fit, naming the field.
#include <gtest/gtest.h>

#include <cstring>
#include <sstream>
#include <string>

#include "agents/nn/adam.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

MlpOptions Actor(int hidden) {
  MlpOptions o;
  o.input_dim = 11;
  o.hidden = {hidden, hidden};
  o.output_dim = 3;
  o.head = OutputHead::kScaledTanh;
  o.action_low = {-1.0f, -1.0f, -0.5f};
  o.action_high = {1.0f, 1.0f, 0.5f};
  return o;
}

bool BitEqual(const Eigen::VectorXf& a, const Eigen::VectorXf& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

template <typename F>
void ExpectSerializeInvalid(F&& call, const std::string& field, const std::string& value) {
  try {
    call();
    ADD_FAILURE() << "no throw; expected field " << field;
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(field + ":", 0), 0u) << what;
    EXPECT_NE(what.find(value), std::string::npos) << what;
  }
}

TEST(NnSerialize, MlpRoundTripIsBitExact) {
  Mlp net(Actor(64));
  Rng rng(1);
  InitOrthogonal(net, std::sqrt(2.0), 0.01, 0.0f, rng);
  net.params()(5) = -0.0f;  // signed zero and a subnormal survive as bits
  net.params()(6) = 1e-40f;
  std::stringstream buffer;
  net.Save(buffer);
  Mlp copy(Actor(64));
  copy.Load(buffer);
  EXPECT_TRUE(BitEqual(copy.params(), net.params()));
  EXPECT_TRUE(std::signbit(copy.params()(5)));
}

TEST(NnSerialize, AdamRoundTripIsBitExactAndContinuesIdentically) {
  MlpOptions o;
  o.input_dim = 3;
  o.hidden = {8};
  o.output_dim = 1;
  Mlp a(o);
  Rng rng(2);
  InitPyTorchDefault(a, rng);
  Adam adam(a, AdamOptions{.learning_rate = 3e-4, .beta1 = 0.8, .beta2 = 0.99, .eps = 1e-7});
  for (int s = 0; s < 3; ++s) {
    for (Eigen::Index i = 0; i < a.num_params(); ++i)
      a.grads()(i) = static_cast<float>(rng.Normal());
    adam.Step(a);
  }
  std::stringstream buffer;
  a.Save(buffer);
  adam.Save(buffer);  // two records in one stream
  Mlp b(o);
  Adam restored(b);  // default options: Load restores the saved ones
  b.Load(buffer);
  restored.Load(buffer);
  EXPECT_EQ(restored.step_count(), 3);
  EXPECT_EQ(restored.options().beta1, 0.8);
  EXPECT_EQ(restored.options().learning_rate, 3e-4);
  EXPECT_TRUE(BitEqual(restored.exp_avg(), adam.exp_avg()));
  EXPECT_TRUE(BitEqual(restored.exp_avg_sq(), adam.exp_avg_sq()));
  // The next step, from the original and from the restored state, gives the same bits.
  for (Eigen::Index i = 0; i < a.num_params(); ++i) a.grads()(i) = static_cast<float>(rng.Normal());
  b.grads() = a.grads();
  adam.Step(a);
  restored.Step(b);
  EXPECT_TRUE(BitEqual(b.params(), a.params()));
}

TEST(NnSerialize, LoadOfAnotherArchitectureIsRefusedNamingTheField) {
  Mlp small(Actor(64));
  std::stringstream buffer;
  small.Save(buffer);
  const std::string bytes = buffer.str();
  Mlp big(Actor(256));
  Rng rng(3);
  InitPyTorchDefault(big, rng);
  const Eigen::VectorXf before = big.params();
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in(bytes);
        big.Load(in);
      },
      "mlp.hidden[0]", "stored 64, this network has 256");
  EXPECT_TRUE(BitEqual(big.params(), before));  // a failed load changes nothing

  MlpOptions other_bounds = Actor(64);
  other_bounds.action_high[2] = 0.75f;
  Mlp bounds(other_bounds);
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in(bytes);
        bounds.Load(in);
      },
      "mlp.action_high[2]", "0.75");

  MlpOptions tanh_hidden = Actor(64);
  tanh_hidden.activation = Activation::kTanh;
  Mlp act(tanh_hidden);
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in(bytes);
        act.Load(in);
      },
      "mlp.activation", "stored 1");
}

TEST(NnSerialize, TruncatedOrForeignRecordsAreRefused) {
  Mlp net(Actor(16));
  std::stringstream buffer;
  net.Save(buffer);
  const std::string bytes = buffer.str();
  Mlp target(Actor(16));
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in(bytes.substr(0, bytes.size() - 3));
        target.Load(in);
      },
      "mlp.params", "ended early");
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in("not a record at all");
        target.Load(in);
      },
      "mlp.magic", "MNEMO-NN");
  std::string wrong_version = bytes;
  wrong_version[8] = 9;  // the u32 after the 8-byte magic
  ExpectSerializeInvalid(
      [&] {
        std::istringstream in(wrong_version);
        target.Load(in);
      },
      "mlp.version", "got 9");
  // An Adam record is not a network, and a network's is not an Adam state.
  Adam adam(net);
  std::stringstream adam_bytes;
  adam.Save(adam_bytes);
  ExpectSerializeInvalid([&] { target.Load(adam_bytes); }, "mlp.kind", "got 2");
  std::istringstream net_bytes(bytes);
  ExpectSerializeInvalid([&] { adam.Load(net_bytes); }, "adam.kind", "got 1");
  // An Adam state for another parameter count.
  Adam other(7, AdamOptions{});
  std::stringstream other_bytes;
  other.Save(other_bytes);
  ExpectSerializeInvalid([&] { adam.Load(other_bytes); }, "adam.size", "stored 7");
}

}  // namespace
}  // namespace mnemo::nn
