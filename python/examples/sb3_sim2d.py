"""A peer on our world: stable-baselines3 DDPG on ``artpilot/Sim2d-v0``, scored like the runner.

Trains SB3's DDPG on the training layout with every ``[agent]`` setting of configs/paper-2d.toml,
then prints its generalization score on the ``generalization`` family with the runner's protocol
(crates/runner/README.md): the final model (and the best one) on each of the 10 layouts,
``generalization_episodes`` = 5 greedy episodes each with the evaluation jitter (+-30 deg,
+-10 px), episode k reset with seed ``eval.seed + k`` = 1000000 + k; the score is the mean over
the 50 episodes. "Best" is the record (every 10,000 steps: 10 greedy episodes on the training
layout, evaluation jitter, seeds 1000000 + k) with the highest mean, the first on ties, as the
runner picks it.

Settings matched to configs/paper-2d.toml [agent]: actor and critic [64, 64] ReLU (actor tanh
output; critic Q(concat(s, a))), Adam with actor lr 1e-4 and critic lr 1e-3 (SB3 has one learning
rate for both, so ``_update_learning_rate`` is overridden), gamma 0.99, tau 0.001, batch 64, replay
200,000, 1,000 warm-up steps of uniform random actions before the first update, then one update
per step, Gaussian exploration noise sigma 0.1 clipped to [-1, 1]; truncation bootstraps (SB3's
``handle_timeout_termination``). Not matched (not ``[agent]`` settings): SB3 initialises layers
with PyTorch's defaults, the runner's final layers with U(+-3e-3).

Needs ``pip install stable-baselines3`` (it brings torch, a large wheel) and the artpilot package.
About 10 minutes per seed on one core; not part of CI. Run it in the background::

    nohup python python/examples/sb3_sim2d.py --seed 0 --json sb3-seed0.json > sb3-seed0.log 2>&1 &

The last line is ``generalization_reward[SB3-DDPG]: X`` (the runner's name for the same figure).
"""

import argparse
import copy
import json
import os
import sys
import tempfile
import time

import gymnasium as gym
import numpy as np

import artpilot  # noqa: F401  (registers artpilot/Sim2d-v0)

# configs/paper-2d.toml
STEPS = 200_000
EVAL_EVERY = 10_000
EVAL_EPISODES = 10
EVAL_SEED = 1_000_000
GENERALIZATION_EPISODES = 5
GENERALIZATION_LAYOUTS = 10
AGENT = {
    "hidden": [64, 64],
    "actor_lr": 1e-4,
    "critic_lr": 1e-3,
    "gamma": 0.99,
    "tau": 0.001,
    "batch_size": 64,
    "replay_capacity": 200_000,
    "warmup_steps": 1000,
    "noise_sigma": 0.1,
}


