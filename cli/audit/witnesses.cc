// The generator of the audit's portable witnesses (witnesses.h, docs/audit-witnesses.md).
//
// A script is: the prelude (the comparison helpers), the Python function of every witness kind the
// claim's readings use, then one block per covered reading: the reading's counterexample as the
// ledger has it (JSON, verbatim) and a call of its kind's function. The kinds know formulas, never
// numbers.
#include "cli/audit/witnesses.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <set>
#include <string_view>

#include "cli/audit/witnesses_kinds.h"
#include "cli/common/output_file.h"
#include "core/errors.h"

namespace mnemo::audit {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kPrelude = R"PY(import json
import sys
from fractions import Fraction

import numpy as np

# Recomputed sides and derived numbers must match the ledger's to this relative tolerance (the
# ledger stores doubles; exact rationals are compared after rounding to a double).
RTOL = 1e-9
RESULTS = []


def close(x, y, rtol=RTOL):
    x, y = float(x), float(y)
    return abs(x - y) <= rtol * max(abs(x), abs(y), 1e-300)


def holds(relation, lhs, rhs):
    if relation == "<=":
        return lhs <= rhs
    if relation == "<":
        return lhs < rhs
    if relation == ">=":
        return lhs >= rhs
    if relation == ">":
        return lhs > rhs
    if relation == "=":
        return lhs == rhs
    raise ValueError("unknown relation " + relation)


def record(ok, text):
    print(("ok   " if ok else "FAIL ") + text)
    RESULTS.append(bool(ok))


def close_to(x, y, atol):
    """close(x, y), or |x - y| <= atol (for sides computed by an iteration that stops at a
    tolerance: the kind derives atol from it)."""
    return close(x, y) or abs(float(x) - float(y)) <= atol


def check(label, relation, lhs, rhs, expect, ledger=None, atol=0.0):
    """expect "violated" (a counterexample) or "holds" (a corrected statement). With `ledger`, the
    recomputed sides must also match the ledger's lhs and rhs (to RTOL, or to `atol`)."""
    ok = holds(relation, lhs, rhs) == (expect == "holds")
    detail = ""
    if ledger is not None:
        same = close_to(lhs, ledger["lhs"], atol) and close_to(rhs, ledger["rhs"], atol)
        ok = ok and same
        detail = "; ledger lhs %.17g, rhs %.17g%s" % (
            ledger["lhs"], ledger["rhs"], "" if same else " (MISMATCH)")
    record(ok, "%s: lhs %.17g %s rhs %.17g (expected: %s)%s" % (
        label, float(lhs), relation, float(rhs), expect, detail))


def consistent(label, recomputed, stored, rtol=RTOL):
    """A derived number the ledger stores equals its recomputation from the others."""
    record(close(recomputed, stored, rtol),
           "%s: recomputed %.17g, ledger %.17g" % (label, float(recomputed), float(stored)))


def same_vector(label, recomputed, stored, atol=0.0):
    """A vector or matrix the ledger stores equals its recomputation, entrywise to RTOL relative
    (absolute below 1) plus `atol`."""
    a, b = np.asarray(recomputed, dtype=float), np.asarray(stored, dtype=float)
    ok = a.shape == b.shape and bool(
        np.all(np.abs(a - b) <= RTOL * np.maximum(np.abs(b), 1.0) + atol))
    record(ok, "%s: recomputed %s, ledger %s" % (label, np.round(a, 12).tolist(), b.tolist()))


def premise(label, condition):
    record(condition, "premise: " + label)
)PY";

constexpr std::string_view kEnd = R"PY(
failed = RESULTS.count(False)
print("%s: %d of %d checks reproduce" % (CLAIM, len(RESULTS) - failed, len(RESULTS)))
sys.exit(1 if failed or not RESULTS else 0)
)PY";

// Witness kind: closed-form W2 and KL between diagonal Gaussians ((B5)).
constexpr std::string_view kGaussianTransportEntropy = R"PY(

def gaussian(g):
    return np.asarray(g["mean"], dtype=float), np.asarray(g["std"], dtype=float)


def w2_squared(a, b):
    """W2^2 between diagonal Gaussians: |mu_a - mu_b|^2 + |sigma_a - sigma_b|^2."""
    ma, sa = gaussian(a)
    mb, sb = gaussian(b)
    return float(np.sum((ma - mb) ** 2) + np.sum((sa - sb) ** 2))


