#!/usr/bin/python3
"""One TD3 update step in PyTorch on one thread: the peer of bench/td3_bench's TD3Update/….

The same update as agents/td3/td3.cc (and CleanRL's td3_continuous_action.py, whose update this
follows step by step; written here from the algorithm, TD3 paper Alg. 1): target-policy
smoothing, both target critics, the clipped double-Q target, both critics' MSE losses with one
Adam step, and every policy_frequency-th (2nd) update the actor step and the three Polyak
updates. Shapes as td3_bench: --hidden 256 (Hopper: obs 11, act 3, 256-256) or --hidden 64
(Pendulum: obs 3, act 1, 64-64), batch 256, a fixed minibatch (replay sampling is not timed).

Timing: --warmup updates, then --repeats samples of --updates updates each (an even count, so the
delayed part is averaged in as in td3_bench); each sample's wall time / updates is one figure;
the median (and min, max) in microseconds per update is printed, and the median process CPU
time per update (cpu_us: less sensitive than wall time to other work sharing the core). One thread: OMP, MKL and
OpenBLAS thread counts are set to 1 before torch is imported, then torch.set_num_threads(1).

--variant cleanrl (default) is CleanRL's code as written: actor_loss.backward() also computes
qf1's parameter gradients (unused), torch.optim.Adam with its CPU defaults, Polyak through
`copy_(tau * p + (1 - tau) * t)`. --variant tuned gives the peer its best setup: qf1's
parameters are frozen during the actor step (as agents/td3 does: ParamGrad::kSkip), Adam with
foreach=True, Polyak with in-place lerp_. Same numbers in exact arithmetic.

The BLAS that torch loaded is reported from /proc/self/maps (libopenblas / libatlas / libblas /
libmkl) and, for OpenBLAS, its config and core name (the kernels it runs: OPENBLAS_CORETYPE
in the environment overrides its CPU detection).

Run by hand with Debian's python3-torch (/usr/bin/python3), not in CI:
  /usr/bin/python3 bench/pytorch_td3_update.py --hidden 256
"""

import argparse
import ctypes
import os
import statistics
import sys
import time

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402


class QNetwork(nn.Module):
    """Q(s, a): an MLP on [s; a], ReLU, one linear output."""

    def __init__(self, obs_dim, act_dim, hidden):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim + act_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, 1)

    def forward(self, s, a):
        x = torch.cat([s, a], 1)
        x = F.relu(self.fc1(x))
        x = F.relu(self.fc2(x))
        return self.fc3(x)


class Actor(nn.Module):
    """μ(s) = bias + scale · tanh(MLP(s)) on the box [low, high]."""

    def __init__(self, obs_dim, act_dim, hidden, low, high):
        super().__init__()
        self.fc1 = nn.Linear(obs_dim, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc_mu = nn.Linear(hidden, act_dim)
        self.register_buffer("action_scale", (high - low) / 2.0)
        self.register_buffer("action_bias", (high + low) / 2.0)

    def forward(self, s):
        x = F.relu(self.fc1(s))
        x = F.relu(self.fc2(x))
        return torch.tanh(self.fc_mu(x)) * self.action_scale + self.action_bias


class TD3Update:
    """The networks, optimisers and one update (CleanRL's hyper-parameters)."""

    def __init__(self, obs_dim, act_dim, hidden, variant):
        self.low = -torch.ones(act_dim)
        self.high = torch.ones(act_dim)
        self.gamma, self.tau = 0.99, 0.005
        self.policy_noise, self.noise_clip, self.policy_frequency = 0.2, 0.5, 2
        self.tuned = variant == "tuned"
        self.actor = Actor(obs_dim, act_dim, hidden, self.low, self.high)
        self.qf1 = QNetwork(obs_dim, act_dim, hidden)
        self.qf2 = QNetwork(obs_dim, act_dim, hidden)
        self.target_actor = Actor(obs_dim, act_dim, hidden, self.low, self.high)
        self.qf1_target = QNetwork(obs_dim, act_dim, hidden)
        self.qf2_target = QNetwork(obs_dim, act_dim, hidden)
        self.target_actor.load_state_dict(self.actor.state_dict())
        self.qf1_target.load_state_dict(self.qf1.state_dict())
        self.qf2_target.load_state_dict(self.qf2.state_dict())
        adam = {"lr": 3e-4}
        if self.tuned:
            adam["foreach"] = True
        self.q_optimizer = torch.optim.Adam(
            list(self.qf1.parameters()) + list(self.qf2.parameters()), **adam)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), **adam)
        self.step = 0

    def polyak(self, online, target):
        for p, t in zip(online.parameters(), target.parameters()):
            if self.tuned:
                t.data.lerp_(p.data, self.tau)
            else:
                t.data.copy_(self.tau * p.data + (1 - self.tau) * t.data)

    def update(self, obs, actions, rewards, next_obs, dones):
        self.step += 1
        with torch.no_grad():
            clipped_noise = (torch.randn_like(actions) * self.policy_noise).clamp(
                -self.noise_clip, self.noise_clip) * self.target_actor.action_scale
            next_actions = (self.target_actor(next_obs) + clipped_noise).clamp(
                self.low, self.high)
            qf1_next = self.qf1_target(next_obs, next_actions)
            qf2_next = self.qf2_target(next_obs, next_actions)
            min_next = torch.min(qf1_next, qf2_next)
            next_q = rewards.flatten() + (1 - dones.flatten()) * self.gamma * min_next.view(-1)
        qf1_values = self.qf1(obs, actions).view(-1)
        qf2_values = self.qf2(obs, actions).view(-1)
        qf_loss = F.mse_loss(qf1_values, next_q) + F.mse_loss(qf2_values, next_q)
        self.q_optimizer.zero_grad()
        qf_loss.backward()
        self.q_optimizer.step()
        if self.step % self.policy_frequency == 0:
            if self.tuned:
                self.qf1.requires_grad_(False)
            actor_loss = -self.qf1(obs, self.actor(obs)).mean()
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
            if self.tuned:
                self.qf1.requires_grad_(True)
            self.polyak(self.actor, self.target_actor)
            self.polyak(self.qf1, self.qf1_target)
            self.polyak(self.qf2, self.qf2_target)