def greedy_episode(actor, env, seed, torch):
    """One greedy episode reset with ``seed``: (external return, steps, collided)."""
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    while True:
        with torch.no_grad():
            a = actor(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0)).numpy()[0]
        obs, r, terminated, truncated, info = env.step(a)
        total += r
        steps += 1
        if terminated or truncated:
            return total, steps, bool(info["collision"])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=STEPS)
    ap.add_argument("--json", help="write the result here (atomically)")
    args = ap.parse_args()

    import torch
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.noise import NormalActionNoise

    torch.set_num_threads(1)  # the runner's runs are single-threaded too

    class PaperDDPG(DDPG):
        """SB3 DDPG with separate actor and critic learning rates (paper-2d's 1e-4 / 1e-3)."""

        def _update_learning_rate(self, optimizers):
            for opt, lr in ((self.actor.optimizer, AGENT["actor_lr"]), (self.critic.optimizer, AGENT["critic_lr"])):
                for group in opt.param_groups:
                    group["lr"] = lr

    eval_env = gym.make("artpilot/Sim2d-v0", jitter="evaluation")

    class Records(BaseCallback):
        """Every EVAL_EVERY steps: 10 greedy training-layout episodes; keeps the best actor."""

        def __init__(self):
            super().__init__()
            self.curve, self.best, self.best_actor = [], None, None

        def _record(self):
            actor = self.model.actor
            actor.set_training_mode(False)
            rewards = [greedy_episode(actor, eval_env, EVAL_SEED + k, torch)[0] for k in range(EVAL_EPISODES)]
            actor.set_training_mode(True)
            mean = float(np.mean(rewards))
            self.curve.append((self.num_timesteps, mean))
            if self.best is None or mean > self.best[1]:
                self.best = (self.num_timesteps, mean)
                self.best_actor = copy.deepcopy(actor)
            print(f"step {self.num_timesteps}: avg_episode_reward {mean:.2f}", flush=True)

        # SB3 calls on_step after the env step and before that step's update; the runner records
        # after the update, so the record is taken when the next rollout starts (or after learn).
        pending = False

        def _on_step(self):
            if self.num_timesteps % EVAL_EVERY == 0 or self.num_timesteps == args.steps:
                self.pending = True
            return True

        def _on_rollout_start(self):
            if self.pending:
                self.pending = False
                self._record()

    env = gym.make("artpilot/Sim2d-v0")  # paper-2d's training layout, no start jitter
    model = PaperDDPG(
        "MlpPolicy",
        env,
        learning_rate=AGENT["critic_lr"],  # replaced per optimiser by _update_learning_rate
        buffer_size=AGENT["replay_capacity"],
        learning_starts=AGENT["warmup_steps"],
        batch_size=AGENT["batch_size"],
        tau=AGENT["tau"],
        gamma=AGENT["gamma"],
        train_freq=1,
        gradient_steps=1,
        action_noise=NormalActionNoise(mean=np.zeros(1), sigma=AGENT["noise_sigma"] * np.ones(1)),
        policy_kwargs={"net_arch": {"pi": AGENT["hidden"], "qf": AGENT["hidden"]}},
        seed=args.seed,
        device="cpu",
        verbose=0,
    )
    records = Records()
    t0 = time.time()
    model.learn(total_timesteps=args.steps, callback=records)
    if records.pending:  # the last step's record, after its update
        records.pending = False
        records._record()
    train_seconds = time.time() - t0

    final_actor = model.actor
    final_actor.set_training_mode(False)
    result = {
        "agent": "SB3-DDPG",
        "seed": args.seed,
        "steps": args.steps,
        "settings": AGENT,
        "curve": records.curve,
        "best_record": records.best,
    }
    for name, actor in (("final", final_actor), ("best", records.best_actor)):
        per_layout = []
        for i in range(1, GENERALIZATION_LAYOUTS + 1):
            genv = gym.make("artpilot/Sim2d-v0", layout="generalization", index=i, jitter="evaluation")
            rewards = [greedy_episode(actor, genv, EVAL_SEED + k, torch)[0] for k in range(GENERALIZATION_EPISODES)]
            per_layout.append(float(np.mean(rewards)))
        result[name] = {"per_layout": per_layout, "mean": float(np.mean(per_layout))}
        cells = " ".join(f"{v:.1f}" for v in per_layout)
        print(f"generalization ({name} model), layouts 1..10: {cells}", flush=True)
    result["wall_seconds"] = time.time() - t0
    result["train_seconds"] = train_seconds
    if args.json:
        d = os.path.dirname(os.path.abspath(args.json))
        with tempfile.NamedTemporaryFile("w", dir=d, delete=False, suffix=".tmp") as f:
            json.dump(result, f, indent=1)
        os.replace(f.name, args.json)
    print(f"wall_seconds: {result['wall_seconds']:.0f}")
    print(f"train_avg_episode_reward[SB3-DDPG]: {records.curve[-1][1]:.2f}")
    print(f"generalization_reward_best[SB3-DDPG]: {result['best']['mean']:.2f}")
    print(f"generalization_reward[SB3-DDPG]: {result['final']['mean']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
