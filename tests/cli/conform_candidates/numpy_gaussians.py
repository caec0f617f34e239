#!/usr/bin/env python3
"""A candidate for `mnemo oracle conform`, in Python with numpy only: the oracle's gaussian_w2,
gaussian_kl and gaussian_barycenter (docs/oracle.md), with the contract's input checks.

    mnemo oracle conform --candidate "python3 numpy_gaussians.py"            # passes
    mnemo oracle conform --candidate "python3 numpy_gaussians.py --broken"   # must be caught

--broken plants two bugs the harness must find and shrink: a sign flip in gaussian_w2 (the std
term is subtracted) and the swapped KL direction in gaussian_kl (KL(b || a) for KL(a || b)).
gaussian_barycenter stays correct.
"""
import json
import math
import sys

import numpy as np

BROKEN = "--broken" in sys.argv[1:]


class Invalid(Exception):
    pass


def number(value, what):
    # JSON numbers only (bool is an int in Python, but not a JSON number); finite.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Invalid(f"{what} must be a number")
    if not math.isfinite(value):
        raise Invalid(f"{what} must be finite")
    return float(value)


def vector(request, field):
    value = request.get(field)
    if value is None:
        raise Invalid(f"{field}: required")
    if not isinstance(value, list):
        raise Invalid(f"{field}: must be an array of numbers")
    return np.array([number(v, f"{field}: entry [{i}]") for i, v in enumerate(value)], dtype=float)


def matrix(request, field):
    value = request.get(field)
    if value is None:
        raise Invalid(f"{field}: required")
    if not isinstance(value, list) or not all(isinstance(row, list) for row in value):
        raise Invalid(f"{field}: must be an array of rows")
    if len({len(row) for row in value}) > 1:
        raise Invalid(f"{field}: ragged rows")
    rows = [[number(v, f"{field}: entry [{i}][{j}]") for j, v in enumerate(row)]
            for i, row in enumerate(value)]
    return np.array(rows, dtype=float).reshape(len(rows), len(rows[0]) if rows else 0)


def gaussian(request, mean_field, std_field):
    mean, std = vector(request, mean_field), vector(request, std_field)
    if mean.size == 0:
        raise Invalid(f"{mean_field}: must not be empty")
    if std.size != mean.size:
        raise Invalid(f"{std_field}: has size {std.size}, expected {mean.size}")
    if not np.all(std > 0):
        raise Invalid(f"{std_field}: entries must be > 0")
    return mean, std


def pair(request):
    a, b = gaussian(request, "mean_a", "std_a"), gaussian(request, "mean_b", "std_b")
    if b[0].size != a[0].size:
        raise Invalid("mean_b: has the wrong size")
    return a, b


def gaussian_w2(request):
    (ma, sa), (mb, sb) = pair(request)
    std_term = np.sum((sa - sb) ** 2)
    return {"w2_squared": np.sum((ma - mb) ** 2) + (-std_term if BROKEN else std_term)}


def kl(ma, sa, mb, sb):
    # KL(N(ma, sa^2) || N(mb, sb^2)), summed over the coordinates.
    return np.sum(np.log(sb / sa) + (sa ** 2 + (ma - mb) ** 2) / (2 * sb ** 2) - 0.5)


def gaussian_kl(request):
    (ma, sa), (mb, sb) = pair(request)
    return {"kl": kl(mb, sb, ma, sa) if BROKEN else kl(ma, sa, mb, sb)}


def gaussian_barycenter(request):
    means, stds, weights = matrix(request, "means"), matrix(request, "stds"), vector(request, "weights")
    if means.shape[0] == 0 or means.shape[1] == 0:
        raise Invalid("means: must not be empty")
    if stds.shape != means.shape:
        raise Invalid("stds: has the wrong shape")
    if not np.all(stds > 0):
        raise Invalid("stds: entries must be > 0")
    if weights.size != means.shape[0] or not np.all(weights >= 0) or abs(weights.sum() - 1) > 1e-9:
        raise Invalid("weights: must be a probability vector, one per row of means")
    return {"mean": weights @ means, "std": weights @ stds}


OPS = {"gaussian_w2": gaussian_w2, "gaussian_kl": gaussian_kl,
       "gaussian_barycenter": gaussian_barycenter}


def plain(value):
    # numpy scalars and arrays to JSON numbers and lists; a non-finite result is an error.
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    value = float(value)
    if not math.isfinite(value):
        raise Invalid("output is not finite")
    return value


def answer(line):
    try:
        request = json.loads(line)
    except ValueError as e:
        return {"id": None, "ok": False, "error": f"malformed JSON: {e}"}
    if not isinstance(request, dict):
        return {"id": None, "ok": False, "error": "request: must be a JSON object"}
    rid, op = request.get("id"), request.get("op")
    if op == "ops":
        return {"id": rid, "ok": True, "ops": list(OPS) + ["ops"], "version": "1.1"}
    if op not in OPS:
        return {"id": rid, "ok": False, "error": f"op: unknown op {op!r}"}
    try:
        results = {key: plain(value) for key, value in OPS[op](request).items()}
    except Invalid as e:
        return {"id": rid, "ok": False, "error": str(e)}
    return {"id": rid, "ok": True, **results}


for line in sys.stdin:
    if line.strip():
        # repr-exact doubles (Python prints the shortest round-trip form); no NaN/Infinity.
        print(json.dumps(answer(line), allow_nan=False), flush=True)
