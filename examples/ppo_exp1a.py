#!/usr/bin/env python3
"""PPO on exp1a_formation through swarm.VectorEnv, in PyTorch (CPU), mirroring the C++
learner with configs/ppo_fast.pbtxt and normalised observations, the recipe that surrounds
exp1a after 2M agent-steps (docs/results.md, "Short runs"): one policy shared by all agents,
4 worlds (2 actors x 2), 2 x 64 tanh networks, a state-independent log std from -0.5, a
2 560-sample buffer, 4 epochs of 256-sample minibatches, gamma 0.99, lambda 0.96, clip 0.3,
entropy 0.007, lr 7e-4, all three decayed linearly as learner/ppo_trainer.cpp does, and the
time-limit bootstrap of learner/gae.h. Then it flies the deterministic policy on eval seeds
1-5 and prints the mean surround fraction, swarm_eval's metric.

  PYTHONPATH=build/python /usr/bin/python3 examples/ppo_exp1a.py [--steps 2000000] [--out DIR]
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import time

import numpy as np
import torch
from torch import nn

import swarm

ROOT = pathlib.Path(__file__).resolve().parents[1]


def parse():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "exp1a_formation.pbtxt"))
    p.add_argument("--steps", type=int, default=2_000_000, help="agent-steps to train for")
    p.add_argument("--num-envs", type=int, default=4)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--eval-seeds", default="1-5", help='"A-B" or "1,4,7"')
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--out", default=str(ROOT / "runs" / "ppo_exp1a"),
                   help="policy.pt, curve.csv, curve.png go here (default runs/ppo_exp1a)")
    return p.parse_args()


# configs/ppo_fast.pbtxt and the TrainConfig defaults it leaves (idl/train_config.proto).
BUFFER, MINIBATCH, EPOCHS = 2560, 256, 4
LR, GAMMA, LAMBDA, CLIP, ENTROPY = 7e-4, 0.99, 0.96, 0.3, 0.007
VALUE_COEF, MAX_GRAD_NORM, INIT_LOG_STD, BOUND_COEF, BOUND = 0.5, 0.5, -0.5, 0.01, 1.1


def mlp(inputs, outputs, output_gain):
    """2 x 64 tanh, orthogonal weights (gain sqrt 2, output `output_gain`), zero biases."""
    layers, width = [], inputs
    for _ in range(2):
        layers += [nn.Linear(width, 64), nn.Tanh()]
        width = 64
    layers.append(nn.Linear(width, outputs))
    for layer in layers:
        if isinstance(layer, nn.Linear):
            gain = output_gain if layer is layers[-1] else np.sqrt(2)
            nn.init.orthogonal_(layer.weight, gain)
            nn.init.zeros_(layer.bias)
    return nn.Sequential(*layers)


class Agent(nn.Module):
    def __init__(self, obs_size):
        super().__init__()
        self.actor = mlp(obs_size, 3, 0.01)
        self.critic = mlp(obs_size, 1, 1.0)
        self.log_std = nn.Parameter(torch.full((3,), INIT_LOG_STD))
        # The running observation statistics (common/running_stats.h), saved with the weights.
        self.register_buffer("obs_count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("obs_mean", torch.zeros(obs_size, dtype=torch.float64))
        self.register_buffer("obs_m2", torch.zeros(obs_size, dtype=torch.float64))

    def add_observations(self, x):
        """Chan's merge of a batch into the running mean and variance."""
        x = torch.as_tensor(x, dtype=torch.float64)
        n, mean = x.shape[0], x.mean(0)
        m2 = ((x - mean) ** 2).sum(0)
        total = self.obs_count + n
        delta = mean - self.obs_mean
        self.obs_mean += delta * n / total
        self.obs_m2 += m2 + delta**2 * self.obs_count * n / total
        self.obs_count.fill_(total)

    def normalize(self, obs):
        var = self.obs_m2 / self.obs_count if self.obs_count > 1 else torch.ones_like(self.obs_m2)
        inv_std = (1.0 / torch.sqrt(var + 1e-8)).float()
        return ((torch.as_tensor(obs) - self.obs_mean.float()) * inv_std).clamp(-10, 10)

    def distribution(self, x):
        return torch.distributions.Normal(self.actor(x), self.log_std.exp())