def kl(a, b):
    """KL(a || b) between diagonal Gaussians: per coordinate log(sb/sa) + (sa^2 + (ma - mb)^2) /
    (2 sb^2) - 1/2, written with r = sa/sb as ((r - 1)(r + 1) - 2 log r)/2 + (ma - mb)^2/(2 sb^2)
    (no cancellation at sa = sb)."""
    ma, sa = gaussian(a)
    mb, sb = gaussian(b)
    r = sa / sb
    return float(np.sum(((r - 1) * (r + 1) - 2 * np.log(r)) / 2 + (ma - mb) ** 2 / (2 * sb**2)))


def transport_entropy(w, label, constant):
    """(B5): W2^2(first, second) <= c KL(first || second); `constant` says how the reading picks
    c: "candidate" (a candidate c_TE, with the construction s^2 = c_TE) or "first_std"
    (c = 2 max_j sigma_j^2 of the first argument)."""
    v = w["values"]
    lhs = w2_squared(v["first"], v["second"])
    divergence = kl(v["first"], v["second"])
    if constant == "candidate":
        c = v["c_TE_candidate"]
        premise("equal stds s with s^2 = c_TE_candidate",
                v["first"]["std"] == v["second"]["std"]
                and all(close(s * s, c) for s in v["first"]["std"]))
    else:
        c = 2 * max(s * s for s in v["first"]["std"])
        consistent("c_TE = 2 max_j sigma_j^2 (first argument)", c, v["c_TE"])
    if "W2_squared" in v:
        consistent("W2_squared", lhs, v["W2_squared"])
    if "KL_first_second" in v:
        consistent("KL_first_second", divergence, v["KL_first_second"])
    check(label, w["relation"], lhs, c * divergence, "violated", w)
    # The corrected statement: c_TE = 2 max_j sigma'_j^2 of the second argument (Talagrand's T2
    # for the Gaussian reference), equality for a mean shift at equal stds.
    c_corrected = 2 * max(s * s for s in v["second"]["std"])
    check(label + " | corrected: c_TE = 2 max_j sigma'_j^2 (second argument)", "<=", lhs,
          c_corrected * divergence * (1 + 1e-12), "holds")
)PY";

// Witness kind: the exact rational variance ratio of (B.1).
constexpr std::string_view kB1VarianceRatio = R"PY(

def b1_variance_ratio(w, label):
    """(B.1b)'s upper end: Var((1-beta) g_hat + beta g_bar)/Var(g_hat) <= 1, with
    Var(.) = (1-beta)^2 var_xi + beta^2 var_zeta + 2 beta (1-beta) rho std_xi std_zeta, evaluated
    exactly in rationals from the ledger's doubles."""
    v = {k: Fraction(x) for k, x in w["values"].items()}
    b, rho = v["beta_mix"], v["rho_corr"]
    premise("0 < beta < 1", 0 < b < 1)
    premise("rho >= 0", rho >= 0)
    premise("kappa < 1", v["kappa_var"] < 1)
    premise("(A2): Var xi <= sigma^2", v["var_xi"] <= v["sigma2_noise"])
    premise("(A2): Var zeta <= kappa sigma^2", v["var_zeta"] <= v["kappa_var"] * v["sigma2_noise"])
    consistent("std_xi^2 = var_xi", v["std_xi"] ** 2, v["var_xi"])
    consistent("std_zeta^2 = var_zeta", v["std_zeta"] ** 2, v["var_zeta"])
    consistent("sqrt_kappa^2 = kappa_var", v["sqrt_kappa"] ** 2, v["kappa_var"])
    lhs = ((1 - b) ** 2 * v["var_xi"] + b**2 * v["var_zeta"]
           + 2 * b * (1 - b) * rho * v["std_xi"] * v["std_zeta"]) / v["var_xi"]
    check(label, w["relation"], lhs, Fraction(1), "violated", w)
    # The corrected statement: with the ACTUAL ratio kappa_t = Var zeta / Var xi the ratio lies in
    # [(1 - beta - beta sqrt(kappa_t))^2, (1 - beta + beta sqrt(kappa_t))^2].
    kappa_t = float(v["var_zeta"] / v["var_xi"])
    lower = (1 - float(b) - float(b) * np.sqrt(kappa_t)) ** 2
    upper = (1 - float(b) + float(b) * np.sqrt(kappa_t)) ** 2
    check(label + " | corrected: ratio <= (1 - beta + beta sqrt(kappa_t))^2", "<=", float(lhs),
          upper * (1 + 1e-12), "holds")
    check(label + " | corrected: ratio >= (1 - beta - beta sqrt(kappa_t))^2", ">=", float(lhs),
          lower * (1 - 1e-12), "holds")
)PY";

// Witness kind: the exact rational second moment of (B.2).
constexpr std::string_view kB2SecondMoment = R"PY(

