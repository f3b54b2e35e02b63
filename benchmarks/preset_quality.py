"""Exact success of each FrozenLake preset over several training seeds, with training time.

    python benchmarks/preset_quality.py [--presets frozenlake frozenlake8x8] [--seeds 5]

For each seed: ``tabq.train_preset`` as ``python -m tabq train`` runs it, then the kept
Q-table's greedy policy is evaluated exactly on the env's transition table within its time
limit (its success probability), and on 1,000 held-out episodes.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import tabq


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["frozenlake", "frozenlake8x8"])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    for name in args.presets:
        preset = tabq.get_preset(name)
        model = tabq.tabular_model(preset.env.make())
        print(f"{name}: optimum within {model.horizon} steps {tabq.optimal_return(model):.4f}")
        exact, seconds = [], []
        for seed in range(args.seeds):
            started = time.perf_counter()
            result = tabq.train_preset(preset, seed=seed, progress=False)
            seconds.append(time.perf_counter() - started)
            exact.append(tabq.greedy_return(model, result.best_q_table))
            fresh = tabq.greedy_returns(preset.env.make(), result.best_q_table, 1_000)
            print(
                f"  seed {seed}: exact success {exact[-1]:.4f}, 1,000 fresh episodes "
                f"{fresh.mean():.3f}, trained in {seconds[-1]:.1f} s"
            )
        print(
            f"  min {min(exact):.4f}  mean {np.mean(exact):.4f}  "
            f"training time {np.mean(seconds):.1f} s a seed"
        )


if __name__ == "__main__":
    main()
