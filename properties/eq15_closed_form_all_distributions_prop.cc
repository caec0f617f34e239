// eq15-closed-form, reading B: eq. 15 minimises over all of P(A), not only over Gaussians; with
// π^hist Gaussian (the barycentre of Alg. 3 line 18) the minimiser is the closed-form Gaussian π*.
//
// Test through transport maps (theory/prox_oracle.h): for any diffeomorphism T,
//   F(T) = E_{Y~hist} ‖T(Y) − Y‖² + ρ KL(T#hist ‖ π_θt) ≥ W_2²(T#hist, hist) + ρ KL(T#hist ‖ π_θt),
// with equality at the affine optimal map T* from π^hist to π*. So F(T* + δh) ≥ F(T*) for every
// smooth h — here non-separable sums of sines, with δ from 1e-4 up to 0.95 of the largest step
// that keeps T* + δh a diffeomorphism (the edge of the admissible set). And the first variation
// (the Euler–Lagrange equation 2(x − T(x)) + ρ∇log(π*/π_θt) = 0) vanishes.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <numbers>

#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "theory/prox_oracle.h"

namespace mnemo::properties {
namespace {

const bool kEq15ClosedFormAllDistributionsRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1516", /*overwrite=*/0) == 0;
}();

struct MapCase {
  DiagGaussian hist, anchor, optimum;
  double rho = 0.0, delta = 0.0;
  theory::MapPerturbation h;
};

MapCase DrawMapCase() {
  MapCase mc;
  const int d = *IntInRange(1, 2);
  mc.hist = {Eigen::VectorXd(d), Eigen::VectorXd(d)};
  mc.anchor = mc.hist;
  for (int j = 0; j < d; ++j) {
    mc.hist.mean(j) = *DoubleInRange(-5, 5);
    mc.hist.std(j) = std::pow(10.0, *DoubleInRange(-1, 1));
    mc.anchor.mean(j) = *DoubleInRange(-5, 5);
    mc.anchor.std(j) = std::pow(10.0, *DoubleInRange(-1, 1));
  }
  mc.rho = mc.anchor.std(0) * mc.anchor.std(0) * std::pow(10.0, *DoubleInRange(-3, 3));
  mc.optimum = GaussianProx(mc.hist, mc.anchor, mc.rho, ProxKL::kForward).minimiser;
  mc.h.components.resize(d);
  const int terms = *IntInRange(1, 3);
  for (int j = 0; j < d; ++j)
    for (int t = 0; t < terms; ++t) {
      theory::SineTerm s;
      s.amplitude = mc.optimum.std(j) * *DoubleInRange(-1, 1);
      s.frequency = Eigen::VectorXd(d);
      for (int l = 0; l < d; ++l) s.frequency(l) = *DoubleInRange(-2, 2);
      s.phase = *DoubleInRange(0, 2 * std::numbers::pi);
      mc.h.components[j].push_back(s);
    }
  const double lipschitz = theory::MapPerturbationLipschitzBound(mc.h, mc.hist, mc.optimum);
  RC_PRE(lipschitz > 0.0);
  mc.delta = std::pow(10.0, *DoubleInRange(-4, std::log10(0.95))) / lipschitz;
  return mc;
}

void Eq15ClosedFormAllDistributionsLog(const MapCase& mc) {
  RC_LOG() << std::setprecision(17) << "hist " << mc.hist.mean.transpose() << " / "
           << mc.hist.std.transpose() << "; anchor " << mc.anchor.mean.transpose() << " / "
           << mc.anchor.std.transpose() << "; rho " << mc.rho << "; delta " << mc.delta << "\n";
  for (std::size_t j = 0; j < mc.h.components.size(); ++j)
    for (const auto& t : mc.h.components[j])
      RC_LOG() << std::setprecision(17) << "h_" << j << " += " << t.amplitude << " sin(<"
               << t.frequency.transpose() << ", z> + " << t.phase << ")\n";
}

RC_GTEST_PROP(Eq15ClosedFormAllDistributions, NoTransportMapPerturbationLowersTheObjective, ()) {
  const MapCase mc = DrawMapCase();
  Eq15ClosedFormAllDistributionsLog(mc);
  const theory::MapObjectiveChange c = theory::TransportMapObjectiveChange(
      mc.hist, mc.anchor, mc.rho, mc.optimum, mc.h, mc.delta, 40);
  RC_LOG() << std::setprecision(17) << "change " << c.change << " scale " << c.scale << "\n";
  RC_ASSERT(c.change >= -1e-11 * c.scale);
}

RC_GTEST_PROP(Eq15ClosedFormAllDistributions, FirstVariationVanishesAtTheClosedForm, ()) {
  const MapCase mc = DrawMapCase();
  Eq15ClosedFormAllDistributionsLog(mc);
  const theory::MapObjectiveChange c = theory::TransportMapObjectiveChange(
      mc.hist, mc.anchor, mc.rho, mc.optimum, mc.h, mc.delta, 40);
  RC_LOG() << std::setprecision(17) << "first variation " << c.first_variation << " scale "
           << c.scale << "\n";
  RC_ASSERT(std::abs(c.first_variation) <= 1e-10 * c.scale);
}

// The same test must fail for a Gaussian that is not the minimiser: shifting π* by a tenth of a
// standard deviation (and T* with it) makes some perturbation — the constant one, h = e_1 — lower
// F.
TEST(Eq15ClosedFormAllDistributions, PerturbationTestDetectsANonMinimiser) {
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Constant(1, 2.0)};
  const DiagGaussian anchor{Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 0.5)};
  DiagGaussian wrong = GaussianProx(hist, anchor, 0.7, ProxKL::kForward).minimiser;
  wrong.mean(0) += 0.1 * wrong.std(0);
  theory::MapPerturbation h;
  h.components = {{theory::SineTerm{1.0, Eigen::VectorXd::Constant(1, 0.0), std::numbers::pi / 2}}};
  const theory::MapObjectiveChange c =
      theory::TransportMapObjectiveChange(hist, anchor, 0.7, wrong, h, -0.05 * wrong.std(0), 40);
  EXPECT_LT(c.change, -1e-6 * c.scale);
}

}  // namespace
}  // namespace mnemo::properties