def b2_second_moment(w, label):
    """(B.2): E|d|^2 <= |g + beta b|^2 + chi sigma^2 with d = g + beta b + (1-beta) xi + beta zeta,
    chi = (1-beta)^2 + beta^2 kappa + 2 beta (1-beta) rho sqrt(kappa) ((B.1a)); E|d|^2 =
    |g + beta b|^2 + (1-beta)^2 E|xi|^2 + beta^2 E|zeta|^2 + 2 beta (1-beta) E<xi, zeta>, all in
    exact rationals from the ledger's doubles. RV: vector moments (std_xi_norm, std_zeta_norm,
    E<xi,zeta> = rho std_xi_norm std_zeta_norm); RC: per coordinate (std_xi, std_zeta, Corr = rho)."""
    v = w["values"]
    q = lambda x: Fraction(x)
    b, rho, kappa, s2 = q(v["beta_mix"]), q(v["rho_corr"]), q(v["kappa_var"]), q(v["sigma2_noise"])
    root = q(v["sqrt_kappa"])
    mean = [q(gi) + b * q(bi) for gi, bi in zip(v["g"], v["b"])]
    mean2 = sum(m * m for m in mean)
    consistent("B2 = |b|^2", sum(q(bi) ** 2 for bi in v["b"]), v["B2"])
    consistent("sqrt_kappa^2 = kappa_var", root**2, kappa)
    if "std_xi" in v:
        sx, sz = [q(x) for x in v["std_xi"]], [q(x) for x in v["std_zeta"]]
        tx, tz = v["t_xi"], v["t_zeta"]
        consistent("std_xi[0] = (1 - t_xi^2)/(1 + t_xi^2)", (1 - tx * tx) / (1 + tx * tx), sx[0])
        consistent("std_xi[1] = 2 t_xi/(1 + t_xi^2)", 2 * tx / (1 + tx * tx), sx[1])
        consistent("std_zeta[1] = sqrt_kappa 2 t_zeta/(1 + t_zeta^2)",
                   float(root) * 2 * tz / (1 + tz * tz), sz[1])
        exi2, ezeta2 = sum(x * x for x in sx), sum(z * z for z in sz)
        cross = rho * sum(x * z for x, z in zip(sx, sz))
        premise("(A2) equalities: E|xi|^2 = sigma^2", close(exi2, s2))
        premise("(A2) equalities: E|zeta|^2 = kappa sigma^2", close(ezeta2, kappa * s2))
    else:
        exi2, ezeta2 = q(v["std_xi_norm"]) ** 2, q(v["std_zeta_norm"]) ** 2
        cross = rho * q(v["std_xi_norm"]) * q(v["std_zeta_norm"])
        premise("(A2): E|xi|^2 <= sigma^2", exi2 <= s2)
        premise("(A2): E|zeta|^2 <= kappa sigma^2 (to rounding)", float(ezeta2) <= float(kappa * s2) * (1 + 1e-12))
    premise("-1 <= rho <= 1", -1 <= rho <= 1)
    premise("0 < beta < 1", 0 < b < 1)
    lhs = mean2 + (1 - b) ** 2 * exi2 + b**2 * ezeta2 + 2 * b * (1 - b) * cross
    chi = (1 - b) ** 2 + b**2 * kappa + 2 * b * (1 - b) * rho * root
    check(label, w["relation"], lhs, mean2 + chi * s2, "violated", w)
    # The corrected statement: chi -> chi+ with max(rho, 0) in place of rho.
    chi_plus = (1 - b) ** 2 + b**2 * kappa + 2 * b * (1 - b) * max(rho, 0) * root
    check(label + " | corrected: chi+ = chi(beta, kappa, max(rho, 0))", "<=", float(lhs),
          float(mean2 + chi_plus * s2) * (1 + 1e-12), "holds")
)PY";

// Witness kind: the forward-KL prox of eq. 15 in closed form (used by the memory operator and by
// Alg. 3's alignment).
constexpr std::string_view kForwardProx = R"PY(

def forward_prox(hist, anchor, rho):
    """eq. 15, forward KL, per state and coordinate (gaussian_prox.h):
    m* = (2 s_a^2 m_h + rho m_a) / (2 s_a^2 + rho), s* the positive root of
    (2 + rho/s_a^2) s^2 - 2 s_h s - rho = 0."""
    mh, sh = np.asarray(hist["mean"], dtype=float), np.asarray(hist["std"], dtype=float)
    ma, sa = np.asarray(anchor["mean"], dtype=float), np.asarray(anchor["std"], dtype=float)
    m = (2 * sa**2 * mh + rho * ma) / (2 * sa**2 + rho)
    a = 2 + rho / sa**2
    s = (sh + np.sqrt(sh**2 + a * rho)) / a
    return {"mean": m, "std": s}
)PY";

