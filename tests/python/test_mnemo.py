"""The `mnemo` Python module against the `mnemo oracle` binary (docs/python.md, docs/oracle.md).

Run by ctest (label cli) with Debian's /usr/bin/python3 and
  PYTHONPATH        the directory of the built module (mnemo.<abi>.so),
  MNEMO_BINARY      the `mnemo` executable of the same build,
  MNEMO_SOURCE_DIR  the source tree (examples/oracle_requests.jsonl, tests/data/oracle_golden/).
The golden set (tests/data/oracle_golden/) is compared when it exists; MNEMO_REQUIRE_GOLDEN=1
makes its absence a failure.

The module calls the oracle's own handlers, so on the same build its numbers must be the very
doubles the binary prints (%.17g, bit-identical after parsing) and its errors the binary's messages.
"""

import json
import math
import os
import random
import struct
import subprocess
import threading
import unittest

import numpy as np

import mnemo

SOURCE_DIR = os.environ.get("MNEMO_SOURCE_DIR", "")
BINARY = os.environ.get("MNEMO_BINARY", "")
GOLDEN_DIR = os.environ.get("MNEMO_GOLDEN_DIR") or os.path.join(SOURCE_DIR, "tests", "data",
                                                                "oracle_golden")


def run_binary(requests):
    """The binary's answers (parsed) to `requests` (dicts), one process for all of them."""
    text = "".join(json.dumps(r, allow_nan=False) + "\n" for r in requests)
    out = subprocess.run([BINARY, "oracle"], input=text, capture_output=True, text=True,
                         check=True, timeout=120)
    answers = [json.loads(line) for line in out.stdout.splitlines()]
    if len(answers) != len(requests):
        raise AssertionError(f"{len(requests)} requests, {len(answers)} answers")
    return answers


def parameters(function):
    """[(name, required)] from the signature line that starts the docstring."""
    first = function.__doc__.splitlines()[0]
    inside = first[first.index("(") + 1:first.rindex(")")]
    result = []
    for part in inside.split(", "):
        name, _, default = part.partition("=")
        result.append((name, default == ""))
    return result


def call_module(request):
    """The module's answer to an oracle request: ("ok", dict) or ("error", message)."""
    function = getattr(mnemo, request["op"])
    params = parameters(function)
    # The oracle ignores fields it does not know (comments, tags); so does this translation. A
    # required field the request lacks is None: absent and null are one case in the contract
    # ("<field>: required"), while omitting the argument is Python's TypeError.
    kwargs = {name: None for name, required in params if required}
    kwargs.update({k: v for k, v in request.items() if k in {name for name, _ in params}})
    try:
        return "ok", function(**kwargs)
    except ValueError as e:
        return "error", str(e)


def bits(x):
    return struct.pack("<d", x)