def collect(env, agent, rollout_steps, obs, running):
    """One rollout of `rollout_steps` batch steps with the current policy and normaliser:
    raw observations (the last row the bootstrap's), actions, log-probabilities, rewards,
    per-agent dones, the final observations where an episode ended, and the ended episodes'
    returns (mean over their agents; `running` sums each agent's episode so far)."""
    t_, n, o = rollout_steps, env.num_agents, env.observation_size
    r = {"obs": np.empty((t_ + 1, n, o), np.float32), "actions": np.empty((t_, n, 3), np.float32),
         "logp": np.empty((t_, n), np.float32), "rewards": np.empty((t_, n), np.float32),
         "dones": np.zeros((t_, n), np.bool_), "final_obs": np.zeros((t_, n, o), np.float32),
         "returns": []}
    for t in range(t_):
        r["obs"][t] = obs  # copy: the view is overwritten by the next step
        with torch.no_grad():
            dist = agent.distribution(agent.normalize(obs))
            a = dist.sample()
            r["logp"][t] = dist.log_prob(a).sum(-1).numpy()
        r["actions"][t] = a.numpy()
        obs, rewards, _, truncated, info = env.step(r["actions"][t])
        r["rewards"][t] = rewards
        running += rewards
        if truncated.any():
            done_rows = np.repeat(truncated, env.agents_per_world)
            r["dones"][t] = done_rows
            r["final_obs"][t][done_rows] = env.final_observations[done_rows]
            per_world = running.reshape(env.num_envs, env.agents_per_world)
            r["returns"] += list(per_world[truncated].mean(1))
            running[done_rows] = 0
    r["obs"][t_] = obs
    return r, obs


def advantages(agent, r):
    """GAE over each agent's rows, bootstrapping an episode cut by its time limit from the
    value of its last observation (learner/gae.h GaeTruncated)."""
    with torch.no_grad():
        values = agent.critic(agent.normalize(r["obs"])).squeeze(-1).numpy()
        final = agent.critic(agent.normalize(r["final_obs"])).squeeze(-1).numpy()
    steps = r["rewards"].shape[0]
    adv = np.zeros_like(r["rewards"])
    following = np.zeros(r["rewards"].shape[1], np.float32)
    for t in reversed(range(steps)):
        done = r["dones"][t]
        bootstrap = np.where(done, final[t], values[t + 1])
        delta = r["rewards"][t] + GAMMA * bootstrap - values[t]
        following = delta + GAMMA * LAMBDA * (~done) * following
        adv[t] = following
    return adv, adv + values[:-1], values[:-1]


def update(agent, optimizer, r, progress):
    """4 epochs of PPO's clipped surrogate over the buffer; lr, entropy and clip decay
    linearly with the run's progress to 0, 1e-5 and 0.1 (learner/trainer.cpp Scheduled)."""
    agent.add_observations(r["obs"][:-1].reshape(-1, r["obs"].shape[-1]))
    adv, returns, _ = advantages(agent, r)
    x = agent.normalize(r["obs"][:-1].reshape(-1, r["obs"].shape[-1]))
    a = torch.as_tensor(r["actions"].reshape(-1, 3))
    logp_old = torch.as_tensor(r["logp"].reshape(-1))
    adv = torch.as_tensor(adv.reshape(-1))
    adv = (adv - adv.mean()) / (adv.std(unbiased=False) + 1e-8)
    returns = torch.as_tensor(returns.reshape(-1))
    left = max(0.0, 1.0 - progress)
    lr, beta, clip = LR * left, 1e-5 + (ENTROPY - 1e-5) * left, 0.1 + (CLIP - 0.1) * left
    for group in optimizer.param_groups:
        group["lr"] = lr
    n = x.shape[0]
    for _ in range(EPOCHS):
        order = torch.randperm(n)
        for start in range(0, n - MINIBATCH + 1, MINIBATCH):
            i = order[start : start + MINIBATCH]
            mean = agent.actor(x[i])
            dist = torch.distributions.Normal(mean, agent.log_std.exp())
            ratio = torch.exp(dist.log_prob(a[i]).sum(-1) - logp_old[i])
            surrogate = torch.min(ratio * adv[i], ratio.clamp(1 - clip, 1 + clip) * adv[i])
            value_loss = 0.5 * ((agent.critic(x[i]).squeeze(-1) - returns[i]) ** 2).mean()
            # The penalty on action means beyond +-1.1 (learner/ppo.h MeanBoundLoss).
            bound = BOUND_COEF * ((mean.abs() - BOUND).clamp(min=0) ** 2).sum(-1).mean()
            entropy = dist.entropy().sum(-1).mean()
            loss = -surrogate.mean() - beta * entropy + VALUE_COEF * value_loss + bound
            optimizer.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(agent.parameters(), MAX_GRAD_NORM)
            optimizer.step()