// Witness kind: the memory operator M_π with the prox of the ledger's KL direction, and
// Φ_η = (1 − η)T + ηM_π (C.1, C.2, C.3's proof step, fixed-point).
constexpr std::string_view kProxMemory = R"PY(

def w2bar(p, q):
    """W-bar_2 over a uniform state distribution: sqrt(mean_s sum_j (dmu^2 + dsigma^2)); rows are
    states, columns coordinates."""
    dm = np.asarray(p["mean"], dtype=float) - np.asarray(q["mean"], dtype=float)
    ds = np.asarray(p["std"], dtype=float) - np.asarray(q["std"], dtype=float)
    return float(np.sqrt(np.mean(np.sum(dm**2 + ds**2, axis=1))))


def same_policy(label, recomputed, stored):
    """A policy the ledger stores equals its recomputation (entrywise, relative RTOL)."""
    for key in ("mean", "std"):
        a = np.asarray(recomputed[key], dtype=float)
        b = np.asarray(stored[key], dtype=float)
        ok = a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL * np.maximum(np.abs(b), 1.0)))
        record(ok, "%s.%s: recomputed %s, ledger %s" % (label, key, a.tolist(), b.tolist()))


def memory_premises(v):
    premise("kl = forward or reverse", v["kl"] in ("forward", "reverse"))
    premise("uniform state distribution", v.get("state_distribution", "uniform") == "uniform")
    premise("eps_retrieval = 0 (nu fixed)", v.get("eps_retrieval", 0) == 0)


def memory_op(v, pi):
    """M[pi] = prox(hist = nu, anchor = pi, rho = lambda) in the ledger's KL direction."""
    return prox(v["kl"], v["memory_nu"], pi, v["lambda_prox"])


def memory_contraction(w, label):
    """Lemma C.1: W-bar_2(M[pi], M[pi']) <= W-bar_2(pi, pi')/(1 + lambda) + c1 eps_t, eps_t = 0."""
    v = w["values"]
    memory_premises(v)
    lam = v["lambda_prox"]
    m, m_prime = memory_op(v, v["pi"]), memory_op(v, v["pi_prime"])
    same_policy("M_pi", m, v["M_pi"])
    same_policy("M_pi_prime", m_prime, v["M_pi_prime"])
    consistent("gamma_M = 1/(1 + lambda)", 1 / (1 + lam), v["gamma_M"])
    check(label, w["relation"], w2bar(m, m_prime), w2bar(v["pi"], v["pi_prime"]) / (1 + lam),
          "violated", w)


def memory_local_modulus(w, label):
    """C.1 remark (ii): the local modulus W2(M[N(h, 1)], M[N(0, 1)])/h of the 1-D M (anchor
    shifted by h) at the larger lambda against the smaller; the remark says it decreases. A
    finite difference at h: compared with the ledger to 1e-6 relative."""
    v = w["values"]
    premise("kl = reverse", v["kl"] == "reverse")
    nu, a, h = v["memory_nu"], v["anchor"], v["mean_shift_h"]
    to_table = lambda g: {"mean": [[g["mean"]]], "std": [[g["std"]]]}
    shifted = {"mean": a["mean"] + h, "std": a["std"]}

    def modulus(lam):
        p = prox("reverse", to_table(nu), to_table(shifted), lam)
        q = prox("reverse", to_table(nu), to_table(a), lam)
        return w2bar(p, q) / h

    large, small = modulus(v["lambda_large"]), modulus(v["lambda_small"])
    premise("lambda_large > lambda_small", v["lambda_large"] > v["lambda_small"])
    consistent("modulus_large_lambda", large, v["modulus_large_lambda"], 1e-6)
    consistent("modulus_small_lambda", small, v["modulus_small_lambda"], 1e-6)
    check(label, w["relation"], large, small, "violated", w, 1e-6 * max(large, small))


def phi_fixed_point(w, label):
    """Phi_eta pi* = pi*: Phi_eta pi* = (1 - eta) pi* + eta M[pi*] in the parameters (T pi* = pi*);
    the claim (fixed-point) and the proof step of C.3 need W-bar_2(Phi pi*, pi*) = 0."""
    v = w["values"]
    memory_premises(v)
    eta, lam, star = v["eta"], v["lambda_prox"], v["pi_star"]

    def phi(memory):
        m = prox(v["kl"], memory, star, lam)
        return {k: (1 - eta) * np.asarray(star[k], dtype=float) + eta * m[k] for k in ("mean", "std")}

    moved = phi(v["memory_nu"])
    same_policy("Phi_pi_star", moved, v["Phi_pi_star"])
    lhs = w2bar(moved, star)
    check(label, w["relation"], lhs, 0.0, "violated", w)
    if "tolerance" in v:
        check(label + ": W-bar_2(Phi pi*, pi*) above the audit's tolerance", ">", lhs,
              v["tolerance"], "holds")
    # The corrected statement: with a consistent memory nu = pi*, Phi_eta pi* = pi*.
    check(label + " | corrected: nu = pi* gives Phi pi* = pi*", "<=", w2bar(phi(star), star),
          1e-12, "holds")


