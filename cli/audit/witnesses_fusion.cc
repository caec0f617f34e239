// Witness kinds fusion_replay and sinkhorn_fusion (witnesses_kinds.h, docs/audit-witnesses.md):
// the fusion rules of eq. 9, App. B and App. E replayed over the ledger's Alg.-2 sequence
// (theory/claim_fusion_forms.cc), and Alg. 3's Sinkhorn fusion on the ledger's samples
// (theory/claim_alg3_fusion.cc); and mixture_quantile, eq. 15 with a mixture π^hist
// (theory/claim_eq15_closed_form.cc, reading D).
#include "cli/audit/witnesses_kinds.h"

namespace mnemo::audit::witness_kinds {
namespace {

// fusion-forms: retrieval (eq. 19 mixed kernel, eq. 58 softmax), the gate of eq. 10, eq. 9 and
// the convex form; the tanh policy's Jacobian for the parameter-level reading.
constexpr std::string_view kFusionReplayText = R"PY(

def ff_similarity(s, s_i, alpha, eps):
    """eq. 19, the mixed kernel: alpha cos(s, s_i) + (1 - alpha)(1 - |s - s_i| / (max(|s|, |s_i|)
    + eps)), cos = <s, s_i> / (|s| |s_i| + eps)."""
    cos = float(s @ s_i) / (np.linalg.norm(s) * np.linalg.norm(s_i) + eps)
    proximity = 1 - np.linalg.norm(s - s_i) / (max(np.linalg.norm(s), np.linalg.norm(s_i)) + eps)
    return alpha * cos + (1 - alpha) * proximity


def ff_retrieve(v, states, grads, t):
    """grad_hist_t from the items i < t (Alg. 2 line 13 before line 18): softmax weights
    w_i ~ exp(kappa_i / tau) over all of them (eq. 58), grad_hist = sum_i w_i grad_i; the empty
    memory at t = 1 gives 0. Returns (grad_hist, w)."""
    if t == 1:
        return np.zeros(grads.shape[1]), np.zeros(0)
    kappa = np.array([ff_similarity(states[t - 1], states[i], v["similarity_alpha"],
                                    v["similarity_eps"]) for i in range(t - 1)])
    w = np.exp((kappa - kappa.max()) / v["temperature"])
    w = w / w.sum()
    return w @ grads[: t - 1], w


def ff_gate(hist, grad, alpha, eps):
    """eq. 10: beta_t = clip(sigmoid(alpha c), eps, 1 - eps), c = <h, g>/(|h| |g| + eps), c = 0
    for a zero h or g."""
    nh, ng = np.linalg.norm(hist), np.linalg.norm(grad)
    c = 0.0 if nh == 0 or ng == 0 else float(hist @ grad) / (nh * ng + eps)
    return min(max(1 / (1 + np.exp(-alpha * c)), eps), 1 - eps)


def ff_replay(v):
    """Alg. 2's memory loop for steps 1..t: per step grad_hist, the gate beta_t, eq. 9 with the
    gate and with the fixed beta (each with its own grad_all_{t-1}, grad_all_0 = 0), and the convex
    form (1 - b) grad_t + b grad_hist (App. B with b = beta, App. E eq. 45 with lambda_t = beta_t)."""
    states = np.asarray(v["states"], dtype=float)
    grads = np.asarray(v["grads"], dtype=float)
    beta = v["beta_fixed"]
    prev_gate = prev_fixed = np.zeros(grads.shape[1])
    steps = []
    for t in range(1, v["t"] + 1):
        g = grads[t - 1]
        hist, w = ff_retrieve(v, states, grads, t)
        b_t = ff_gate(hist, g, v["alpha_gate"], v["eps_gate"])
        step = {"hist": hist, "w": w, "beta_t": b_t, "prev_gate": prev_gate,
                "prev_fixed": prev_fixed, "rec_gate": b_t * prev_gate + (1 - b_t) * g,
                "rec_fixed": beta * prev_fixed + (1 - beta) * g,
                "convex_gate": (1 - b_t) * g + b_t * hist, "convex_fixed": (1 - beta) * g + beta * hist}
        prev_gate, prev_fixed = step["rec_gate"], step["rec_fixed"]
        steps.append(step)
    return states, grads, steps


def ff_jacobian(U, epsilon, d_a, s):
    """J_pi(s) of pi_theta(s) = b + epsilon W tanh(U s), theta = (b, vec W) column-major:
    rows 0..d_a-1 the identity, row d_a + k + d_a j, column k: epsilon tanh(U s)_j."""
    phi = np.tanh(U @ s)
    J = np.zeros((d_a * (1 + U.shape[0]), d_a))
    J[:d_a] = np.eye(d_a)
    for j in range(U.shape[0]):
        for k in range(d_a):
            J[d_a + k + d_a * j, k] = epsilon * phi[j]
    return J


def fusion_forms(w, label, reading):
    """The fusion rules replayed over the stored sequence. reading "fixed": eq. 9 with a fixed
    beta vs App. B's d_t; "gate": eq. 9 vs App. E eq. 45 with lambda_t = beta_t of eq. 10;
    "parameter": App. B with stored parameter gradients sum_i w_i J(s_i) grad_i vs App. E's chain
    rule J(s_t) h_all. Claimed equal (lhs = |first - second| = 0)."""
    v = w["values"]
    states, grads, steps = ff_replay(v)
    step = steps[-1]
    premise("1 <= t <= number of stored steps", 1 <= v["t"] <= len(grads) == len(states))
    if reading == "parameter":
        U = np.asarray(v["U"], dtype=float)
        d_a, b = grads.shape[1], v["beta_fixed"]
        J_t = ff_jacobian(U, v["epsilon"], d_a, states[v["t"] - 1])
        g = grads[v["t"] - 1]
        chain = J_t @ step["convex_fixed"]
        gbar = sum((wi * (ff_jacobian(U, v["epsilon"], d_a, states[i]) @ grads[i])
                    for i, wi in enumerate(step["w"])), np.zeros(J_t.shape[0]))
        stored = (1 - b) * (J_t @ g) + b * gbar
        same_vector("chain_rule_App_E", chain, v["chain_rule_App_E"])
        same_vector("stored_param_grads_App_B", stored, v["stored_param_grads_App_B"])
        check(label, w["relation"], np.linalg.norm(chain - stored), 0.0, "violated", w)
        # The corrected statement: App. B's gbar read at the action level through the CURRENT
        # Jacobian, gbar = J(s_t) grad_hist_t, is App. E's chain rule.
        action_level = (1 - b) * (J_t @ g) + b * (J_t @ step["hist"])
        check(label + " | corrected: gbar = J(s_t) grad_hist_t gives the chain rule", "<=",
              np.linalg.norm(action_level - chain), 1e-12 * (1 + np.linalg.norm(chain)), "holds")
        return
    if reading == "fixed":
        first, second, b, prev = step["rec_fixed"], step["convex_fixed"], v["beta_fixed"], step["prev_fixed"]
    else:
        first, second, b, prev = step["rec_gate"], step["convex_gate"], step["beta_t"], step["prev_gate"]
        consistent("beta_t_gate (eq. 10)", step["beta_t"], v["beta_t_gate"])
    same_vector("grad_hist_t", step["hist"], v["grad_hist_t"])
    same_vector("first (eq. 9)", first, v["first"])
    same_vector("second (convex form)", second, v["second"])
    check(label, w["relation"], np.linalg.norm(first - second), 0.0, "violated", w)
    # The corrected statement: eq. 9 - convex = b (grad_all_{t-1} - grad_hist_t), so the two
    # agree exactly when grad_all_{t-1} = grad_hist_t.
    gap = np.linalg.norm((first - second) - b * (prev - step["hist"]))
    scale = np.linalg.norm(first) + np.linalg.norm(second) + np.linalg.norm(prev) + np.linalg.norm(step["hist"])
    check(label + " | corrected: eq. 9 - convex = beta (grad_all_{t-1} - grad_hist_t)", "<=", gap,
          1e-14 * (1 + scale), "holds")
)PY";

// alg3-fusion: log-domain Sinkhorn (reference/sinkhorn.h's iteration and stopping rule), lines
// 27–28 (G1–G3) and line 30 (C1) of Alg. 3, the categorical prox of eq. 15 (clip formula).
constexpr std::string_view kSinkhornFusionText = R"PY(

def sinkhorn_log(a, b, C, eps, tol, max_iter):
    """Sinkhorn in the log domain (Alg. 3 line 24, reference/sinkhorn.h): from g = 0, alternately
    f = eps log a - eps LSE_j((g_j - C_ij)/eps), g = eps log b - eps LSE_i((f_i - C_ij)/eps);
    P = exp((f_i + g_j - C_ij)/eps); stop once |P1 - a|_1 + |P^T 1 - b|_1 <= tol.
    Returns (P, iterations, converged)."""
    f, g = np.zeros(len(a)), np.zeros(len(b))
    log_a, log_b = np.log(a), np.log(b)
    for it in range(1, int(max_iter) + 1):
        m = (g[None, :] - C) / eps
        top = m.max(axis=1)
        f = eps * log_a - eps * (top + np.log(np.exp(m - top[:, None]).sum(axis=1)))
        m = (f[:, None] - C) / eps
        top = m.max(axis=0)
        g = eps * log_b - eps * (top + np.log(np.exp(m - top[None, :]).sum(axis=0)))
        P = np.exp((f[:, None] + g[None, :] - C) / eps)
        if np.abs(P.sum(axis=1) - a).sum() + np.abs(P.sum(axis=0) - b).sum() <= tol:
            return P, it, True
    return P, int(max_iter), False


def alg3_gaussian(w, label, reading):
    """Alg. 3 lines 19-28 on the stored samples A ~ pi_t, B ~ pi_hist: C_pq = |a_p - b_q|^2,
    P* = Sinkhorn(1/n, 1/n, C, epsilon_ot), then G1: A~ = P*^T A (line 27 as written), G2:
    A~ = n P*^T A, G3: A~ = n P* B, fused mean = mean of A~'s rows. Against pi_align(rho) of eq. 15
    (forward, closed form): G1 the distance of the fused mean from [min(m_h, m_a), max(m_h, m_a)]
    (which holds pi_align's mean for every rho), G2/G3 |fused mean - align mean|, each claimed
    within the sampling allowance 6 max(sd)/sqrt(n)."""
    v = w["values"]
    A, B = np.asarray(v["A"], dtype=float), np.asarray(v["B"], dtype=float)
    n, j = v["n"], v["coordinate"]
    premise("n samples of each input", A.shape[0] == B.shape[0] == n)
    same_vector("mean_A", A.mean(axis=0), v["mean_A"])
    same_vector("mean_B", B.mean(axis=0), v["mean_B"])
    C = ((A[:, None, :] - B[None, :, :]) ** 2).sum(axis=2)
    consistent("epsilon_ot = 0.05 mean C", 0.05 * C.mean(), v["epsilon_ot"])
    uniform = np.full(n, 1.0 / n)
    P, iterations, converged = sinkhorn_log(uniform, uniform, C, v["epsilon_ot"],
                                            v["sinkhorn_tol"], v["sinkhorn_max_iter"])
    premise("Sinkhorn converged (%d iterations)" % iterations, converged)
    if reading == "G1":
        moved, identity, spread = P.T @ A, A.mean(axis=0) / n, np.abs(A).max() / n
    elif reading == "G2":
        moved, identity, spread = n * (P.T @ A), A.mean(axis=0), np.abs(A).max()
    else:
        moved, identity, spread = n * (P @ B), B.mean(axis=0), np.abs(B).max()
    fused = moved.mean(axis=0)
    # Two Sinkhorn runs that both stop at marginal error <= tol give fused means within
    # 2 tol max|samples| (times 1/n for G1) of each other and of the marginal identity
    # (mean(P*^T A) = mean(A)/n, mean(n P*^T A) = mean(A), mean(n P* B) = mean(B)).
    atol = 2 * v["sinkhorn_tol"] * spread + 1e-12 * np.abs(fused).max()
    same_vector("fused_mean (Sinkhorn, to 2 tol max|x|)", fused, v["fused_mean"], atol)
    same_vector("fused mean = its marginal identity", fused, identity, atol)
    align = forward_prox({"mean": v["pi_hist_mean"], "std": v["pi_hist_std"]},
                         {"mean": v["pi_t_mean"], "std": v["pi_t_std"]}, v["rho"])
    same_vector("align_mean", align["mean"], v["align_mean"])
    same_vector("align_std", align["std"], v["align_std"])
    m_a, m_h = v["pi_t_mean"][j], v["pi_hist_mean"][j]
    if reading == "G1":
        lhs = max(0.0, min(m_a, m_h) - fused[j], fused[j] - max(m_a, m_h))
    else:
        lhs = abs(fused[j] - align["mean"][j])
    band = 6 * max(max(v["pi_t_std"]), max(v["pi_hist_std"])) / np.sqrt(n)
    check(label, w["relation"], lhs, band, "violated", w, atol)
    # The corrected statement: eq. 15's minimiser, computed directly, has its mean in
    # [min(m_h, m_a), max(m_h, m_a)] (a convex combination of the two).
    outside = max(0.0, min(m_a, m_h) - align["mean"][j], align["mean"][j] - max(m_a, m_h))
    check(label + " | corrected: pi_align(rho) in closed form lies between m_h and m_a", "<=",
          outside, 1e-12 * max(abs(m_a), abs(m_h)), "holds")


def categorical_prox(q, r, rho, c=np.log(2)):
    """eq. 15 on finite actions with line 22's cost (OT_C = c TV, c = log 2):
    p_i = clip(q_i, Z a r_i, Z r_i / a), a = exp(-c/(2 rho)), Z > 0 with sum p = 1 (sum p is
    non-decreasing in Z: bisection on log Z in [log a, -log a], then the exact Z of its piece)."""
    q, r = np.asarray(q, dtype=float), np.asarray(r, dtype=float)
    log_a = -c / (2 * rho)
    point = lambda lz: np.clip(q, np.exp(lz + log_a) * r, np.exp(lz - log_a) * r)
    lo, hi = log_a, -log_a
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if point(mid).sum() < 1:
            lo = mid
        else:
            hi = mid
    lz = 0.5 * (lo + hi)
    lower, upper = np.exp(lz + log_a) * r, np.exp(lz - log_a) * r
    up, down = lower > q, upper < q
    rest = ~(up | down)
    den = np.exp(log_a) * r[up].sum() + r[down].sum() / np.exp(log_a)
    if den > 0 and 1 - q[rest].sum() > 0:
        exact = np.log(1 - q[rest].sum()) - np.log(den)
        if abs(point(exact).sum() - 1) <= abs(point(lz).sum() - 1):
            lz = exact
    return point(lz)


def path_violation(p, q, r, index_tol):
    """0 iff p = argmin OT_C(p, q) + rho KL(p || r) for some rho > 0: log(p_i / r_i) is constant
    on I+ = {p > q} and on I- = {p < q}, and no larger on I+ than on I- (indices with p_i or
    |p_i - q_i| <= index_tol left out)."""
    keep = (p > index_tol) & (np.abs(p - q) > index_tol)
    ratio = np.log(p / r)
    above, below = ratio[keep & (p > q)], ratio[keep & (p <= q)]
    out = 0.0
    if above.size:
        out = max(out, above.max() - above.min())
    if below.size:
        out = max(out, below.max() - below.min())
    if above.size and below.size:
        out = max(out, above.max() - below.min())
    return out


def alg3_categorical(w, label):
    """Alg. 3 line 30 as written: P* = Sinkhorn(p_t, p_hist, C, eps) with line 22's cost C_ij =
    JS(delta_i, delta_j) = log 2 (i != j), 0 (i = j), p~ = P*^T p_t / 1^T P*^T p_t; its distance
    from eq. 15's path {p_align(rho) : rho > 0} (path_violation), at every stored eps, claimed 0."""
    v = w["values"]
    r, q = np.asarray(v["p_t"], dtype=float), np.asarray(v["p_hist"], dtype=float)
    premise("p_t, p_hist probability vectors, p_t > 0",
            close(r.sum(), 1, 1e-12) and close(q.sum(), 1, 1e-12) and bool(np.all(r > 0)))
    C = np.log(2) * (1 - np.eye(len(r)))
    violations = []
    for eps, stored in zip(v["epsilons"], v["path_violation_per_epsilon"]):
        P, iterations, converged = sinkhorn_log(r, q, C, eps, v["sinkhorn_tol"],
                                                v["sinkhorn_max_iter"])
        premise("Sinkhorn at eps %g converged (%d iterations)" % (eps, iterations), converged)
        fused = P.T @ r
        fused = fused / fused.sum()
        violations.append(path_violation(fused, q, r, v["index_tol"]))
        consistent("path violation at eps %g" % eps, violations[-1], stored, 1e-6)
    same_vector("fused_at_smallest_epsilon", fused, v["fused_at_smallest_epsilon"], 1e-10)
    check(label + " (at the smallest eps)", ">", violations[-1], v["path_tolerance"], "holds")
    check(label, w["relation"], violations[-1], 0.0, "violated", w, 1e-6 * violations[-1])
    # The corrected statement: eq. 15's exact categorical minimiser (the clip formula) is on the
    # path, and p~ is not it.
    align = categorical_prox(q, r, v["rho"])
    same_vector("align_at_rho", align, v["align_at_rho"])
    consistent("l1_fused_vs_align_at_rho", np.abs(fused - align).sum(), v["l1_fused_vs_align_at_rho"], 1e-6)
    check(label + " | corrected: the clip formula's p_align(rho) is on the path", "<=",
          path_violation(align, q, r, v["index_tol"]), v["path_tolerance"], "holds")
)PY";

