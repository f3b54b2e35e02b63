"""Environment steps per second of every way to run Q-learning here, measured in one run.

    python benchmarks/throughput.py [--env frozenlake pendulum] [--steps N] [--repeats K]

For each env, interleaved and repeated (the median is reported: the machine is shared):

- bare: gymnasium's env, ``env.step`` with ``env.action_space.sample()``, resets included;
- blog: a faithful copy of the blog's loop (a defaultdict Q-table keyed by the observation,
  or by the tuple of the blog's bin indices on Pendulum; the argmax built as a list; epsilon
  multiplied each step; a tqdm bar updated every step; its 1,000-step test every 5,000 steps;
  truncation treated as terminal);
- tabq scalar: ``tabq.q_learning`` on the same gymnasium env (test off, no progress bar);
- tabq compiled R=1: ``tabq.train_runs``, one run (one core), 200x the steps (at
  20x, 1M steps took 50 ms on FrozenLake and its fixed costs showed);
- tabq compiled R=2: two runs at once (two cores, two threads of one process), 200x the steps
  each;
- tabq compiled R=1 and R=2, tested: the same, with a periodic test every 10,000 steps
  that takes no time (a callback returning zeros): what the engine spends around its tests;
- tabq compiled, 2 processes: the same two runs, one in each of two worker processes (one
  process per core), started warm, so that the row compares the two ways to use the cores;
- arithmetic R=1 and R=2: a compiled loop of integer arithmetic that reads and writes no
  memory, about as long as a compiled run of FrozenLake8x8, on one thread and on two: what
  two cores of this machine give code that shares nothing (not a row of the table).

Two cores against one is measured round by round: a round's rate on two cores over the same
round's rate on one (the machine is shared, and a ratio of two medians taken at different
moments mixes two moments' noise); so is threads against processes.

FrozenLake is the 8x8 lake. The blog's loop and the scalar one on Pendulum use the blog's
discretization, (cos, sin, velocity) in 10 x 10 x 10 bins and 11 torques; the compiled engine
runs the `pendulum` preset's angle features in the targets' 51 x 41 bins with 9 kernel torques.
Targets: 30M steps/s on FrozenLake8x8 and 10M on Pendulum on one core; two runs >= 1.8x one.

Each env's medians and ratios are saved, with the date, in benchmarks/results/throughput.json
(an env not measured keeps its saved figures), which ``results_table.py`` reads to write
benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import multiprocessing
import os
import statistics
import threading
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import tabq
from tabq.compiling import cached_njit
from tabq.wrappers import DiscreteActions, DiscretizeBox, gaussian_kernel_torques

RUNS = (1, 2)
"""The numbers of runs (cores) at which the compiled engine is measured."""
COMPILED_FACTOR = 200
"""How many times the Python loops' steps a compiled run takes."""
TEST_EVERY = 10_000
"""Steps between two periodic tests in the "tested" rows (the frozenlake8x8 preset's)."""
ARITHMETIC_FACTOR = 8
"""Iterations of the arithmetic loop per step of a compiled run (about as long as one run of
FrozenLake8x8)."""
PAIRED = {  # a ratio measured round by round -> (its numerator's loop, its denominator's)
    "threads": ("tabq compiled R=2", "tabq compiled R=1"),
    "threads, tested": ("tabq compiled R=2, tested", "tabq compiled R=1, tested"),
    "processes": ("tabq compiled, 2 processes", "tabq compiled R=1"),
    "arithmetic": ("arithmetic R=2", "arithmetic R=1"),
    "threads / processes": ("tabq compiled R=2", "tabq compiled, 2 processes"),
}
SAVED = Path(__file__).resolve().parent / "results" / "throughput.json"
"""Where each env's figures are saved: its label -> date, steps, rounds, medians, ratios."""
LABELS = {"frozenlake": "frozenlake8x8", "pendulum": "pendulum"}
"""The name each env is saved and tabulated under."""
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


@cached_njit(nogil=True)
def arithmetic(n_iterations: int, seed: int) -> int:
    """Six independent xorshift64 streams stepped ``n_iterations`` times: compiled work that
    touches no memory, so that two threads running it share nothing but the cores."""
    a, b, c = np.uint64(6 * seed + 1), np.uint64(6 * seed + 2), np.uint64(6 * seed + 3)
    d, e, f = np.uint64(6 * seed + 4), np.uint64(6 * seed + 5), np.uint64(6 * seed + 6)
    for _ in range(n_iterations):
        a, b, c = xorshift(a), xorshift(b), xorshift(c)
        d, e, f = xorshift(d), xorshift(e), xorshift(f)
    return a ^ b ^ c ^ d ^ e ^ f