def train(o, agent):
    env = swarm.VectorEnv(o.scenario, o.num_envs, o.seed, training=True)
    optimizer = torch.optim.Adam(agent.parameters(), lr=LR, eps=1e-8)
    rollout_steps = -(-BUFFER // env.num_agents)  # 28 steps of 92 agents: 2 576 samples
    obs, _ = env.reset()
    running = np.zeros(env.num_agents, np.float64)
    steps, start, last_print, returns, curve = 0, time.time(), 0.0, [], []
    while steps < o.steps:
        r, obs = collect(env, agent, rollout_steps, obs, running)
        steps += r["rewards"].size
        update(agent, optimizer, r, min(1.0, steps / o.steps))
        returns += r["returns"]
        mean_reward = float(r["rewards"].mean())
        elapsed = time.time() - start
        curve.append((steps, elapsed, mean_reward))
        if elapsed - last_print >= 10 or steps >= o.steps:
            last_print = elapsed
            rate = steps / elapsed
            recent = f"{np.mean(returns[-8:]):7.1f}" if returns else "      -"
            print(f"steps {steps:>9,}  {rate:7,.0f} samples/s  reward/step {mean_reward:6.3f}  "
                  f"episode return {recent} ({len(returns)} episodes)  "
                  f"ETA {max(0, o.steps - steps) / rate:4.0f} s", flush=True)
    return time.time() - start, curve


def seeds_of(text):
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def evaluate(o, agent):
    """One episode per seed with the mean action, as swarm_eval flies a policy."""
    surround = []
    for seed in seeds_of(o.eval_seeds):
        env = swarm.VectorEnv(o.scenario, 1, seed)
        obs, _ = env.reset()
        while True:
            with torch.no_grad():
                actions = agent.actor(agent.normalize(obs)).numpy()
            obs, _, _, truncated, info = env.step(actions)
            if truncated[0]:
                surround.append(info["episodes"][0].surround_fraction)
                break
    return surround


def save(o, agent, curve):
    out = pathlib.Path(o.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.save(agent.state_dict(), out / "policy.pt")
    np.savetxt(out / "curve.csv", np.array(curve), delimiter=",",
               header="agent_steps,wall_seconds,mean_reward_per_step", comments="")
    if shutil.which("gnuplot") and len(curve) > 1:
        script = (f"set terminal pngcairo size 800,500; set output '{out / 'curve.png'}';"
                  "set datafile separator ','; set xlabel 'agent-steps'; set ylabel "
                  "'mean reward per agent-step'; set key off;"
                  f"plot '{out / 'curve.csv'}' every ::1 using 1:3 with lines")
        subprocess.run(["gnuplot", "-e", script], check=False, capture_output=True)
    return out


def main():
    o = parse()
    torch.set_num_threads(o.threads)
    torch.manual_seed(o.seed)
    np.random.seed(o.seed)
    agent = Agent(swarm.VectorEnv(o.scenario, 1, o.seed).observation_size)
    print(f"PPO on {o.scenario}: {o.steps:,} agent-steps, {o.num_envs} worlds, "
          f"{o.threads} torch thread(s)", flush=True)
    wall, curve = train(o, agent)
    out = save(o, agent, curve)
    surround = evaluate(o, agent)
    print(f"trained in {wall:.1f} s ({o.steps / wall:,.0f} agent-steps/s); policy in "
          f"{out / 'policy.pt'}")
    print(f"eval seeds {o.eval_seeds}: surround fraction "
          + " ".join(f"{s:.2f}" for s in surround))
    print(f"eval seeds {o.eval_seeds}: mean surround fraction {np.mean(surround):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