class Comparison:
    """Bit-for-bit comparison of a module result with a parsed binary answer."""

    def __init__(self, test):
        self.test = test

    def value(self, got, want, where):
        t = self.test
        if isinstance(want, bool):
            t.assertIs(type(got), bool, where)
            t.assertEqual(got, want, where)
        elif isinstance(want, str):
            t.assertIsInstance(got, str, where)
            t.assertEqual(got, want, where)
        elif isinstance(want, int):
            # Integers (iterations, floored) stay ints; a double that prints integral (%.17g of
            # 2.0 is "2") is a float in the module and an int in the parsed text.
            if isinstance(got, float):
                t.assertEqual(bits(got), bits(float(want)), where)
            else:
                t.assertIs(type(got), int, where)
                t.assertEqual(got, want, where)
        elif isinstance(want, float):
            t.assertIs(type(got), float, where)
            t.assertEqual(bits(got), bits(want), f"{where}: {got!r} vs {want!r}")
        elif isinstance(want, list):
            t.assertIsInstance(got, np.ndarray, where)
            self.array(got, want, where)
        else:
            t.fail(f"{where}: unexpected answer value {want!r}")

    def array(self, got, want, where):
        t = self.test
        expected = np.array(want)
        if expected.size == 0:
            t.assertEqual(got.size, 0, where)
            return
        t.assertEqual(got.shape, expected.shape, where)
        if expected.dtype.kind == "i" and got.dtype.kind == "i":
            t.assertEqual(got.dtype, np.int64, where)
            np.testing.assert_array_equal(got, expected, err_msg=where)
            return
        t.assertEqual(got.dtype, np.float64, where)
        # Same bits, so -0.0 ≠ 0.0 and every last digit counts.
        same = got.view(np.uint64) == expected.astype(np.float64).view(np.uint64)
        t.assertTrue(same.all(), f"{where}: {got!r} vs {want!r}")

    def answer(self, request, want):
        where = json.dumps(request)[:200]
        kind, got = call_module(request)
        if not want["ok"]:
            self.test.assertEqual(kind, "error", f"{where}: module answered {got!r}")
            self.test.assertEqual(got, want["error"], where)
            return
        self.test.assertEqual(kind, "ok", f"{where}: module raised {got!r}")
        fields = [k for k in want if k not in ("id", "ok")]
        self.test.assertEqual(list(got.keys()), fields, where)  # the documented order
        for key in fields:
            self.value(got[key], want[key], f"{where}: {key}")


# ----------------------------------------------------------------------------------------------
# Requests for the comparison: examples/oracle_requests.jsonl, seeded random ones, edge cases.

def example_requests():
    path = os.path.join(SOURCE_DIR, "examples", "oracle_requests.jsonl")
    requests = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            try:
                request = json.loads(line)
            except json.JSONDecodeError:
                continue  # the malformed example line: the module has no text to parse
            if isinstance(request, dict) and request.get("op") in mnemo.OPS:
                requests.append(request)
    return requests


def random_requests(seed=20261221, per_op=4):
    rng = random.Random(seed)

    def vec(n, lo=-2.0, hi=2.0):
        return [rng.uniform(lo, hi) for _ in range(n)]

    def mat(r, c, lo=-2.0, hi=2.0):
        return [vec(c, lo, hi) for _ in range(r)]

    def prob(n):
        w = [rng.uniform(0.05, 1.0) for _ in range(n)]
        s = sum(w)
        return [x / s for x in w]

    out = []
    for _ in range(per_op):
        d, m = rng.randint(1, 4), rng.randint(1, 6)
        kernel = rng.choice(["mixed", "cosine", "euclidean", "inverse_distance", "attention"])
        sim = {"query": vec(d), "keys": mat(m, d), "kernel": kernel, "alpha": rng.random()}
        if kernel == "attention":
            h = rng.randint(1, 3)
            sim.update(w_query=mat(h, d), w_key=mat(h, d))
        out.append(dict(op="similarity", **sim))
        retrieve = dict(op="retrieve", values=mat(m, rng.randint(1, 3)),
                        weighting=rng.choice(["softmax", "median_softmax", "exp_distance",
                                              "inverse_distance"]),
                        temperature=rng.uniform(0.1, 2.0), **sim)
        if rng.random() < 0.5:
            retrieve["k"] = rng.randint(0, m)
        else:
            retrieve.update(k_min=1, k_max=rng.randint(1, m))
        out.append(retrieve)
        fuse = dict(op="fuse_gradient", grad=vec(d), grad_hist=vec(d),
                    form=rng.choice(["recursive", "convex"]), alpha=rng.uniform(0.1, 3.0))
        if rng.random() < 0.5:
            fuse["grad_all_prev"] = vec(d)
        if rng.random() < 0.3:
            fuse["beta"] = rng.random()
        out.append(fuse)
        out.append(dict(op="perturb_action", action=vec(d), direction=vec(d),
                        t=rng.uniform(0, 10), t_max=10, lambda_min=0.01, lambda_max=0.2))
        pair = dict(mean_a=vec(d), std_a=vec(d, 0.1, 2), mean_b=vec(d), std_b=vec(d, 0.1, 2))
        out.append(dict(op="gaussian_w2", **pair))
        out.append(dict(op="gaussian_kl", **pair))
        k = rng.randint(1, 4)
        out.append(dict(op="gaussian_barycenter", means=mat(k, d), stds=mat(k, d, 0.1, 2),
                        weights=prob(k)))
        out.append(dict(op="gaussian_prox", mean_hist=vec(d), std_hist=vec(d, 0.1, 2),
                        mean_anchor=vec(d), std_anchor=vec(d, 0.1, 2),
                        rho=rng.uniform(0.05, 5), kl=rng.choice(["forward", "reverse"])))
        n, c = rng.randint(1, 5), rng.randint(1, 5)
        out.append(dict(op="sinkhorn", a=prob(n), b=prob(c), cost=mat(n, c, 0, 1),
                        epsilon=rng.uniform(0.05, 1), domain=rng.choice(["log", "plain"])))
        out.append(dict(op="categorical_fuse", p=prob(n), p_hist=prob(n),
                        epsilon=rng.uniform(0.05, 1)))
        s = rng.randint(2, 5)
        out.append(dict(op="gaussian_sample_fuse", samples_a=mat(s, d), samples_b=mat(s, d),
                        epsilon=rng.uniform(0.2, 2),
                        transport=rng.choice(["as_written", "barycentric_projection"]),
                        ddof=rng.randint(0, 1)))
    return out