def phi_parts(v, target):
    """T pi = pi* + gamma_T (pi - pi*) in the parameters (theory/gaussian_policy_family.h: exact
    modulus gamma_T), and M[pi], for pi and pi'."""
    g = v["gamma_T"]
    t = lambda p: {k: np.asarray(target[k], dtype=float) + g * (np.asarray(p[k], dtype=float)
                                                              - np.asarray(target[k], dtype=float))
                   for k in ("mean", "std")}
    return t(v["pi"]), t(v["pi_prime"]), memory_op(v, v["pi"]), memory_op(v, v["pi_prime"])


def mixture_moments(t, m, eta):
    """Mean and std of the 1-D mixtures (1 - eta) N(t) + eta N(m), per state."""
    tm, ts = np.asarray(t["mean"], dtype=float)[:, 0], np.asarray(t["std"], dtype=float)[:, 0]
    mm, ms = np.asarray(m["mean"], dtype=float)[:, 0], np.asarray(m["std"], dtype=float)[:, 0]
    mean = (1 - eta) * tm + eta * mm
    var = (1 - eta) * (ts**2 + (tm - mean) ** 2) + eta * (ms**2 + (mm - mean) ** 2)
    return mean, np.sqrt(var)


def pseudo_contraction(w, label, reading):
    """Lemma C.2: W-bar_2(Phi pi, Phi pi') <= [(1 - eta) gamma_T + eta/(1 + lambda)] W-bar_2(pi, pi')
    (eps_t = 0). "interpolation": Phi pi = (1 - eta) T pi + eta M[pi] in the parameters;
    "mixture": the mixtures (1 - eta) T pi(.|s) + eta M[pi](.|s) (1-D actions), lhs the Gelbrich
    lower bound sqrt(mean_s ((mean - mean')^2 + (sd - sd')^2)) of W-bar_2 (rigorous: a violation
    by it is a violation)."""
    v = w["values"]
    memory_premises(v)
    eta, lam = v["eta"], v["lambda_prox"]
    target = v["target_pi_star"] if "target_pi_star" in v else v["pi_star"]
    t, t_prime, m, m_prime = phi_parts(v, target)
    for key, value in (("T_pi", t), ("T_pi_prime", t_prime), ("M_pi", m), ("M_pi_prime", m_prime)):
        if key in v:
            same_policy(key, value, v[key])
    w_pi = w2bar(v["pi"], v["pi_prime"])
    rhs = ((1 - eta) * v["gamma_T"] + eta / (1 + lam)) * w_pi
    if "W2bar_pi_pi_prime" in v:
        consistent("W2bar_pi_pi_prime", w_pi, v["W2bar_pi_pi_prime"])
    if reading == "interpolation":
        mix = lambda a, b: {k: (1 - eta) * a[k] + eta * b[k] for k in ("mean", "std")}
        lhs = w2bar(mix(t, m), mix(t_prime, m_prime))
        check(label, w["relation"], lhs, rhs, "violated", w)
        # The corrected statement (triangle inequality with the TRUE moduli).
        check(label + " | corrected: <= (1 - eta) gamma_T W-bar_2(pi, pi') + eta W-bar_2(M pi, M pi')",
              "<=", lhs, ((1 - eta) * v["gamma_T"] * w_pi + eta * w2bar(m, m_prime)) * (1 + 1e-12),
              "holds")
    else:
        premise("1-D actions", np.asarray(v["pi"]["mean"]).shape[1] == 1)
        mean, sd = mixture_moments(t, m, eta)
        mean_p, sd_p = mixture_moments(t_prime, m_prime, eta)
        lhs = float(np.sqrt(np.mean((mean - mean_p) ** 2 + (sd - sd_p) ** 2)))
        check(label, w["relation"], lhs, rhs, "violated", w)
        # Not recomputed here: the mixtures' exact W-bar_2 (quantile quadrature), which the
        # corrected statement is about. The ledger's quadrature value must be above the bound.
        check(label + ": Gelbrich lower bound <= the ledger's quadrature W-bar_2", "<=", lhs,
              v["lhs_by_quadrature"], "holds")
)PY";

struct Kind {
  std::string_view name;
  std::string_view python;  // the function(s)
};

