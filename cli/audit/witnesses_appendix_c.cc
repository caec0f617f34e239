// Witness kinds of Appendix C (witnesses_kinds.h, docs/audit-witnesses.md): reverse_prox, App. C's
// M_π with the reverse KL by a global 1-D search over the profile in σ (reference/gaussian_prox.h)
// and the direction dispatch `prox` that the memory-operator kind of witnesses.cc calls; and
// categorical_memory, M_π on finite actions with Φ_η on a tabular MDP.
#include "cli/audit/witnesses_kinds.h"

namespace mnemo::audit::witness_kinds {
namespace {

// The reverse prox per coordinate: a dense geometric grid of the bracket [s_lo, s_hi] of every
// local minimum, bisection on each - to + sign change of g', the least g.
constexpr std::string_view kReverseProxText = R"PY(

def reverse_prox_1d(m_h, s_h, m_a, s_a, rho, per_decade=2000):
    """App. C's M_pi for one coordinate: argmin over N(m, s^2) of W2^2(., N(m_h, s_h^2)) +
    rho KL(N(m_a, s_a^2) || .). For fixed s the minimising m is (2 s^2 m_h + rho m_a)/(2 s^2 + rho);
    the profile g(s) = rho d^2/(2 s^2 + rho) + (s - s_h)^2 + rho log(s/s_a) + rho s_a^2/(2 s^2) -
    rho/2 (d = m_h - m_a) is not convex (two local minima for large |d|), so a GLOBAL 1-D search:
    g'(s) = 2(s - s_h) + rho/s - rho s_a^2/s^3 - 4 rho d^2 s/(2 s^2 + rho)^2 is < 0 below
    s_lo = min(s_a/sqrt 2, (rho s_a^2/4)^(1/4))/2 and > 0 above s_hi = 2 max(2 s_h,
    (rho (s_a^2 + d^2))^(1/4)) (reference/gaussian_prox.h), so every local minimum is a - to +
    sign change of g' on a geometric grid of [s_lo, s_hi] (`per_decade` points per decade: 20
    times the reference's grid), each refined by bisection to adjacent doubles; the one with the
    least g wins. Returns (m, s)."""
    d = m_h - m_a
    s_lo = 0.5 * min(s_a / np.sqrt(2), (rho * s_a**2 / 4) ** 0.25)
    s_hi = 2 * max(2 * s_h, (rho * (s_a**2 + d * d)) ** 0.25)
    dg = lambda s: 2 * (s - s_h) + rho / s - rho * s_a**2 / s**3 - 4 * rho * d * d * s / (2 * s * s + rho) ** 2
    g = lambda s: (rho * d * d / (2 * s * s + rho) + (s - s_h) ** 2 + rho * np.log(s / s_a)
                   + rho * s_a**2 / (2 * s * s) - rho / 2)
    count = max(64, int(np.ceil(per_decade * np.log10(s_hi / s_lo))) + 1)
    grid = np.geomspace(s_lo, s_hi, count)
    slope = dg(grid)
    best = None
    for i in np.nonzero((slope[:-1] < 0) & (slope[1:] >= 0))[0]:
        lo, hi = grid[i], grid[i + 1]
        while True:
            mid = 0.5 * (lo + hi)
            if not lo < mid < hi:
                break
            if dg(mid) < 0:
                lo = mid
            else:
                hi = mid
        s = hi if abs(dg(hi)) <= abs(dg(lo)) else lo
        if best is None or g(s) < g(best):
            best = s
    return (2 * best**2 * m_h + rho * m_a) / (2 * best**2 + rho), best


def reverse_prox(hist, anchor, rho):
    """reverse_prox_1d per state and coordinate (policies as {"mean", "std"} tables)."""
    mh, sh = np.asarray(hist["mean"], dtype=float), np.asarray(hist["std"], dtype=float)
    ma, sa = np.asarray(anchor["mean"], dtype=float), np.asarray(anchor["std"], dtype=float)
    m, s = np.empty_like(mh), np.empty_like(mh)
    for idx in np.ndindex(mh.shape):
        m[idx], s[idx] = reverse_prox_1d(mh[idx], sh[idx], ma[idx], sa[idx], rho)
    return {"mean": m, "std": s}


def prox(kl, hist, anchor, rho):
    """M_pi's prox in the ledger's KL direction: "forward" (eq. 15) or "reverse" (App. C)."""
    return forward_prox(hist, anchor, rho) if kl == "forward" else reverse_prox(hist, anchor, rho)
)PY";

// The memory operator on finite actions (theory/categorical_memory_operator.h: KKT solution of
// the reverse prox; the forward one is the clip formula of eq. 15), the tabular MDP's soft and
// exact policy improvement (theory/tabular_mdp.h), Φ_η per state, and the KL-proximal policy
// improvement T_η of C.3's remark (iv).
constexpr std::string_view kCategoricalMemoryText = R"PY(

def tv(p, q):
    """TV = (1/2) |p - q|_1 per row; the max over rows (states) for a table."""
    return float(np.max(0.5 * np.abs(np.atleast_2d(p) - np.atleast_2d(q)).sum(axis=1)))


def w1_ordered(p, q):
    """W1 on the ordered action set 0 < 1 < ... (unit spacing): sum of |CDF differences|."""
    return float(np.abs(np.cumsum(np.asarray(p) - np.asarray(q))[:-1]).sum())


def categorical_reverse_prox(nu, pi, lam, c):
    """App. C's M_pi on finite actions, reverse KL (theory/categorical_memory_operator.h, KKT):
    argmin_p c TV(p, nu) + lam KL(pi || p). With h = c/2: if S0 = sum_{pi>0} max(nu_a, lam pi_a/c)
    <= 1, p = max(nu, lam pi/c) on the support and the rest 1 - S0 split in proportion to nu off
    it; else p_a = clip(nu_a, lam pi_a/(mu + h), lam pi_a/(mu - h)) on the support (0 off it),
    mu > h with sum p = 1 (sum p is non-increasing in mu: bisection on log(mu - h))."""
    nu, pi = np.asarray(nu, dtype=float), np.asarray(pi, dtype=float)
    h, on = c / 2, pi > 0
    s0 = np.maximum(nu, lam * pi / c)[on].sum()
    if s0 <= 1:
        p = np.where(on, np.maximum(nu, lam * pi / c), 0.0)
        rest = np.where(on, 0.0, nu)
        return p + (rest * (1 - s0) / rest.sum() if rest.sum() > 0 else 0.0)
    point = lambda x: np.where(on, np.clip(nu, lam * pi / (x + 2 * h), lam * pi / np.maximum(x, 1e-300)), 0.0)
    lo, hi = np.log(1e-300), np.log(2 * lam + 1)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if point(np.exp(mid)).sum() > 1:
            lo = mid
        else:
            hi = mid
    return point(np.exp(0.5 * (lo + hi)))


def categorical_memory(kl, nu, pi, lam, c):
    """M_pi per state (rows): reverse (above) or forward (the clip formula of eq. 15 with cost c,
    categorical_prox)."""
    nu, pi = np.atleast_2d(np.asarray(nu, dtype=float)), np.atleast_2d(np.asarray(pi, dtype=float))
    rows = [categorical_reverse_prox(n, p, lam, c) if kl == "reverse"
            else categorical_prox(n, p, lam, c) for n, p in zip(nu, pi)]
    return np.array(rows)


def categorical_contraction(w, label):
    """Lemma C.1 on finite actions (one state): TV(M[pi], M[pi']) <= TV(pi, pi')/(1 + lambda), and
    the same in W1 of the ordered action set."""
    v = w["values"]
    lam, c, kl = v["lambda_prox"], v["transport_cost_c"], v["kl"]
    m = categorical_memory(kl, v["memory_nu"], v["pi"], lam, c)[0]
    m_prime = categorical_memory(kl, v["memory_nu"], v["pi_prime"], lam, c)[0]
    same_vector("M_pi", m, v["M_pi"])
    same_vector("M_pi_prime", m_prime, v["M_pi_prime"])
    consistent("gamma_M = 1/(1 + lambda)", 1 / (1 + lam), v["gamma_M"])
    check(label, w["relation"], tv(m, m_prime), tv(v["pi"], v["pi_prime"]) / (1 + lam),
          "violated", w, 1e-12)
    check(label + " (W1)", "<=", w1_ordered(m, m_prime),
          w1_ordered(v["pi"], v["pi_prime"]) / (1 + lam), "violated")
    consistent("w1_lhs", w1_ordered(m, m_prime), v["w1_lhs"], 1e-9)


def tabular_mdp(v):
    """(P, r, gamma) of the ledger's MDP: P[s, a] = P(.|s, a) (row s*A + a), r[s, a]."""
    mdp = v["mdp"]
    S, A = mdp["S"], mdp["A"]
    return np.asarray(mdp["P"], dtype=float).reshape(S, A, S), np.asarray(mdp["r"], dtype=float), mdp["gamma"]


def policy_q(v, pi, tau):
    """Q^pi (tau = 0) or the soft Q^pi_tau: V = (I - gamma P_pi)^-1 (r_pi + tau H(pi)),
    Q = r + gamma P V (theory/tabular_mdp.h)."""
    P, r, gamma = tabular_mdp(v)
    pi = np.asarray(pi, dtype=float)
    P_pi = np.einsum("sa,sat->st", pi, P)
    r_pi = (pi * r).sum(axis=1)
    if tau > 0:
        logs = np.log(np.where(pi > 0, pi, 1.0))
        r_pi = r_pi - tau * (pi * logs).sum(axis=1)
    V = np.linalg.solve(np.eye(len(r_pi)) - gamma * P_pi, r_pi)
    return r + gamma * np.einsum("sat,t->sa", P, V)


def improvement(v, pi):
    """T: soft-PI softmax(Q^pi_tau/tau) or exact PI greedy(Q^pi) (lowest index on ties)."""
    if v["policy_update"] == "soft-PI":
        z = policy_q(v, pi, v["temperature"]) / v["temperature"]
        e = np.exp(z - z.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)
    q = policy_q(v, pi, 0.0)
    return np.eye(q.shape[1])[np.argmax(q, axis=1)]


def tabular_phi(v, pi, memory=None):
    """Phi_eta pi = (1 - eta) T pi + eta M[pi] per state (a mixture: stays in the simplex)."""
    nu = v["memory_nu"] if memory is None else memory
    m = categorical_memory(v["kl"], nu, pi, v["lambda_prox"], v["transport_cost_c"])
    return (1 - v["eta"]) * improvement(v, pi) + v["eta"] * m


def tabular_fixed_point(w, label):
    """fixed-point, tabular: pi* = T pi* (checked: soft or exact PI on the ledger's MDP), but
    max_s TV(Phi_eta pi*, pi*) > 0 for nu != pi*; corrected: nu = pi* gives Phi pi* = pi* (M[pi*]
    = pi* needs nu = pi* for an interior pi*; for a deterministic one lambda >= c suffices)."""
    v = w["values"]
    star = np.asarray(v["pi_star"], dtype=float)
    tol = v["tolerance"]
    premise("T pi* = pi* (to the ledger's tolerance x 100)", tv(improvement(v, star), star) <= 100 * tol)
    moved = tabular_phi(v, star)
    same_vector("Phi_pi_star", moved, v["Phi_pi_star"])
    lhs = tv(moved, star)
    check(label, w["relation"], lhs, 0.0, "violated", w, 1e-9)
    check(label + ": above the audit's tolerance", ">", lhs, tol, "holds")
    check(label + " | corrected: nu = pi* gives Phi pi* = pi*", "<=",
          tv(tabular_phi(v, star, star), star), 100 * tol, "holds")


def tabular_greedy_flip(w, label):
    """fixed-point, tabular: the ledger's limit pi_eta is a fixed point of Phi_eta (to 1e-9) and
    its greedy action differs from pi*'s at the listed states."""
    v = w["values"]
    limit = np.asarray(v["limit_pi_eta"], dtype=float)
    star = np.asarray(v["pi_star"], dtype=float)
    premise("pi* deterministic", bool(np.all(np.isin(star, (0.0, 1.0)))))
    premise("T pi* = pi*", tv(improvement(v, star), star) == 0)
    check(label + ": Phi_eta(limit) = limit", "<=", tv(tabular_phi(v, limit), limit), 1e-9, "holds")
    flipped = [s for s in range(len(star)) if np.argmax(limit[s]) != np.argmax(star[s])]
    premise("flipped_states", flipped == v["flipped_states"])
    check(label, w["relation"], len(flipped), 0, "violated", w)


def kl_prox_step(v, pi, eta):
    """KL-proximal policy improvement (T_eta pi)(a|s) ~ pi(a|s) exp(Q^pi(s, a)/eta), in the log
    domain; zero where pi is (supports are preserved)."""
    pi = np.asarray(pi, dtype=float)
    z = np.where(pi > 0, np.log(np.where(pi > 0, pi, 1.0)) + policy_q(v, pi, 0.0) / eta, -np.inf)
    e = np.exp(z - z.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


def kl_prox_not_contraction(w, label):
    """C.3 remark (iv), gamma_T < 1 for T_eta: two deterministic policies are both fixed by T_eta,
    so d(T pi1, T pi2)/d(pi1, pi2) = 1 (l1 here; any metric)."""
    v = w["values"]
    p1, p2 = np.asarray(v["pi1_matrix"], dtype=float), np.asarray(v["pi2_matrix"], dtype=float)
    t1, t2 = kl_prox_step(v, p1, v["kl_step_eta"]), kl_prox_step(v, p2, v["kl_step_eta"])
    residual = max(np.abs(t1 - p1).max(), np.abs(t2 - p2).max())
    check(label + ": both fixed by T_eta", "<=", residual, max(v["fixed_point_residual"], 1e-15),
          "holds")
    d_pi, d_t = np.abs(p1 - p2).sum(), np.abs(t1 - t2).sum()
    consistent("l1_distance_pi", d_pi, v["l1_distance_pi"])
    consistent("l1_distance_T_pi", d_t, v["l1_distance_T_pi"])
    check(label, w["relation"], d_t / d_pi, w["rhs"], "violated", w)
)PY";

}  // namespace

constinit const std::string_view kReverseProx = kReverseProxText;
constinit const std::string_view kCategoricalMemory = kCategoricalMemoryText;

}  // namespace mnemo::audit::witness_kinds