# Failures of each tier the oracle reports, and results at the edge of the double range.
EDGE_REQUESTS = [
    {"op": "gaussian_w2", "mean_a": [0, 1], "std_a": [1, -1], "mean_b": [0, 0], "std_b": [1, 1]},
    {"op": "gaussian_w2", "mean_a": [0], "std_a": [1], "mean_b": [0, 0], "std_b": [1, 1]},
    {"op": "sinkhorn", "a": [0.5, 0.5], "b": [0.5, 0.5]},
    {"op": "similarity", "query": [1.0, 0.0], "keys": [[1.0, 0.0], [0.0]]},
    {"op": "similarity", "query": [1.0, "0.0"], "keys": [[1.0, 0.0]]},
    {"op": "similarity", "query": [1.0, 0.0], "keys": [[1.0, 0.0]], "alpha": "0.5"},
    {"op": "similarity", "query": [1.0, 0.0], "keys": [[1.0, 0.0]], "alpha": {"x": 1}},
    {"op": "similarity", "query": [1.0, 0.0], "keys": [[1.0, 0.0]], "kernel": "attention"},
    {"op": "similarity", "query": [1.0, 0.0], "keys": [], "kernel": "cosine"},
    {"op": "retrieve", "query": [1.0], "keys": [], "values": []},
    {"op": "retrieve", "query": [1.0], "keys": [[1.0]], "values": [[2.0]], "k": 1, "k_max": 1},
    {"op": "retrieve", "query": [1.0], "keys": [[1.0]], "values": [[2.0]], "k": 1.5},
    {"op": "fuse_gradient", "grad": [1.0, 2.0], "grad_hist": [1.0], "eps": 0.7},
    {"op": "fuse_gradient", "grad": [0.0], "grad_hist": [-0.0], "beta": 0.0},
    {"op": "perturb_action", "action": [0.0], "direction": [0.0], "t": 0},
    {"op": "gaussian_kl", "mean_a": [1e300], "std_a": [1e-300], "mean_b": [-1e300],
     "std_b": [1e-300]},
    {"op": "gaussian_prox", "mean_hist": [1e308], "std_hist": [1], "mean_anchor": [-1e308],
     "std_anchor": [1], "rho": 1},
    {"op": "gaussian_prox", "mean_hist": [0], "std_hist": [1], "mean_anchor": [0],
     "std_anchor": [1], "rho": 1, "kl": "sideways"},
    {"op": "gaussian_barycenter", "means": [[0.0]], "stds": [[1.0]], "weights": [0.5]},
    {"op": "categorical_fuse", "p": [1.0, 0.0], "p_hist": [0.0, 1.0], "epsilon": 1e-3,
     "domain": "plain"},
    {"op": "gaussian_sample_fuse", "samples_a": [[1.0], [1.0]], "samples_b": [[0.0], [2.0]]},
    {"op": "gaussian_sample_fuse", "samples_a": [[1.0]], "samples_b": [[0.0]]},
    {"op": "sinkhorn", "a": [0.5, 0.5], "b": [1.0], "cost": [[0.0], [1.0]], "max_iter": 1,
     "tol": 1e-300},
]