// eq15-closed-form reading D: the mixture's quantile function by bisection on its cdf (math.erf)
// and the second difference of Q o Phi.
constexpr std::string_view kMixtureQuantileText = R"PY(

def mixture_cdf(mixture, x):
    """F(x) = sum_i w_i Phi((x - m_i)/s_i) (math.erf)."""
    import math
    return sum(c["weight"] * 0.5 * (1 + math.erf((x - c["mean"]) / (c["std"] * math.sqrt(2))))
               for c in mixture)


def mixture_quantile(mixture, u):
    """Q(u) = F^-1(u) by bisection on [min m - 40 s, max m + 40 s] to adjacent doubles."""
    lo = min(c["mean"] - 40 * c["std"] for c in mixture)
    hi = max(c["mean"] + 40 * c["std"] for c in mixture)
    while True:
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            return mid
        if mixture_cdf(mixture, mid) < u:
            lo = mid
        else:
            hi = mid


def eq15_mixture_not_gaussian(w, label):
    """eq15-closed-form reading D: with pi^hist the mixture of eq. 14, eq. 15's minimiser over P(R)
    is T#N(0, 1) with T monotone; a Gaussian minimiser needs T = Q o Phi affine, i.e. a zero second
    difference Q(Phi(z + 1)) - 2 Q(Phi(z)) + Q(Phi(z - 1)) of the mixture's quantile function Q
    composed with the normal cdf Phi."""
    import math
    v = w["values"]
    mix, z = v["mixture"], v["z"]
    premise("mixture weights sum to 1", close(sum(c["weight"] for c in mix), 1.0, 1e-12))
    phi = lambda t: 0.5 * (1 + math.erf(t / math.sqrt(2)))
    q = {k: mixture_quantile(mix, phi(z + k)) for k in (-1, 0, 1)}
    consistent("Q(Phi(z-1))", q[-1], v["Q(Phi(z-1))"], 1e-9)
    consistent("Q(Phi(z))", q[0], v["Q(Phi(z))"], 1e-9)
    consistent("Q(Phi(z+1))", q[1], v["Q(Phi(z+1))"], 1e-9)
    check(label, w["relation"], q[1] - 2 * q[0] + q[-1], 0.0, "violated", w, 1e-9)
)PY";

}  // namespace

constinit const std::string_view kFusionReplay = kFusionReplayText;
constinit const std::string_view kSinkhornFusion = kSinkhornFusionText;
constinit const std::string_view kMixtureQuantile = kMixtureQuantileText;

}  // namespace mnemo::audit::witness_kinds