@cached_njit(inline="always")
def xorshift(x):
    """Marsaglia's xorshift64 step (13, 7, 17)."""
    x ^= x << np.uint64(13)
    x ^= x >> np.uint64(7)
    return x ^ (x << np.uint64(17))


def on_two_threads(function, *args) -> None:
    """``function(*args)`` in this thread and, at once, in another (``function`` releases the
    GIL)."""
    other = threading.Thread(target=function, args=args)
    other.start()
    function(*args)
    other.join()


def compiled_env_of(env_name: str) -> tabq.EnvConfig:
    """The env the compiled engine runs: the 8x8 lake, or Pendulum in the targets' bins."""
    if env_name == "frozenlake":
        return tabq.EnvConfig("FrozenLake8x8-v1")
    return tabq.EnvConfig(
        "Pendulum-v1",
        angle_features=True,
        bins=(51, 41),
        actions=tuple(gaussian_kernel_torques(9, sigma=0.5).tolist()),
    )


def loops(env_name: str, n_steps: int, pool: ProcessPoolExecutor) -> dict:
    """name -> (function of seed, environment steps it takes); ``pool`` holds the worker
    processes."""
    config = tabq.QLearningConfig(n_steps=n_steps, callback_freq=n_steps)
    if env_name == "frozenlake":
        make_raw = make_discrete = lambda: gym.make("FrozenLake8x8-v1")  # noqa: E731
        key, actions = blog_key_frozenlake, list(range(4))
    else:
        make_raw = lambda: gym.make("Pendulum-v1")  # noqa: E731
        key, actions = blog_key_pendulum, [np.array([t], np.float32) for t in TORQUES]

        def make_discrete():
            return DiscreteActions(DiscretizeBox(gym.make("Pendulum-v1"), PENDULUM_BINS), TORQUES)

    compiled_env = compiled_env_of(env_name)
    result = {
        "bare env.step": (lambda seed: bare_loop(make_raw, n_steps, seed), n_steps),
        "blog": (lambda seed: blog_loop(make_raw, key, actions, n_steps, seed), n_steps),
        "tabq scalar": (
            lambda seed: tabq.q_learning(make_discrete(), config, seed=seed, progress=False),
            n_steps,
        ),
    }
    # callback_freq left at its default, 5,000, as a user's config has it: with no callback
    # the runs must not meet every 5,000 steps (they did, and two runs made no more steps
    # than one)
    compiled_config = tabq.QLearningConfig(
        n_steps=COMPILED_FACTOR * n_steps,
        epsilon=tabq.ExponentialDecay(1.0, 0.9999995, 0.05),
    )
    tabq.train_runs(compiled_env, config, seeds=[0], progress=False)  # compile, or load
    # each as R=1 and R=2, and again meeting for a test every 10,000 steps (a test that takes
    # no time): what the engine spends around the periodic tests
    tested_config = dataclasses.replace(compiled_config, callback_freq=TEST_EVERY)
    for suffix, run_config, callback in [
        ("", compiled_config, None),
        (", tested", tested_config, no_test),
    ]:
        for n_runs in RUNS:

            def run(seed, n_runs=n_runs, run_config=run_config, callback=callback):
                seeds = list(range(seed, seed + n_runs))
                tabq.train_runs(
                    compiled_env, run_config, seeds=seeds, callback=callback, progress=False
                )

            result[f"tabq compiled R={n_runs}{suffix}"] = (run, run_config.n_steps * n_runs)

    def in_processes(seed):
        runs = [
            pool.submit(train_compiled, compiled_env, compiled_config, seed + k)
            for k in range(max(RUNS))
        ]
        for finished in runs:
            finished.result()  # (waits; raises a worker's error)

    result[f"tabq compiled, {max(RUNS)} processes"] = (
        in_processes,
        compiled_config.n_steps * max(RUNS),
    )
    n_iterations = ARITHMETIC_FACTOR * compiled_config.n_steps
    arithmetic(1, 0)  # compile, or load
    result["arithmetic R=1"] = (lambda seed: arithmetic(n_iterations, seed), n_iterations)
    result["arithmetic R=2"] = (
        lambda seed: on_two_threads(arithmetic, n_iterations, seed),
        2 * n_iterations,
    )
    return result