class AgreesWithTheBinary(unittest.TestCase):
    def setUp(self):
        if not (BINARY and os.path.exists(BINARY)):
            # CI sets MNEMO_NO_SKIP=1: there a missing binary is a failure (tests/CMakeLists.txt).
            if os.environ.get("MNEMO_NO_SKIP") == "1":
                self.fail(f"MNEMO_BINARY '{BINARY}' does not exist (MNEMO_NO_SKIP=1)")
            self.skipTest("MNEMO_BINARY (the mnemo executable) not set")

    def compare_all(self, requests):
        answers = run_binary(requests)
        compare = Comparison(self)
        for request, answer in zip(requests, answers):
            with self.subTest(request=json.dumps(request)[:120]):
                compare.answer(request, answer)

    def test_ops_are_the_binary_ops_but_ops(self):
        (answer,) = run_binary([{"op": "ops"}])
        self.assertEqual(list(mnemo.OPS), [op for op in answer["ops"] if op != "ops"])
        self.assertEqual(mnemo.PROTOCOL_VERSION, answer["version"])
        self.assertEqual(mnemo.__version__, answer["mnemo_version"])
        for op in mnemo.OPS:
            self.assertTrue(callable(getattr(mnemo, op)), op)

    def test_example_requests(self):
        requests = example_requests()
        self.assertGreaterEqual(len(requests), 15)  # one per op plus the bad lines
        self.compare_all(requests)

    def test_random_requests(self):
        self.compare_all(random_requests())

    def test_edge_and_error_requests(self):
        self.compare_all(EDGE_REQUESTS)

    def test_golden_requests(self):
        cases = golden_cases()
        if cases is None:
            self.skipTest(f"no golden set at {GOLDEN_DIR}")
        self.compare_all([request for _, _, request, _, _ in cases])


def golden_cases():
    """[(op, case, request, response, tolerances)] of tests/data/oracle_golden/, or None."""
    manifest_path = os.path.join(GOLDEN_DIR, "manifest.json")
    if not os.path.exists(manifest_path):
        if os.environ.get("MNEMO_REQUIRE_GOLDEN") == "1":
            raise AssertionError(f"MNEMO_REQUIRE_GOLDEN=1 but {manifest_path} does not exist")
        return None
    with open(manifest_path, encoding="utf-8") as f:
        manifest = json.load(f)
    cases = []
    for op, entry in manifest["ops"].items():
        with open(os.path.join(GOLDEN_DIR, entry["file"]), encoding="utf-8") as f:
            for line in f:
                if line.strip():
                    c = json.loads(line)
                    request = dict(c["request"], op=op)
                    cases.append((op, c["case"], request, c["response"], entry["tolerances"]))
    return cases


