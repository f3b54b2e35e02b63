"""Held-out quality of each preset over several training seeds, with training time.

    python benchmarks/preset_quality.py [--presets NAME ...] [--seeds 5] [--episodes 500]

Each seed is trained as ``python -m tabq train`` trains it (``tabq.train_preset``), then the
kept Q-table is measured on fresh episodes of gymnasium's own env (seeds from
``tabq.EVALUATION_SEED``, never used in training): the mean greedy return, and on toy-text
envs also the exact success probability from policy evaluation on the transition table.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import tabq


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=list(tabq.PRESETS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=500)
    args = parser.parse_args()
    for name in args.presets:
        preset = tabq.get_preset(name)
        env = preset.env.make()
        model = tabq.tabular_model(env) if hasattr(env.unwrapped, "P") else None
        if model is not None:
            print(f"{name}: optimum within {model.horizon} steps {tabq.optimal_return(model):.4f}")
        else:
            print(f"{name}:")
        scores, seconds = [], []
        for seed in range(args.seeds):
            started = time.perf_counter()
            result = tabq.train_preset(preset, seed=seed, progress=False)
            seconds.append(time.perf_counter() - started)
            fresh = tabq.greedy_returns(preset.env.make(), result.best_q_table, args.episodes)
            line = (
                f"  seed {seed}: {args.episodes} fresh episodes {fresh.mean():9.3f} "
                f"± {fresh.std():.3f}"
            )
            if model is not None:
                scores.append(tabq.greedy_return(model, result.best_q_table))
                line += f", exact success {scores[-1]:.4f}"
            else:
                scores.append(fresh.mean())
            print(f"{line}, trained in {seconds[-1]:.1f} s", flush=True)
        label = "exact success" if model is not None else "mean return"
        print(
            f"  {label}: min {min(scores):.4f}  mean {np.mean(scores):.4f}  max "
            f"{max(scores):.4f}; training {np.mean(seconds):.1f} s a seed "
            f"(max {max(seconds):.1f} s)"
        )


if __name__ == "__main__":
    main()