// In the order the scripts define them. Not constexpr: three kinds live in witnesses_*.cc (their
// string_views are constant-initialised, so they are set before this array).
const Kind kKinds[] = {
    {"gaussian_transport_entropy", kGaussianTransportEntropy},
    {"b1_variance_ratio", kB1VarianceRatio},
    {"forward_prox", kForwardProx},
    {"reverse_prox", witness_kinds::kReverseProx},
    {"prox_memory", kProxMemory},
    {"b3_exact_moments", witness_kinds::kB3ExactMoments},
    {"b2_second_moment", kB2SecondMoment},
    {"b4_discounted_lqr", witness_kinds::kB4DiscountedLqr},
    {"fusion_replay", witness_kinds::kFusionReplay},
    {"sinkhorn_fusion", witness_kinds::kSinkhornFusion},
    {"categorical_memory", witness_kinds::kCategoricalMemory},
    {"mixture_quantile", witness_kinds::kMixtureQuantile},
};

// A reading the generator covers: the claim, the start of the reading's name, the kinds its call
// needs, and the call (W: the witness, LABEL: its label).
struct Template {
  std::string_view claim;
  std::string_view reading_prefix;
  std::array<std::string_view, 3> kinds;
  std::string_view call;
};

constexpr std::string_view kMemory = "prox_memory";

constexpr Template kTemplates[] = {
    {"B5",
     "uniform c_TE",
     {"gaussian_transport_entropy"},
     R"(transport_entropy(W, LABEL, "candidate"))"},
    {"B5",
     "constant from the first argument",
     {"gaussian_transport_entropy"},
     R"(transport_entropy(W, LABEL, "first_std"))"},
    {"B.1", "R2:", {"b1_variance_ratio"}, "b1_variance_ratio(W, LABEL)"},
    {"B.2", "RV:", {"b2_second_moment"}, "b2_second_moment(W, LABEL)"},
    {"B.2", "RC:", {"b2_second_moment"}, "b2_second_moment(W, LABEL)"},
    {"B.3", "R1:", {"b3_exact_moments"}, R"(b3_theorem(W, LABEL, "R1"))"},
    {"B.3", "R2:", {"b3_exact_moments"}, R"(b3_theorem(W, LABEL, "R2"))"},
    {"B.3", "R3b:", {"b3_exact_moments"}, R"(b3_theorem(W, LABEL, "R3b"))"},
    {"B.3", "R3c:", {"b3_exact_moments"}, R"(b3_theorem(W, LABEL, "R3c"))"},
    {"B.3", "R5:", {"b3_exact_moments"}, R"(b3_theorem(W, LABEL, "R5"))"},
    {"B.4", "R1 (B.4a)", {"b4_discounted_lqr"}, R"(b4_lemma(W, LABEL, "R1"))"},
    {"B.4", "R2 (B.4a)", {"b4_discounted_lqr"}, R"(b4_lemma(W, LABEL, "R2"))"},
    {"B.4", "R3 (B.4a)", {"b4_discounted_lqr"}, R"(b4_lemma(W, LABEL, "R3"))"},
    {"B.4", "R4 (B.4a)", {"b4_discounted_lqr"}, R"(b4_lemma(W, LABEL, "R4"))"},
    {"B.4",
     "(B.4c) sufficient condition, J the return",
     {"b4_discounted_lqr"},
     R"(b4_lemma(W, LABEL, "B4c_return"))"},
    {"B.4",
     "(B.4c) sufficient condition, J of eq. 32",
     {"b4_discounted_lqr"},
     R"(b4_lemma(W, LABEL, "B4c_eq32"))"},
    {"C.1",
     "forward KL",
     {"forward_prox", "reverse_prox", kMemory},
     "memory_contraction(W, LABEL)"},
    {"C.1",
     "reverse KL",
     {"forward_prox", "reverse_prox", kMemory},
     "memory_contraction(W, LABEL)"},
    {"C.1",
     "remark (ii)",
     {"forward_prox", "reverse_prox", kMemory},
     "memory_local_modulus(W, LABEL)"},
    {"C.1",
     "categorical:",
     {"sinkhorn_fusion", "categorical_memory"},
     "categorical_contraction(W, LABEL)"},
    {"C.2",
     "parameter interpolation",
     {"forward_prox", "reverse_prox", kMemory},
     R"(pseudo_contraction(W, LABEL, "interpolation"))"},
    {"C.2",
     "mixture of T and M_π",
     {"forward_prox", "reverse_prox", kMemory},
     R"(pseudo_contraction(W, LABEL, "mixture"))"},
    {"C.3",
     "remark (iv)",
     {"sinkhorn_fusion", "categorical_memory"},
     "kl_prox_not_contraction(W, LABEL)"},
    {"C.3", "proof step", {"forward_prox", "reverse_prox", kMemory}, "phi_fixed_point(W, LABEL)"},
    {"fixed-point",
     "Φ_η π* = π* for constant η ∈ (0, 1], ν ≠ π*",
     {"forward_prox", "reverse_prox", kMemory},
     "phi_fixed_point(W, LABEL)"},
    {"fixed-point",
     "tabular: greedy",
     {"sinkhorn_fusion", "categorical_memory"},
     "tabular_greedy_flip(W, LABEL)"},
    {"fixed-point",
     "tabular:",
     {"sinkhorn_fusion", "categorical_memory"},
     "tabular_fixed_point(W, LABEL)"},
    {"fixed-point",
     "pseudo-contraction with Lemma C.2",
     {"forward_prox", "reverse_prox", kMemory},
     R"(pseudo_contraction(W, LABEL, "interpolation"))"},
    {"fusion-forms",
     "eq. 9 vs App. B d_t, one fixed beta",
     {"fusion_replay"},
     R"(fusion_forms(W, LABEL, "fixed"))"},
    {"fusion-forms",
     "eq. 9 vs App. E eq. 45 with lambda_t = beta_t",
     {"fusion_replay"},
     R"(fusion_forms(W, LABEL, "gate"))"},
    {"fusion-forms",
     "App. B at the parameter level",
     {"fusion_replay"},
     R"(fusion_forms(W, LABEL, "parameter"))"},
    {"alg3-fusion", "G1 ", {"forward_prox", "sinkhorn_fusion"}, R"(alg3_gaussian(W, LABEL, "G1"))"},
    {"alg3-fusion", "G2 ", {"forward_prox", "sinkhorn_fusion"}, R"(alg3_gaussian(W, LABEL, "G2"))"},
    {"alg3-fusion", "G3 ", {"forward_prox", "sinkhorn_fusion"}, R"(alg3_gaussian(W, LABEL, "G3"))"},
    {"eq15-closed-form", "D:", {"mixture_quantile"}, "eq15_mixture_not_gaussian(W, LABEL)"},
    {"alg3-fusion", "C1 ", {"sinkhorn_fusion"}, "alg3_categorical(W, LABEL)"},
};

