// Witness kinds of Appendix B (witnesses_kinds.h, docs/audit-witnesses.md): Theorem B.3's bound
// by exact moment propagation in rationals, and Lemma B.4's sides on a discounted LQR from Stein
// equations solved in Kronecker form (theory/discounted_lqr.h has the formulas).
#include "cli/audit/witnesses_kinds.h"

namespace mnemo::audit::witness_kinds {
namespace {

// Theorem B.3 (theory/claim_b3.cc): readings R1, R2, R3b, R3c, R5 on the ledger's dyadic
// instances, with the corrected R4 bound (chi+, |J(theta0) - J*|) where it applies.
constexpr std::string_view kB3ExactMomentsText = R"PY(

def b3_min_gradient(lams, u0, var_n, eta, T):
    """min over t = 0..T-1 of E|g_t|^2 for the diagonal quadratic with curvatures lams (g = the
    gradient, -lam u for J = -lam/2 u^2 ascended, +lam u for F = lam/2 u^2 descended: the same
    iterates), in exact rationals: E u_t = (1 - eta lam)^t u0, Var u_{t+1} = (1 - eta lam)^2
    Var u_t + eta^2 Var n; E g_t^2 = lam^2 ((E u_t)^2 + Var u_t) per coordinate."""
    m, var = list(u0), [Fraction(0)] * len(u0)
    best = None
    for _ in range(T):
        e = sum(l * l * (mj * mj + vj) for l, mj, vj in zip(lams, m, var))
        best = e if best is None or e < best else best
        m = [(1 - eta * l) * mj for l, mj in zip(lams, m)]
        var = [(1 - eta * l) ** 2 * vj + eta * eta * n for l, vj, n in zip(lams, var, var_n)]
    return best


def b3_chi(b, root, rho):
    """(B.1a): chi = (1 - beta)^2 + beta^2 kappa + 2 beta (1 - beta) rho sqrt(kappa)."""
    return (1 - b) ** 2 + b * b * root * root + 2 * b * (1 - b) * rho * root


def b3_theorem(w, label, reading):
    """Theorem B.3's (18) with B = 0: min_t E|g_t|^2 <= 2 gap/(eta T) + L eta chi sigma^2, all in
    exact rationals from the ledger's dyadic numbers. Readings: R1 ascent on J = -lambda/2 u^2
    with gap = J(theta0) - sup J; R2 noise-free ascent on the convex Huber J, gap = J(theta0) -
    inf J; R3b/R3c descent on F = |u|^2/2, gap = F(theta0) - inf F, (A2) bounds / coordinatewise
    correlation; R5 noise-free ascent on J = -u^2/2 with R4's gap J* - J(theta0) and eta =
    1/(2 L_one_sided). The noise: xi = std_xi e, zeta = std_zeta (rho e + sqrt(1 - rho^2) e'),
    e, e' Rademacher, so Var n = (1-b)^2 std_xi^2 + b^2 std_zeta^2 + 2 b (1-b) rho std_xi std_zeta
    (R3c per coordinate with rho = -1)."""
    v = w["values"]
    q = lambda x: Fraction(x)
    eta, T = q(v["eta"]), v["T"]
    corrected = None
    if reading == "R2":
        premise("eta <= 1/(2L)", eta <= 1 / (2 * q(v["L"])))
        h = lambda x: x * x / 2 if abs(x) <= 1 else abs(x) - Fraction(1, 2)
        dh = lambda x: max(Fraction(-1), min(Fraction(1), x))
        theta, lhs = q(v["theta0"]), None
        consistent("J_theta0 = J(theta0)", h(theta), v["J_theta0"])
        for _ in range(T):
            g = dh(theta)
            lhs = g * g if lhs is None or g * g < lhs else lhs
            theta += eta * g
        rhs = 2 * (h(q(v["theta0"])) - q(v["J_star"])) / (eta * T)
    elif reading == "R5":
        u0 = q(v["theta0"])
        consistent("L_one_sided = 1/(2 eta) (eta <= 1/(2L) met for the one-sided constant)",
                   1 / (2 * eta), v["L_one_sided"])
        lhs = b3_min_gradient([Fraction(1)], [u0], [Fraction(0)], eta, T)
        consistent("J_theta0 = -theta0^2/2", -u0 * u0 / 2, v["J_theta0"])
        rhs = 2 * (q(v["J_star"]) + u0 * u0 / 2) / (eta * T)
    else:
        b, root, rho, s2 = q(v["beta_mix"]), q(v["sqrt_kappa"]), q(v["rho_corr"]), q(v["sigma2_noise"])
        L = q(v["L"])
        premise("eta <= 1/(2L)", eta <= 1 / (2 * L))
        premise("sqrt_kappa < 1, 0 <= beta <= 1, -1 <= rho <= 1",
                root < 1 and 0 <= b <= 1 and -1 <= rho <= 1)
        if reading == "R3c":
            tx, tz = q(v["t_xi"]), q(v["t_zeta"])
            sx = [(1 - tx * tx) / (1 + tx * tx), 2 * tx / (1 + tx * tx)]
            sz = [root * (1 - tz * tz) / (1 + tz * tz), root * 2 * tz / (1 + tz * tz)]
            same_vector("std_xi", [float(x) for x in sx], v["std_xi"])
            same_vector("std_zeta", [float(z) for z in sz], v["std_zeta"])
            premise("(A2) equalities: E|xi|^2 = sigma^2, E|zeta|^2 = kappa sigma^2",
                    sum(x * x for x in sx) == s2 and sum(z * z for z in sz) == root * root * s2)
            u0 = [q(x) for x in v["theta0"]]
            lams = [L, L]
        else:
            sx, sz = [q(v["std_xi"])], [q(v["std_zeta"])]
            premise("(A2): E xi^2 <= sigma^2, E zeta^2 <= kappa sigma^2",
                    sx[0] ** 2 <= s2 and sz[0] ** 2 <= root * root * s2)
            u0 = [q(v["theta0"])]
            lams = [q(v.get("lambda", v["L"]))]
            premise("L = lambda (the curvature)", lams[0] == L)
        var_n = [(1 - b) ** 2 * x * x + b * b * z * z + 2 * b * (1 - b) * rho * x * z
                 for x, z in zip(sx, sz)]
        lhs = b3_min_gradient(lams, u0, var_n, eta, T)
        half = sum(l * u * u for l, u in zip(lams, u0)) / 2  # |J(theta0) - J*| = F(theta0) - inf F
        gap = -half if reading == "R1" else half
        if "J_theta0" in v:
            consistent("J_theta0", -half if reading == "R1" else half, v["J_theta0"])
        rhs = 2 * gap / (eta * T) + L * eta * b3_chi(b, root, rho) * s2
        # The corrected statement (R4): gap = |J(theta0) - J*| (J* = sup J ascended, inf F
        # descended), chi+ = chi(beta, kappa, max(rho, 0)).
        corrected = 2 * half / (eta * T) + L * eta * b3_chi(b, root, max(rho, 0)) * s2
    check(label, w["relation"], lhs, rhs, "violated", w)
    check(label + ": by more than the audit's 1e-9", ">", lhs - rhs, Fraction(1, 10**9), "holds")
    if corrected is not None:
        check(label + " | corrected (R4): 2|J(theta0) - J*|/(eta T) + L eta chi+ sigma^2", "<=",
              lhs, corrected, "holds")
    if reading == "R5":
        check(label + " | corrected (R4) needs eta <= 1/(2 L_two_sided): not met", ">", eta,
              1 / (2 * q(v["L_two_sided"])), "holds")
)PY";

// Lemma B.4 (theory/claim_b4.cc): readings R1–R4 of (B.4a) and both (B.4c) readings; the
// corrected statement is the performance-difference lemma (identity and lower bound).
constexpr std::string_view kB4DiscountedLqrText = R"PY(

def b4_stein(M, C, gamma):
    """X = C + gamma M^T X M, solved as (I - gamma M^T (x) M^T) vec X = vec C (row-major vec;
    small n: the Kronecker form is (n^2)^2)."""
    k = M.shape[0]
    return np.linalg.solve(np.eye(k * k) - gamma * np.kron(M.T, M.T), C.reshape(-1)).reshape(k, k)


def b4_affine(v, K, c):
    """Discounted LQR, policy u = -K x + c (theory/discounted_lqr.h): z = (x, 1),
    G = [[A - BK, Bc], [0, 1]], L = [-K, c], C_z = diag(Q, 0) + L^T R L; P_z = C_z + gamma G^T P_z G,
    J = -tr(P_z Z0), Z0 = [[S0 + m0 m0^T, m0], [m0^T, 1]]; the normalised visitation's moments
    S = (1 - gamma) Z0 + gamma G S G^T. Returns (J, E_d[x], E_d[x x^T])."""
    A, B, Q, R = (np.asarray(v[k], dtype=float) for k in ("A", "B", "Q", "R"))
    gamma, n = v["gamma"], A.shape[0]
    m0, S0 = np.asarray(v["x0_mean"], dtype=float), np.asarray(v["x0_cov"], dtype=float)
    G = np.zeros((n + 1, n + 1))
    G[:n, :n], G[:n, n], G[n, n] = A - B @ K, B @ c, 1.0
    L = np.hstack([-K, c[:, None]])
    Cz = L.T @ R @ L
    Cz[:n, :n] += Q
    Z0 = np.zeros((n + 1, n + 1))
    Z0[:n, :n], Z0[:n, n], Z0[n, :n], Z0[n, n] = S0 + np.outer(m0, m0), m0, m0, 1.0
    Pz = b4_stein(G, Cz, gamma)
    S = b4_stein(G.T, (1 - gamma) * Z0, gamma)  # S = (1-g) Z0 + g G S G^T
    return -np.trace(Pz @ Z0), S[:n, n], S[:n, :n]


def b4_lemma(w, label, reading):
    """Lemma B.4 on a discounted LQR, every number exact (Lyapunov solves): pi(x) = -K x, the
    perturbed pi + lambda v; critic of pi: P = Q + K^T R K + gamma (A-BK)^T P (A-BK),
    H = R + gamma B^T P B, E = H K - gamma B^T P A, grad_a Q^pi(x, pi(x)) = 2 E x, L_Q = 2 lmax(H).
    (B.4a) rhs = lambda E_{d^pi}<grad_a Q, v> - (L_Q/2) lambda^2 |v|^2; lhs per reading: R1 dJ,
    R2 (1 - gamma) dJ, R3 dJ against rhs/(1 - gamma), R4 the eq. 32 difference
    E_{d^{pi+delta}} Q^pi(s, pi + delta) - E_{d^pi} Q^pi(s, pi); (B.4c) the same lhs against 0."""
    v = w["values"]
    A, B, Q, R = (np.asarray(v[k], dtype=float) for k in ("A", "B", "Q", "R"))
    K, d = np.asarray(v["K"], dtype=float), np.asarray(v["v"], dtype=float)
    gamma, lam, m = v["gamma"], v["lambda"], B.shape[1]
    premise("0 < gamma < 1", 0 < gamma < 1)
    premise("sqrt(gamma) rho(A - BK) < 1",
            np.sqrt(gamma) * max(abs(np.linalg.eigvals(A - B @ K))) < 1)
    j_pi, mean, second = b4_affine(v, K, np.zeros(m))
    j_pert, mean_pert, second_pert = b4_affine(v, K, lam * d)
    closed = A - B @ K
    P = b4_stein(closed, Q + K.T @ R @ K, gamma)
    H = R + gamma * B.T @ P @ B
    E = H @ K - gamma * B.T @ P @ A
    l_q = 2 * max(np.linalg.eigvalsh((H + H.T) / 2))
    vhv = float(d @ H @ d)
    align, align_pert = 2 * float(d @ E @ mean), 2 * float(d @ E @ mean_pert)
    for key, value in (("J_pi", j_pi), ("J_pi_plus_delta", j_pert), ("L_Q", l_q), ("vHv", vhv),
                       ("E_dpi_align", align), ("E_dpert_align", align_pert)):
        consistent(key, value, v[key], 1e-8)
    bound = lam * align - 0.5 * l_q * lam**2 * float(d @ d)
    eq32 = (-np.trace(P @ second_pert) + lam * align_pert - lam**2 * vhv) + np.trace(P @ second)
    lhs, rhs = {"R1": (j_pert - j_pi, bound), "R2": ((1 - gamma) * (j_pert - j_pi), bound),
                "R3": (j_pert - j_pi, bound / (1 - gamma)), "R4": (eq32, bound),
                "B4c_return": (j_pert - j_pi, 0.0), "B4c_eq32": (eq32, 0.0)}[reading]
    tol = v["tolerance"]
    check(label, w["relation"], lhs, rhs, "violated", w, tol)
    check(label + ": beyond the audit's tolerance", "<", lhs, rhs - tol, "holds")
    # The corrected statement (performance-difference lemma): dJ = (1/(1-gamma))
    # E_{d^{pi+delta}}[Q^pi(s, pi+delta) - Q^pi(s, pi)] (an identity) and dJ >= (1/(1-gamma))
    # (lambda E_{d^{pi+delta}}<grad_a Q, v> - (L_Q/2) lambda^2 |v|^2).
    middle = (lam * align_pert - lam**2 * vhv) / (1 - gamma)
    scale = 1e-9 * (1 + abs(j_pi) + abs(j_pert))
    check(label + " | corrected: PDL identity dJ = (1/(1-gamma)) E_{d^{pi+delta}}[dQ]", "<=",
          abs((j_pert - j_pi) - middle), scale, "holds")
    pdl_bound = (lam * align_pert - 0.5 * l_q * lam**2 * float(d @ d)) / (1 - gamma)
    check(label + " | corrected: dJ >= PDL bound under d^{pi+delta}", ">=", j_pert - j_pi,
          pdl_bound - scale, "holds")
)PY";

}  // namespace

constinit const std::string_view kB3ExactMoments = kB3ExactMomentsText;
constinit const std::string_view kB4DiscountedLqr = kB4DiscountedLqrText;

}  // namespace mnemo::audit::witness_kinds
