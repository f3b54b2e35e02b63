"""Environment steps per second of every way to run Q-learning here, measured in one run.

    python benchmarks/throughput.py [--env frozenlake pendulum] [--steps N] [--repeats K]

For each env, interleaved and repeated (the median is reported: the machine is shared):

- bare: gymnasium's env, ``env.step`` with ``env.action_space.sample()``, resets included;
- blog: a faithful copy of the blog's loop (a defaultdict Q-table keyed by the observation,
  or by the tuple of the blog's bin indices on Pendulum; the argmax built as a list; epsilon
  multiplied each step; a tqdm bar updated every step; its 1,000-step test every 5,000 steps;
  truncation treated as terminal);
- tabq scalar: ``tabq.q_learning`` on the same gymnasium env (test off, no progress bar);
- tabq batched: ``tabq.batched_q_learning`` on tabq's numpy vector env, R runs x E envs.

Pendulum uses the blog's discretization: (cos, sin, velocity) in 10 x 10 x 10 bins and 11
Gaussian-kernel torques. Targets: scalar / bare <= 1.5 on FrozenLake; batched >= 50 x blog on
Pendulum.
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
from tabq.vector_envs import PendulumVectorEnv, TabularVectorEnv
from tabq.wrappers import (
    DiscreteActions,
    DiscretizeBox,
    VectorDiscreteActions,
    VectorDiscretizeBox,
    gaussian_kernel_torques,
)

BATCH_SHAPES = [(1, 1), (1, 16), (4, 64), (1, 256), (10, 256)]
"""The (runs R, envs per run E) at which the batched engine is measured."""
TORQUES = gaussian_kernel_torques(11, sigma=0.5)
PENDULUM_LOW, PENDULUM_HIGH, PENDULUM_BINS = np.array([-1, -1, -8]), np.array([1, 1, 8]), 10


def blog_key_frozenlake(obs):
    return obs


def blog_key_pendulum(obs):
    """The blog's binning: int((x - low) / (high - low) * n) per dimension, no clip."""
    return tuple(
        int((x - low) / (high - low) * PENDULUM_BINS)
        for x, low, high in zip(obs, PENDULUM_LOW, PENDULUM_HIGH, strict=True)
    )


def blog_loop(make_env, key, actions, n_steps: int, seed: int) -> None:
    """The blog's algorithm as published, only its randomness made explicit."""
    env, test_env = make_env(), make_env()
    rng = np.random.default_rng(seed)
    n_actions = len(actions)
    q = defaultdict(lambda: [0.0] * n_actions)

    def argmax(values):
        best = max(values)
        return int(rng.choice([a for a, v in enumerate(values) if v == best]))

    def test(n_test_steps=1_000):
        obs, _ = test_env.reset()
        total, episodes = 0.0, 0
        for _ in range(n_test_steps):
            obs, reward, terminated, truncated, _ = test_env.step(actions[argmax(q[key(obs)])])
            total += reward
            if terminated or truncated:
                episodes += 1
                obs, _ = test_env.reset()
        return total / max(episodes, 1)

    alpha, gamma, decay, floor = 0.1, 0.99, 0.99995, 0.1
    epsilon, rewards, episode_reward, best = 1.0, [], 0.0, -np.inf
    obs, _ = env.reset(seed=seed)
    state = key(obs)
    with open(os.devnull, "w") as sink:
        bar = tqdm(range(n_steps), file=sink)  # drawn every step, just not to the screen
        for step in bar:
            action = int(rng.integers(n_actions)) if rng.random() < epsilon else argmax(q[state])
            next_obs, reward, terminated, truncated, _ = env.step(actions[action])
            next_state = key(next_obs)
            if terminated or truncated:
                q[state][action] += alpha * (reward - q[state][action])
                rewards.append(episode_reward + reward)
                episode_reward = 0.0
                next_obs, _ = env.reset()
                next_state = key(next_obs)
            else:
                target = reward + gamma * max(q[next_state])
                q[state][action] += alpha * (target - q[state][action])
                episode_reward += reward
            state = next_state
            epsilon = max(floor, epsilon * decay)
            bar.set_postfix(mean_reward=np.mean(rewards[-100:]) if rewards else 0.0, refresh=False)
            if (step + 1) % 5_000 == 0:
                best = max(best, test())


