#!/usr/bin/env python3
"""A candidate for `mnemo oracle conform` that misbehaves on purpose (Python standard library
only). It serves gaussian_w2 correctly for its first N requests after the `ops` handshake, then:

    --mode exit          exits with status 3
    --mode segv          kills itself with SIGSEGV
    --mode hang          stops answering (sleeps; the harness must time out and kill it)
    --mode flood         writes bytes without end and without a newline
    --mode out_of_order  answers request N twice, so request N+1 reads a stale answer
    --mode malformed     answers with a line that is not JSON
    --mode deep          answers with an array nested 100000 levels deep
    --after N            (default 2)

Used by tests/cli/oracle_conform_test.cc.
"""
import argparse
import json
import math
import os
import signal
import sys
import time

parser = argparse.ArgumentParser()
parser.add_argument("--mode", required=True,
                    choices=["exit", "segv", "hang", "flood", "out_of_order", "malformed", "deep"])
parser.add_argument("--after", type=int, default=2)
args = parser.parse_args()


def gaussian_w2(request):
    ma, sa, mb, sb = (request.get(f) for f in ("mean_a", "std_a", "mean_b", "std_b"))
    fields = (ma, sa, mb, sb)
    if not all(isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                           for x in v) for v in fields):
        raise ValueError("bad field")
    if not ma or len({len(v) for v in fields}) != 1 or not all(x > 0 for x in sa + sb):
        raise ValueError("bad sizes or stds")
    return sum((a - b) ** 2 for a, b in zip(ma, mb)) + sum((a - b) ** 2 for a, b in zip(sa, sb))


def answer(request):
    rid = request.get("id")
    if request.get("op") == "ops":
        return {"id": rid, "ok": True, "ops": ["gaussian_w2", "ops"], "version": "1.1"}
    try:
        value = gaussian_w2(request)
        if not math.isfinite(value):
            raise ValueError("not finite")
        return {"id": rid, "ok": True, "w2_squared": value}
    except ValueError as e:
        return {"id": rid, "ok": False, "error": str(e)}


served = 0
for line in sys.stdin:
    if not line.strip():
        continue
    request = json.loads(line)
    is_handshake = request.get("op") == "ops"
    if not is_handshake and served >= args.after:
        if args.mode == "exit":
            sys.exit(3)
        if args.mode == "segv":
            sys.stdout.flush()
            os.kill(os.getpid(), signal.SIGSEGV)
        if args.mode == "hang":
            time.sleep(3600)
        if args.mode == "flood":
            chunk = "x" * 65536
            while True:
                sys.stdout.write(chunk)
        if args.mode == "malformed":
            print("this is not JSON", flush=True)
            continue
        if args.mode == "deep":
            print("[" * 100000 + "]" * 100000, flush=True)
            continue
    text = json.dumps(answer(request), allow_nan=False)
    print(text, flush=True)
    if not is_handshake:
        served += 1
        if args.mode == "out_of_order" and served == args.after:
            print(text, flush=True)  # the same answer again
