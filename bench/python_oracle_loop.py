#!/usr/bin/env python3
"""A plain Python/numpy answer loop for two oracle ops, the yardstick of bench/oracle_throughput.sh.

Reads request lines from stdin with `json`, answers `gaussian_w2` and `sinkhorn` with numpy and
writes each answer with `json.dumps`, one line per request, like `mnemo oracle` (docs/oracle.md):
the same response fields, the contract's defaults (Sinkhorn: epsilon 0.1, max_iter 1000, tol 1e-9,
log domain, or the standard scaling loop with "domain": "plain"). It checks no input beyond what
the two ops need: it is a speed yardstick, not a second oracle.
"""
import json
import sys

import numpy as np


def logsumexp(x, axis):
    top = np.max(x, axis=axis, keepdims=True)
    return np.squeeze(top, axis) + np.log(np.sum(np.exp(x - top), axis=axis))


def gaussian_w2(request):
    mean_a, std_a = np.asarray(request["mean_a"], float), np.asarray(request["std_a"], float)
    mean_b, std_b = np.asarray(request["mean_b"], float), np.asarray(request["std_b"], float)
    w2 = float(np.sum((mean_a - mean_b) ** 2) + np.sum((std_a - std_b) ** 2))
    return {"w2_squared": w2}


def sinkhorn(request):
    a = np.asarray(request["a"], float)
    b = np.asarray(request["b"], float)
    cost = np.asarray(request["cost"], float)
    eps = float(request.get("epsilon", 0.1))
    max_iter = int(request.get("max_iter", 1000))
    tol = float(request.get("tol", 1e-9))
    converged, iterations, error = False, 0, float("inf")
    if request.get("domain", "log") == "plain":
        kernel = np.exp(-cost / eps)
        u, v = np.ones_like(a), np.ones_like(b)
        for iterations in range(1, max_iter + 1):
            u = a / (kernel @ v)
            v = b / (kernel.T @ u)
            plan = u[:, None] * kernel * v[None, :]
            error = float(np.abs(plan.sum(1) - a).sum() + np.abs(plan.sum(0) - b).sum())
            if error <= tol:
                converged = True
                break
    else:
        log_a, log_b = np.log(a), np.log(b)
        f, g = np.zeros_like(a), np.zeros_like(b)
        for iterations in range(1, max_iter + 1):
            f = eps * (log_a - logsumexp((g[None, :] - cost) / eps, axis=1))
            g = eps * (log_b - logsumexp((f[:, None] - cost) / eps, axis=0))
            plan = np.exp((f[:, None] + g[None, :] - cost) / eps)
            error = float(np.abs(plan.sum(1) - a).sum() + np.abs(plan.sum(0) - b).sum())
            if error <= tol:
                converged = True
                break
    transport = float(np.sum(cost * plan))
    positive = plan[plan > 0]
    entropy = float(np.sum(positive * (np.log(positive) - 1.0)) - np.sum(plan[plan <= 0]))
    return {
        "plan": plan.tolist(),
        "transport_cost": transport,
        "objective": transport + eps * entropy,
        "iterations": iterations,
        "marginal_error": error,
        "converged": converged,
        "message": "converged" if converged else "max_iter reached",
    }


OPS = {"gaussian_w2": gaussian_w2, "sinkhorn": sinkhorn}


def main():
    out = sys.stdout
    for line in sys.stdin:
        if not line.strip():
            continue
        request = json.loads(line)
        response = {"id": request.get("id"), "ok": True}
        response.update(OPS[request["op"]](request))
        out.write(json.dumps(response, allow_nan=False) + "\n")
        out.flush()  # one answer per request as it is ready, as the oracle does


if __name__ == "__main__":
    main()
