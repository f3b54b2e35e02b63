"""Seconds of training until the greedy policy first reaches a quality threshold.

    python benchmarks/time_to_quality.py

- FrozenLake8x8-v1 (preset ``frozenlake8x8``): exact success probability >= 0.85 (policy
  evaluation on the transition table, checked every 10,000 steps), on the scalar engine
  and on the compiled engine;
- Pendulum-v1 (preset ``pendulum``): mean greedy return >= -200 over 100 fresh episodes,
  checked every 1,000,000 steps, on the compiled engine. (The scalar engine would need
  tens of minutes for the preset's budget.)

Then the whole budget: 10 runs of the ``frozenlake8x8`` preset (1M steps each) as one
compiled call, its wall time and the exact success of the 10 kept tables.

The clock stops at the first check that passes; the time spent inside the checks themselves
is subtracted. Each line is one seed; the runs are sequential, one engine at a time.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import tabq


class TimedCheck:
    """Wraps a test: records (training seconds so far, score) at every call."""

    def __init__(self, test):
        self.test, self.history = test, []
        self.started, self.test_seconds = time.perf_counter(), 0.0

    def __call__(self, q_tables):
        before = time.perf_counter()
        training_seconds = before - self.started - self.test_seconds
        score = self.test(q_tables)
        self.test_seconds += time.perf_counter() - before
        self.history.append((training_seconds, np.min(score)))
        return score

    def seconds_to(self, threshold: float) -> float:
        return next((seconds for seconds, score in self.history if score >= threshold), np.inf)


def frozenlake(seed: int, engine: str) -> float:
    preset = tabq.get_preset("frozenlake8x8")
    check = TimedCheck(tabq.ExactTest(preset.env.make()))
    if engine == "scalar":
        tabq.q_learning(
            preset.env.make(), preset.learning, seed=seed, callback=check, progress=False
        )
    else:
        tabq.train_runs(preset.env, preset.learning, seeds=[seed], callback=check, progress=False)
    return check.seconds_to(0.85)


def pendulum(seed: int) -> float:
    preset = tabq.get_preset("pendulum")
    learning = dataclasses.replace(preset.learning, callback_freq=1_000_000)
    check = TimedCheck(tabq.EpisodeTest(preset.env, n_episodes=100, seeds=[tabq.TEST_SEED]))
    tabq.train_runs(preset.env, learning, seeds=[seed], callback=check, progress=False)
    return check.seconds_to(-200.0)


def ten_frozenlake8x8_runs() -> None:
    preset = tabq.get_preset("frozenlake8x8")
    started = time.perf_counter()
    result = tabq.train_preset_runs(preset, seeds=list(range(10)), progress=False)
    seconds = time.perf_counter() - started
    success = tabq.exact_greedy_return(tabq.tabular_model(preset.env.make()), result.best_q_tables)
    print(
        f"10 runs of frozenlake8x8 (1M steps each) in one compiled call: {seconds:.1f} s; "
        f"exact success {success.min():.4f} to {success.max():.4f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    measured = {
        "FrozenLake8x8 exact success >= 0.85, scalar": lambda s: frozenlake(s, "scalar"),
        "FrozenLake8x8 exact success >= 0.85, compiled": lambda s: frozenlake(s, "compiled"),
        "Pendulum mean return >= -200, compiled": pendulum,
    }
    for label, run in measured.items():
        seconds = [run(seed) for seed in range(args.seeds)]
        print(
            f"{label:48} "
            + "  ".join(f"{s:6.2f} s" for s in seconds)
            + f"   median {np.median(seconds):.2f} s",
            flush=True,
        )
    ten_frozenlake8x8_runs()


if __name__ == "__main__":
    main()