// Why a claim's readings have no script (yet): the kind of computation its witness needs.
const std::map<std::string, std::string>& Reasons() {
  static const std::map<std::string, std::string> reasons = {
      {"B.1", "no template for this reading's kind"},
      {"B.2", "no template for this reading's kind"},
      {"B.3", "no template for this reading's kind"},
      {"B.4", "no template for this reading's kind"},
      {"C.1", "no template for this reading's kind"},
      {"C.2", "no template for this reading's kind"},
      {"C.3", "no template for this reading's kind"},
      {"fixed-point", "no template for this reading's kind"},
      {"E",
       "certified lower bounds of least-squares residuals (interval arithmetic): not "
       "portable to a short script"},
      {"eq15-closed-form",
       "reading C is a Galois-group argument (the degree-8 polynomial of the reverse prox's "
       "stationarity has group S_8, so no radicals): not numeric"},
      {"alg3-fusion", "no template for this reading's kind"},
      {"fusion-forms", "no template for this reading's kind"},
      {"B5", "no template for this reading's kind"},
  };
  return reasons;
}

std::string FileName(const std::string& claim) {
  std::string name;
  for (char c : claim) name += (std::isalnum(static_cast<unsigned char>(c)) != 0) ? c : '_';
  return name + ".py";
}

const Template* FindTemplate(const std::string& claim, const std::string& reading) {
  for (const Template& t : kTemplates)
    if (t.claim == claim && reading.rfind(t.reading_prefix, 0) == 0) return &t;
  return nullptr;
}

// A Python string literal for `s` (json.dumps produces one Python also reads).
std::string PyString(const std::string& s) {
  return nlohmann::json(s).dump();
}

std::string ReasonFor(const std::string& claim) {
  const auto it = Reasons().find(claim);
  return it == Reasons().end() ? std::string("no template for this claim's witness kind")
                               : it->second;
}

}  // namespace