class MatchesTheGoldenSet(unittest.TestCase):
    """The stored responses, by the manifest's per-field tolerances (another build may differ)."""

    def close(self, got, want, tol, where):
        if tol["compare"] == "informative":
            return
        if tol["compare"] == "exact":
            if isinstance(got, np.ndarray):
                got = got.tolist()
            self.assertEqual(got, want, where)
            return
        self.assertEqual(tol["compare"], "numeric", where)
        g = np.asarray(got, dtype=np.float64)
        w = np.asarray(want, dtype=np.float64)
        if w.size == 0:
            self.assertEqual(g.size, 0, where)
            return
        self.assertEqual(g.shape, w.shape, where)
        ok = np.abs(g - w) <= tol["atol"] + tol["rtol"] * np.abs(w)
        self.assertTrue(ok.all(), f"{where}: {g.tolist()!r} vs {w.tolist()!r}")

    def test_golden_responses(self):
        cases = golden_cases()
        if cases is None:
            self.skipTest(f"no golden set at {GOLDEN_DIR}")
        for op, name, request, response, tolerances in cases:
            with self.subTest(op=op, case=name):
                kind, got = call_module(request)
                if not response["ok"]:
                    self.assertEqual(kind, "error", f"{op}/{name}: module answered {got!r}")
                    tol = tolerances.get("error", {"compare": "exact"})
                    if tol["compare"] == "error_field":
                        self.assertEqual(got.split(":")[0], response["error"].split(":")[0])
                    else:
                        self.assertEqual(got, response["error"])
                    continue
                self.assertEqual(kind, "ok", f"{op}/{name}: module raised {got!r}")
                for key, want in response.items():
                    if key in ("id", "ok"):
                        continue
                    self.assertIn(key, got, f"{op}/{name}")
                    self.close(got[key], want, tolerances[key], f"{op}/{name}: {key}")


# ----------------------------------------------------------------------------------------------
# The module's own surface: signatures, inputs, outputs, errors (docs/python.md).