def bare_loop(make_env, n_steps: int, seed: int) -> None:
    env = make_env()
    env.reset(seed=seed)
    env.action_space.seed(seed)
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()


def loops(env_name: str, n_steps: int) -> dict:
    """name -> (function of seed, environment steps it takes)."""
    config = tabq.QLearningConfig(n_steps=n_steps, callback_freq=n_steps)
    if env_name == "frozenlake":
        make_raw = make_discrete = lambda: gym.make("FrozenLake-v1")  # noqa: E731
        key, actions = blog_key_frozenlake, list(range(4))

        def make_vector(num_envs):
            return TabularVectorEnv(gym.make("FrozenLake-v1"), num_envs)
    else:
        make_raw = lambda: gym.make("Pendulum-v1")  # noqa: E731
        key, actions = blog_key_pendulum, [np.array([t], np.float32) for t in TORQUES]

        def make_discrete():
            return DiscreteActions(DiscretizeBox(gym.make("Pendulum-v1"), PENDULUM_BINS), TORQUES)

        def make_vector(num_envs):
            return VectorDiscreteActions(
                VectorDiscretizeBox(PendulumVectorEnv(num_envs), PENDULUM_BINS), TORQUES
            )

    result = {
        "bare env.step": (lambda seed: bare_loop(make_raw, n_steps, seed), n_steps),
        "blog": (lambda seed: blog_loop(make_raw, key, actions, n_steps, seed), n_steps),
        "tabq scalar": (
            lambda seed: tabq.q_learning(make_discrete(), config, seed=seed, progress=False),
            n_steps,
        ),
    }
    for n_runs, n_envs in BATCH_SHAPES:
        steps_per_run = max(n_envs, (20 * n_steps // n_runs) // n_envs * n_envs)
        batched_config = tabq.QLearningConfig(n_steps=steps_per_run, callback_freq=steps_per_run)

        def run(seed, n_runs=n_runs, n_envs=n_envs, batched_config=batched_config):
            tabq.batched_q_learning(
                make_vector(n_runs * n_envs),
                batched_config,
                seeds=list(range(seed, seed + n_runs)),
                progress=False,
            )

        result[f"tabq batched R={n_runs} E={n_envs}"] = (run, steps_per_run * n_runs)
    return result


def measure(env_name: str, n_steps: int, n_repeats: int) -> dict[str, float]:
    """Median env steps per second of every loop, interleaved over ``n_repeats`` rounds."""
    measured = loops(env_name, n_steps)
    rates = {name: [] for name in measured}
    for repeat in range(n_repeats):
        for name, (loop, total_steps) in measured.items():
            started = time.perf_counter()
            loop(repeat)
            rates[name].append(total_steps / (time.perf_counter() - started))
    return {name: statistics.median(values) for name, values in rates.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env", nargs="+", default=["frozenlake", "pendulum"], choices=["frozenlake", "pendulum"]
    )
    parser.add_argument(
        "--steps",
        type=int,
        default=50_000,
        help="steps of the single-env loops (the batched ones take 20x)",
    )
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    for env_name in args.env:
        median = measure(env_name, args.steps, args.repeats)
        print(f"\n{env_name}: env steps per second, median of {args.repeats}")
        print(f"{'loop':28} {'steps/s':>12} {'us/step':>9} {'x blog':>8} {'x bare time':>12}")
        for name, rate in median.items():
            print(
                f"{name:28} {rate:12,.0f} {1e6 / rate:9.2f} {rate / median['blog']:8.1f} "
                f"{median['bare env.step'] / rate:12.2f}"
            )


if __name__ == "__main__":
    main()
