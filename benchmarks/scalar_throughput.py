"""Microseconds per environment step on FrozenLake-v1, as ratios measured in one run.

    python benchmarks/scalar_throughput.py [--steps N] [--repeats K]

Three loops over the same env, interleaved and repeated (the median is reported, since
the machine is shared and noisy):

- bare: ``env.step`` with ``env.action_space.sample()`` actions, resetting at episode ends;
- tabq: ``tabq.q_learning`` with the test callback off and no progress bar;
- blog: a faithful copy of the blog's loop: a defaultdict Q-table, the argmax built as a
  list, epsilon multiplied each step, a tqdm bar updated every step with the running mean
  return, and its test (1,000 greedy steps) every 5,000 steps.

The target is tabq / bare <= 1.5.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections import defaultdict

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import tabq


def bare_loop(n_steps: int, seed: int) -> None:
    env = gym.make("FrozenLake-v1")
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()


def tabq_loop(n_steps: int, seed: int) -> None:
    config = tabq.QLearningConfig(n_steps=n_steps)
    tabq.q_learning(gym.make("FrozenLake-v1"), config, seed=seed, progress=False)


def blog_loop(n_steps: int, seed: int, alpha=0.1, gamma=0.99, decay=0.99995, floor=0.1) -> None:
    """The blog's algorithm as published, only its randomness made explicit."""
    env, test_env = gym.make("FrozenLake-v1"), gym.make("FrozenLake-v1")
    rng = np.random.default_rng(seed)
    n_actions = env.action_space.n
    q = defaultdict(lambda: [0.0] * n_actions)

    def argmax(values):
        best = max(values)
        return int(rng.choice([a for a, v in enumerate(values) if v == best]))

    def test(n_test_steps=1_000):
        obs, _ = test_env.reset()
        total, episodes = 0.0, 0
        for _ in range(n_test_steps):
            obs, reward, terminated, truncated, _ = test_env.step(argmax(q[obs]))
            total += reward
            if terminated or truncated:
                episodes += 1
                obs, _ = test_env.reset()
        return total / max(episodes, 1)

    epsilon, rewards, episode_reward, best = 1.0, [], 0.0, -np.inf
    obs, _ = env.reset(seed=seed)
    bar = tqdm(range(n_steps), file=open(os.devnull, "w"))  # drawn, but not to the screen
    for step in bar:
        action = int(rng.integers(n_actions)) if rng.random() < epsilon else argmax(q[obs])
        next_obs, reward, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            q[obs][action] += alpha * (reward - q[obs][action])
            rewards.append(episode_reward + reward)
            episode_reward = 0.0
            next_obs, _ = env.reset()
        else:
            target = reward + gamma * max(q[next_obs])
            q[obs][action] += alpha * (target - q[obs][action])
            episode_reward += reward
        obs = next_obs
        epsilon = max(floor, epsilon * decay)
        bar.set_postfix(mean_reward=np.mean(rewards[-100:]) if rewards else 0.0, refresh=False)
        if (step + 1) % 5_000 == 0:
            best = max(best, test())


def microseconds_per_step(loop, n_steps: int, seed: int) -> float:
    started = time.perf_counter()
    loop(n_steps, seed)
    return (time.perf_counter() - started) / n_steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    loops = {"bare env.step": bare_loop, "tabq scalar": tabq_loop, "blog": blog_loop}
    timings = {name: [] for name in loops}
    for repeat in range(args.repeats):
        for name, loop in loops.items():
            timings[name].append(microseconds_per_step(loop, args.steps, seed=repeat))
    medians = {name: statistics.median(values) for name, values in timings.items()}
    bare = medians["bare env.step"]
    print(f"FrozenLake-v1, {args.steps:,} steps, median of {args.repeats}")
    for name, median in medians.items():
        print(f"{name:14} {median:7.2f} us/step   {median / bare:5.2f} x bare")
    print(f"tabq scalar / bare = {medians['tabq scalar'] / bare:.2f} (target <= 1.5)")


if __name__ == "__main__":
    main()