class Surface(unittest.TestCase):
    def test_parameters_are_the_oracle_fields(self):
        # cli/oracle/ops.cc's one-line field summary of each op names the same fields. retrieve's
        # omits the attention matrices, which it reads with the other similarity fields.
        extra = {"retrieve": {"w_query", "w_key"}}
        for op in mnemo.OPS:
            summary = mnemo._ORACLE_FIELDS[op]
            tokens = {t.strip("[]") for t in summary.split()} - {"|", ""}
            names = {name for name, _ in parameters(getattr(mnemo, op))}
            self.assertEqual(names, tokens | extra.get(op, set()), op)

    def test_docstring_starts_with_signature_and_summary(self):
        doc = mnemo.gaussian_prox.__doc__
        self.assertTrue(doc.startswith(
            "gaussian_prox(mean_hist, std_hist, mean_anchor, std_anchor, rho, kl='forward')"))
        self.assertIn("eq. 15", doc.splitlines()[2])
        self.assertEqual(parameters(mnemo.sinkhorn),
                         [("a", True), ("b", True), ("cost", True), ("epsilon", False),
                          ("max_iter", False), ("tol", False), ("domain", False)])

    def test_w2_of_one_dimensional_gaussians(self):
        # W_2² = (m1 − m2)² + (s1 − s2)², exact in doubles for these dyadic values.
        r = mnemo.gaussian_w2(mean_a=[0.5], std_a=[2.0], mean_b=[-1.0], std_b=[0.75])
        self.assertEqual(r, {"w2_squared": 1.5 ** 2 + 1.25 ** 2})

    def test_result_types(self):
        r = mnemo.retrieve(query=[1.0, 0.0], keys=[[1.0, 0.0], [0.0, 1.0], [0.6, 0.8]],
                           values=[[1.0], [2.0], [3.0]], k=2)
        self.assertEqual(r["indices"].dtype, np.int64)
        # keys[0] is the query; keys[2] is nearer to it than keys[1] in angle and in distance.
        self.assertEqual(r["indices"].tolist(), [0, 2])
        self.assertEqual(r["weights"].dtype, np.float64)
        self.assertEqual(r["aggregate"].shape, (1,))
        self.assertAlmostEqual(float(r["weights"].sum()), 1.0, places=15)
        s = mnemo.sinkhorn(a=[0.5, 0.5], b=[0.25, 0.75], cost=[[0.0, 1.0], [1.0, 0.0]])
        self.assertEqual(s["plan"].shape, (2, 2))
        self.assertIs(type(s["iterations"]), int)
        self.assertIs(type(s["converged"]), bool)
        self.assertIsInstance(s["message"], str)
        self.assertIs(type(s["objective"]), float)
        # Marginals of the plan: rows sum to a, columns to b (within tol = 1e-9 in ‖·‖₁).
        np.testing.assert_allclose(s["plan"].sum(axis=1), [0.5, 0.5], atol=1e-9)
        np.testing.assert_allclose(s["plan"].sum(axis=0), [0.25, 0.75], atol=1e-9)

    def test_empty_results_keep_their_shape_and_dtype(self):
        r = mnemo.retrieve(query=[1.0, 2.0], keys=[], values=[])
        self.assertEqual(r["indices"].shape, (0,))
        self.assertEqual(r["indices"].dtype, np.int64)
        self.assertEqual(r["weights"].shape, (0,))
        self.assertEqual(r["weights"].dtype, np.float64)
        self.assertEqual(mnemo.similarity(query=[1.0], keys=[])["scores"].shape, (0,))

    def test_dtypes_are_read_as_their_double_values(self):
        f64 = mnemo.gaussian_w2([0.1], [1.5], [0.0], [1.0])["w2_squared"]
        # float32 widens exactly: the answer is that of the float32 value as a double.
        f32 = mnemo.gaussian_w2(np.float32([0.1]), [1.5], [0.0], [1.0])["w2_squared"]
        self.assertEqual(f32, float(np.float32(0.1)) ** 2 + 0.25)
        self.assertNotEqual(f32, f64)
        ints = mnemo.gaussian_w2(np.array([3], dtype=np.int8), np.array([2], dtype=np.uint16),
                                 np.array([0], dtype=np.int64), [1])["w2_squared"]
        self.assertEqual(ints, 9.0 + 1.0)
        self.assertEqual(mnemo.gaussian_w2(np.float16([0.5]), [1], [0], [1])["w2_squared"], 0.25)
        # Scalars as numpy scalars and 0-d arrays; integer fields from numpy integers.
        a = mnemo.perturb_action(action=[0.0], direction=[2.0], t=np.float64(0.5),
                                 t_max=np.array(1.0), lambda_min=0, lambda_max=np.int32(1))
        self.assertEqual(a["lambda"], 0.5)
        r = mnemo.retrieve(query=[1.0], keys=[[1.0], [2.0]], values=[[1.0], [2.0]], k=np.int64(1))
        self.assertEqual(r["indices"].shape, (1,))

    def test_layouts_do_not_matter(self):
        rng = np.random.default_rng(7)
        big = rng.normal(size=(6, 8))
        samples_a = big[::2, ::2]              # strided view
        samples_b = np.asfortranarray(big[1::2, 1::2])
        want = mnemo.gaussian_sample_fuse(np.ascontiguousarray(samples_a),
                                          np.ascontiguousarray(samples_b))
        got = mnemo.gaussian_sample_fuse(samples_a, samples_b)
        for key in want:
            np.testing.assert_array_equal(np.asarray(got[key]), np.asarray(want[key]), key)
        # Lists, tuples and arrays give the same request.
        self.assertEqual(mnemo.gaussian_w2((0.5,), [1.0], np.array([0.0]), [1.0]),
                         mnemo.gaussian_w2([0.5], [1.0], [0.0], [1.0]))

    def test_objects_with_array_interface(self):
        class Tensor:  # e.g. a CPU torch tensor: numpy reads it through __array__
            def __array__(self, dtype=None):
                return np.array([0.5, 1.5], dtype=dtype)

        self.assertEqual(mnemo.gaussian_w2(Tensor(), [1, 1], [0, 0], [1, 1])["w2_squared"],
                         0.25 + 2.25)

    def test_bad_inputs_name_the_field(self):
        cases = [
            (dict(mean_a=[np.nan]), "mean_a: entry [0] must be finite (got nan)"),
            (dict(mean_a=[math.inf]), "mean_a: entry [0] must be finite (got inf)"),
            (dict(mean_a=np.array([True])),
             "mean_a: entry [0] must be a number (got boolean true)"),
            (dict(mean_a=np.array([1 + 2j])),
             "mean_a: must be an array of real numbers (got an array of dtype complex128)"),
            (dict(mean_a=np.zeros((1, 1))), "mean_a: entry [0] must be a number (got array"),
            (dict(mean_a="0.5"), "mean_a: must be an array of numbers (got string \"0.5\")"),
            (dict(std_a=[-1.0]), "std_a: entry [0] must be > 0 (got -1)"),
            (dict(mean_b=[0.0, 0.0], std_b=[1.0, 1.0]),
             "mean_b: has size 2, expected 1 (the size of mean_a)"),
            (dict(mean_a=object()),
             "mean_a: must be a number, a string, a list, a dict or an array (got object)"),
        ]
        base = dict(mean_a=[0.0], std_a=[1.0], mean_b=[0.0], std_b=[1.0])
        for change, message in cases:
            with self.subTest(change=repr(change)):
                with self.assertRaises(ValueError) as raised:
                    mnemo.gaussian_w2(**dict(base, **change))
                self.assertTrue(str(raised.exception).startswith(message),
                                f"{raised.exception} does not start with {message}")

    def test_non_finite_result_raises(self):
        with self.assertRaises(ValueError) as raised:
            mnemo.gaussian_kl(mean_a=[1e300], std_a=[1e-300], mean_b=[-1e300], std_b=[1e-300])
        self.assertTrue(str(raised.exception).startswith("kl: output is not finite"),
                        str(raised.exception))

    def test_missing_none_and_unknown_arguments(self):
        with self.assertRaisesRegex(TypeError, "missing required argument 'rho'"):
            mnemo.gaussian_prox([0.0], [1.0], [0.0], [1.0])
        with self.assertRaisesRegex(ValueError, "^rho: required$"):
            mnemo.gaussian_prox([0.0], [1.0], [0.0], [1.0], None)
        with self.assertRaises(TypeError):
            mnemo.gaussian_prox([0.0], [1.0], [0.0], [1.0], 1.0, kl_direction="forward")
        # None for an optional field is the default, as an omitted one.
        self.assertEqual(mnemo.gaussian_prox([0.5], [1.0], [0.0], [1.0], 1.0, kl=None),
                         mnemo.gaussian_prox([0.5], [1.0], [0.0], [1.0], 1.0))

    def test_defaults_shown_are_the_behaviour(self):
        # Sending the signature's defaults changes nothing.
        base = dict(p=[0.7, 0.2, 0.1], p_hist=[0.2, 0.5, 0.3])
        explicit = dict(base, epsilon=0.1, max_iter=1000, tol=1e-9, domain="log")
        self.assertIn("epsilon=0.1, max_iter=1000, tol=1e-09, domain='log'",
                      mnemo.categorical_fuse.__doc__.splitlines()[0])
        a, b = mnemo.categorical_fuse(**base), mnemo.categorical_fuse(**explicit)
        self.assertEqual(a.keys(), b.keys())
        for key in a:
            np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), key)

    def test_deep_nesting_is_an_error_not_a_crash(self):
        x = [0.0]
        for _ in range(100):
            x = [x]
        with self.assertRaisesRegex(ValueError, "^mean_a: nested deeper than"):
            mnemo.gaussian_w2(x, [1.0], [0.0], [1.0])
        cycle = []
        cycle.append(cycle)
        with self.assertRaisesRegex(ValueError, "^mean_a: nested deeper than"):
            mnemo.gaussian_w2(cycle, [1.0], [0.0], [1.0])

    def test_threads_get_the_same_answers(self):
        # The GIL is released around the reference call: concurrent calls must not interfere.
        request = dict(a=[0.2, 0.3, 0.5], b=[0.6, 0.4], cost=[[0.0, 1.0], [1.0, 0.0], [0.3, 0.2]],
                       epsilon=0.05)
        want = mnemo.sinkhorn(**request)["plan"]
        results = []

        def work():
            for _ in range(20):
                results.append(mnemo.sinkhorn(**request)["plan"])

        threads = [threading.Thread(target=work) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(len(results), 80)
        for plan in results:
            np.testing.assert_array_equal(plan, want)


if __name__ == "__main__":
    unittest.main()