WitnessSet GenerateWitnesses(const nlohmann::json& ledger) {
  WitnessSet set;
  for (const nlohmann::json& claim : ledger.at("claims")) {
    const std::string id = claim.at("id").get<std::string>();
    const std::string verdict = claim.at("verdict").get<std::string>();
    if (verdict != "refuted" && verdict != "holds-with-correction") {
      bool has_counterexample = false;
      for (const nlohmann::json& r : claim.at("readings"))
        has_counterexample = has_counterexample || !r.at("counterexample").is_null();
      if (has_counterexample)
        set.index.push_back(
            fmt::format("{}: {} (neither refuted nor corrected): no witness emitted", id, verdict));
      continue;
    }
    std::string blocks;
    std::set<std::string_view> kinds;
    std::vector<std::string> uncovered;
    int covered = 0;
    for (const nlohmann::json& reading : claim.at("readings")) {
      const nlohmann::json& cx = reading.at("counterexample");
      if (cx.is_null()) continue;
      const std::string name = reading.at("name").get<std::string>();
      const Template* t = FindTemplate(id, name);
      if (t == nullptr) {
        uncovered.push_back(name);
        continue;
      }
      ++covered;
      // The ledger's numbers, verbatim (nlohmann prints the shortest round-trip form).
      nlohmann::json witness = nlohmann::json::object();
      for (const char* key : {"relation", "lhs", "rhs", "values"}) witness[key] = cx.at(key);
      const std::string text = witness.dump(2);
      MNEMO_CHECK(text.find("\"\"\"") == std::string::npos);
      for (std::string_view kind : t->kinds)
        if (!kind.empty()) kinds.insert(kind);
      std::string call(t->call);
      call.replace(call.find("W,"), 2, fmt::format("W{},", covered));
      call.replace(call.find("LABEL"), 5, fmt::format("LABEL{}", covered));
      blocks += fmt::format(
          "\n# Reading: {}\n# Ledger note: {}\nW{} = json.loads(r\"\"\"{}\"\"\")\nLABEL{} = "
          "{}\n{}\n",
          name, cx.value("note", ""), covered, text, covered,
          PyString(fmt::format("{} / {}", id, name)), call);
    }
    if (covered == 0) {
      set.index.push_back(fmt::format("{}: no portable witness: {}", id, ReasonFor(id)));
      continue;
    }
    std::string title = claim.value("title", "");
    std::replace(title.begin(), title.end(), '\n', ' ');
    std::string script = fmt::format(
        "#!/usr/bin/env python3\n"
        "# Portable witness for claim {} of the Mnemo audit: {}\n"
        "# Generated by `mnemo audit --emit-witnesses` from the ledger (seed {}, depth {}); do "
        "not\n"
        "# edit. The W* blocks are the ledger's numbers, verbatim; the functions recompute both\n"
        "# sides of each inequality from them. Needs numpy and the standard library. Exit status "
        "0\n"
        "# iff every violation reproduces and every corrected statement holds.\n",
        id, title, ledger.at("seed").dump(), ledger.at("depth").get<std::string>());
    script += kPrelude;
    for (const Kind& kind : kKinds)
      if (kinds.count(kind.name) > 0) script += kind.python;
    script += fmt::format("\n\nCLAIM = {}\n", PyString(id));
    script += blocks;
    script += kEnd;
    set.index.push_back(fmt::format("{}: {} ({} reading(s))", id, FileName(id), covered));
    for (const std::string& name : uncovered)
      set.index.push_back(fmt::format("{} / {}: no portable witness: {}", id, name, ReasonFor(id)));
    set.scripts.push_back(
        {.claim = id, .file = FileName(id), .text = std::move(script), .checks = covered});
  }
  // One line per entry, also for line-based readers that split on ';' (CMake lists).
  for (std::string& line : set.index) std::replace(line.begin(), line.end(), ';', ',');
  return set;
}

void CheckWitnessDir(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      ThrowInvalid("--emit-witnesses", fmt::format("'{}' exists and is not a directory", dir));
    return;
  }
  const fs::path parent =
      fs::path(dir).has_parent_path() ? fs::path(dir).parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec))
    ThrowInvalid("--emit-witnesses", fmt::format("'{}': the parent directory '{}' does not exist",
                                                 dir, parent.string()));
}

void WriteWitnesses(const std::string& dir, const WitnessSet& set) {
  CheckWitnessDir(dir);
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    ThrowInvalid("--emit-witnesses", fmt::format("'{}' exists and is not a directory", dir));
  if (!fs::exists(dir, ec)) {
    const fs::path parent =
        fs::path(dir).has_parent_path() ? fs::path(dir).parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec))
      ThrowInvalid("--emit-witnesses", fmt::format("'{}': the parent directory '{}' does not exist",
                                                   dir, parent.string()));
    fs::create_directory(dir, ec);
    if (ec)
      ThrowInvalid("--emit-witnesses", fmt::format("'{}': cannot create: {}", dir, ec.message()));
  }
  const auto write = [&](const std::string& name, const std::string& text) {
    cli::OutputFile file(cli::ResolveOutput("--emit-witnesses", (fs::path(dir) / name).string()));
    file.stream() << text;
    file.Commit();
  };
  for (const WitnessScript& s : set.scripts) write(s.file, s.text);
  std::string index;
  for (const std::string& line : set.index) index += line + "\n";
  write("index.txt", index);
}

}  // namespace mnemo::audit
