#!/usr/bin/python3
"""One PPO minibatch step in PyTorch on one thread: the peer of PPOUpdate/… (bench/ppo_bench.cc).

The same step as agents/ppo/ppo.cc's MinibatchStep (and CleanRL's ppo_continuous_action.py,
whose update loop body this follows; written here from the algorithm, PPO paper eq. 7 and 9):
the actor's mean and the state-independent log-std, log-probabilities and entropy of the diagonal
Gaussian, the per-minibatch advantage normalisation, the clipped surrogate, the clipped value
loss, the entropy term, one backward pass, nn.utils.clip_grad_norm_ over every parameter (0.5)
and one Adam step (lr 3e-4, eps 1e-5). Tanh MLPs with orthogonal init as CleanRL. Shapes:
--hidden 64 (Pendulum: obs 3, act 1, 64-64) or --hidden 256 (Hopper: obs 11, act 3, 256-256);
a fixed minibatch of 256 samples (the rollout and GAE are not timed).

--variant cleanrl (default) is CleanRL's code as written (torch.optim.Adam with its CPU
defaults); --variant tuned uses Adam(foreach=True) and zero_grad(set_to_none=True).

Timing and the BLAS report as bench/pytorch_td3_update.py. Run by hand with Debian's
python3-torch (/usr/bin/python3), not in CI:
  /usr/bin/python3 bench/pytorch_ppo_update.py --hidden 64
"""

import argparse
import math
import os
import statistics
import sys
import time

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"

import torch  # noqa: E402
import torch.nn as nn  # noqa: E402
from torch.distributions.normal import Normal  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pytorch_td3_update import loaded_blas  # noqa: E402


def layer(n_in, n_out, gain):
    lin = nn.Linear(n_in, n_out)
    nn.init.orthogonal_(lin.weight, gain)
    nn.init.constant_(lin.bias, 0.0)
    return lin


class Agent(nn.Module):
    """CleanRL's continuous-action PPO agent: separate tanh critic and actor, log-std parameter."""

    def __init__(self, obs_dim, act_dim, hidden):
        super().__init__()
        g = math.sqrt(2)
        self.critic = nn.Sequential(layer(obs_dim, hidden, g), nn.Tanh(), layer(hidden, hidden, g),
                                    nn.Tanh(), layer(hidden, 1, 1.0))
        self.actor_mean = nn.Sequential(layer(obs_dim, hidden, g), nn.Tanh(),
                                        layer(hidden, hidden, g), nn.Tanh(),
                                        layer(hidden, act_dim, 0.01))
        self.actor_logstd = nn.Parameter(torch.zeros(1, act_dim))

    def evaluate(self, x, action):
        mean = self.actor_mean(x)
        std = torch.exp(self.actor_logstd.expand_as(mean))
        dist = Normal(mean, std)
        return dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hidden", type=int, choices=(64, 256), default=64)
    parser.add_argument("--variant", choices=("cleanrl", "tuned"), default="cleanrl")
    parser.add_argument("--warmup", type=int, default=40)
    parser.add_argument("--steps", type=int, default=20, help="minibatch steps per sample")
    parser.add_argument("--repeats", type=int, default=25)
    args = parser.parse_args()
    if args.steps < 1 or args.repeats < 1 or args.warmup < 0:
        parser.error("--steps and --repeats must be >= 1, --warmup >= 0")

    torch.set_num_threads(1)
    torch.manual_seed(1)
    obs_dim, act_dim = (11, 3) if args.hidden == 256 else (3, 1)
    batch = 256
    clip_coef, vf_coef, ent_coef, max_grad_norm = 0.2, 0.5, 0.0, 0.5
    agent = Agent(obs_dim, act_dim, args.hidden)
    adam = {"lr": 3e-4, "eps": 1e-5}
    if args.variant == "tuned":
        adam["foreach"] = True
    optimizer = torch.optim.Adam(agent.parameters(), **adam)
    obs = torch.randn(batch, obs_dim)
    with torch.no_grad():
        logp0, _, values0 = agent.evaluate(obs, torch.zeros(batch, act_dim))
        mean0 = agent.actor_mean(obs)
        actions = mean0 + torch.randn(batch, act_dim)
        old_logp, _, _ = agent.evaluate(obs, actions)
    old_values = values0.view(-1)
    advantages = torch.randn(batch)
    returns = old_values + advantages

    def step():
        new_logp, entropy, new_value = agent.evaluate(obs, actions)
        logratio = new_logp - old_logp
        ratio = logratio.exp()
        with torch.no_grad():
            approx_kl = ((ratio - 1) - logratio).mean()  # noqa: F841 (CleanRL computes it)
            clipfrac = ((ratio - 1.0).abs() > clip_coef).float().mean()  # noqa: F841
        adv = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        pg_loss = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1 - clip_coef,
                                                             1 + clip_coef)).mean()
        new_value = new_value.view(-1)
        v_loss_unclipped = (new_value - returns) ** 2
        v_clipped = old_values + torch.clamp(new_value - old_values, -clip_coef, clip_coef)
        v_loss = 0.5 * torch.max(v_loss_unclipped, (v_clipped - returns) ** 2).mean()
        loss = pg_loss - ent_coef * entropy.mean() + v_loss * vf_coef
        if args.variant == "tuned":
            optimizer.zero_grad(set_to_none=True)
        else:
            optimizer.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(agent.parameters(), max_grad_norm)
        optimizer.step()

    for _ in range(args.warmup):
        step()
    samples, cpu = [], []
    for _ in range(args.repeats):
        start, cpu_start = time.perf_counter(), time.process_time()
        for _ in range(args.steps):
            step()
        samples.append((time.perf_counter() - start) / args.steps * 1e6)
        cpu.append((time.process_time() - cpu_start) / args.steps * 1e6)
    print("torch %s, threads %d" % (torch.__version__, torch.get_num_threads()))
    for line in loaded_blas():
        print(line)
    print("pytorch PPOUpdate/hidden:%d variant=%s median_us=%.1f min_us=%.1f max_us=%.1f "
          "cpu_us=%.1f repeats=%d steps=%d" % (
              args.hidden, args.variant, statistics.median(samples), min(samples),
              max(samples), statistics.median(cpu), args.repeats, args.steps))
    return 0


if __name__ == "__main__":
    sys.exit(main())