def loaded_blas():
    """The BLAS / LAPACK shared objects mapped into this process, and OpenBLAS's own report."""
    paths = set()
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.split()[-1] if len(line.split()) >= 6 else ""
            name = os.path.basename(path)
            if any(key in name for key in ("openblas", "atlas", "libblas", "libmkl", "liblapack")):
                paths.add(os.path.realpath(path))
    report = ["blas_loaded: " + (", ".join(sorted(paths)) if paths else "none found")]
    for path in sorted(p for p in paths if os.path.basename(p).startswith("libopenblas")):
        try:
            lib = ctypes.CDLL(path)
            get_config = lib.openblas_get_config
            get_core = lib.openblas_get_corename
            get_threads = lib.openblas_get_num_threads
        except (OSError, AttributeError):
            continue
        get_config.restype = ctypes.c_char_p
        get_core.restype = ctypes.c_char_p
        report.append("openblas_config: " + get_config().decode())
        report.append("openblas_corename: " + get_core().decode())
        report.append("openblas_threads: %d" % get_threads())
    report.append("OPENBLAS_CORETYPE=" + os.environ.get("OPENBLAS_CORETYPE", "<unset>"))
    return report


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hidden", type=int, choices=(64, 256), default=256)
    parser.add_argument("--variant", choices=("cleanrl", "tuned"), default="cleanrl")
    parser.add_argument("--warmup", type=int, default=40, help="updates before timing")
    parser.add_argument("--updates", type=int, default=20, help="updates per sample (even)")
    parser.add_argument("--repeats", type=int, default=25, help="timed samples")
    parser.add_argument("--config", action="store_true", help="print torch.__config__.show()")
    args = parser.parse_args()
    if args.updates < 2 or args.updates % 2:
        parser.error("--updates must be even and >= 2 (got %d)" % args.updates)
    if args.repeats < 1 or args.warmup < 0:
        parser.error("--repeats must be >= 1 and --warmup >= 0")

    torch.set_num_threads(1)
    torch.manual_seed(1)
    obs_dim, act_dim = (11, 3) if args.hidden == 256 else (3, 1)
    batch = 256
    agent = TD3Update(obs_dim, act_dim, args.hidden, args.variant)
    obs = torch.randn(batch, obs_dim)
    actions = torch.rand(batch, act_dim) * 2 - 1
    rewards = torch.randn(batch, 1)
    next_obs = torch.randn(batch, obs_dim)
    dones = (torch.rand(batch, 1) < 0.01).float()
    for _ in range(args.warmup):
        agent.update(obs, actions, rewards, next_obs, dones)
    samples, cpu = [], []
    for _ in range(args.repeats):
        start, cpu_start = time.perf_counter(), time.process_time()
        for _ in range(args.updates):
            agent.update(obs, actions, rewards, next_obs, dones)
        samples.append((time.perf_counter() - start) / args.updates * 1e6)
        cpu.append((time.process_time() - cpu_start) / args.updates * 1e6)

    print("torch %s, threads %d" % (torch.__version__, torch.get_num_threads()))
    for line in loaded_blas():
        print(line)
    if args.config:
        print(torch.__config__.show())
    print("pytorch TD3Update/hidden:%d variant=%s median_us=%.1f min_us=%.1f max_us=%.1f "
          "cpu_us=%.1f repeats=%d updates=%d" % (
              args.hidden, args.variant, statistics.median(samples), min(samples),
              max(samples), statistics.median(cpu), args.repeats, args.updates))
    return 0


if __name__ == "__main__":
    sys.exit(main())