def no_test(q_tables: np.ndarray) -> np.ndarray:
    """A periodic test that takes no time: a score of 0 for every run."""
    return np.zeros(len(q_tables))


def train_compiled(env_config, config, seed: int) -> None:
    """One compiled run, as a worker process runs it."""
    tabq.train_runs(env_config, config, seeds=[seed], progress=False)


def measure(env_name: str, n_steps: int, n_repeats: int) -> dict[str, list[float]]:
    """Env steps per second of every loop (the arithmetic loop's iterations per second) in
    each of ``n_repeats`` rounds, every loop once a round."""
    with ProcessPoolExecutor(
        max(RUNS),
        mp_context=multiprocessing.get_context("spawn"),
        initializer=train_compiled,  # each worker compiles (or loads) before any clock starts
        initargs=(compiled_env_of(env_name), tabq.QLearningConfig(n_steps=1_000), 0),
    ) as pool:
        for started in [pool.submit(time.sleep, 0) for _ in range(max(RUNS))]:
            started.result()  # (two tasks at once: both workers start, and warm up)
        measured = loops(env_name, n_steps, pool)
        rates = {name: [] for name in measured}
        for repeat in range(n_repeats):
            for name, (loop, total_steps) in measured.items():
                started = time.perf_counter()
                loop(repeat)
                rates[name].append(total_steps / (time.perf_counter() - started))
    return rates


def medians(rates: dict[str, list[float]]) -> dict[str, float]:
    """Each loop's median rate over the rounds, the arithmetic loop's left out."""
    return {
        name: statistics.median(values)
        for name, values in rates.items()
        if not name.startswith("arithmetic")
    }


def paired_ratios(rates: dict[str, list[float]]) -> dict[str, list[float]]:
    """Each ratio of :data:`PAIRED`, round by round: a round's rate of one loop over the same
    round's rate of the other (two cores over one, or threads over processes)."""
    return {
        name: [above / below for above, below in zip(rates[top], rates[bottom], strict=True)]
        for name, (top, bottom) in PAIRED.items()
    }


def ratio_spread(ratios: list[float]) -> str:
    return f"{statistics.median(ratios):.2f} ({min(ratios):.2f} to {max(ratios):.2f})"


def save(env_name: str, rates: dict[str, list[float]], n_steps: int, n_repeats: int) -> None:
    """Keep ``env_name``'s medians and round-by-round ratios (median, min, max) in
    :data:`SAVED`, dated, beside the other env's saved figures."""
    saved = json.loads(SAVED.read_text()) if SAVED.exists() else {}
    saved[LABELS[env_name]] = {
        "measured": datetime.datetime.now(datetime.timezone.utc).date().isoformat(),
        "command": "python benchmarks/throughput.py",
        "steps": n_steps,
        "repeats": n_repeats,
        "medians": medians(rates),
        "ratios": {
            name: {"median": statistics.median(ratios), "min": min(ratios), "max": max(ratios)}
            for name, ratios in paired_ratios(rates).items()
        },
    }
    SAVED.write_text(json.dumps(saved, indent=1, ensure_ascii=False) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--env", nargs="+", default=["frozenlake", "pendulum"], choices=["frozenlake", "pendulum"]
    )
    parser.add_argument(
        "--steps",
        type=int,
        default=50_000,
        help=f"steps of the Python loops (the compiled ones take {COMPILED_FACTOR}x a run)",
    )
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    for env_name in args.env:
        rates = measure(env_name, args.steps, args.repeats)
        median = medians(rates)
        print(f"\n{env_name}: env steps per second, median of {args.repeats}")
        print(f"{'loop':28} {'steps/s':>12} {'us/step':>9} {'x blog':>8} {'x bare time':>12}")
        for name, rate in median.items():
            print(
                f"{name:28} {rate:12,.0f} {1e6 / rate:9.2f} {rate / median['blog']:8.1f} "
                f"{median['bare env.step'] / rate:12.2f}"
            )
        print("round by round, two cores over one, threads over processes: median (min to max)")
        for name, ratios in paired_ratios(rates).items():
            print(f"{name:28} {ratio_spread(ratios)}")
        save(env_name, rates, args.steps, args.repeats)
    print(f"saved in {SAVED}")


if __name__ == "__main__":
    main()
