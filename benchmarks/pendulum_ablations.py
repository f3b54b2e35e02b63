"""Notebook 05's Pendulum ablations at the ``pendulum`` preset's full budget, 20 seeds each.

    python benchmarks/pendulum_ablations.py [--seeds 20] [--episodes 500]

Notebook 05 trains its Pendulum ablations for 1,024,000 steps a seed (its resolution ablation
also for 8 times that), so that the whole series runs in minutes under nbmake (at 80M steps its
twelve configurations of 20 seeds would take about 13 minutes on two cores). Here the same
configurations (notebook 05's base: angle features in 21 x 21 bins, 9 kernel torques; one
change at a time) train with the ``pendulum`` preset's learning instead: 80M steps, alpha
falling linearly from 0.2 to 0.01, epsilon's slow decay. Each final table is scored on fresh
episodes (``tabq.held_out_returns``: episode j is gymnasium's env seeded ``tabq.EVALUATION_SEED
+ j``, never used in training): the mean over seeds and its 95% percentile-bootstrap interval
(``tabq.bootstrap_ci``), as a markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

import tabq


def configurations() -> dict[str, tuple[tabq.Preset, dict]]:
    """Label -> (preset, ``train_runs`` changes): notebook 05's Pendulum configurations, each
    with the ``pendulum`` preset's learning (its budget and schedules)."""
    full = tabq.get_preset("pendulum")
    base_env = dataclasses.replace(
        full.env,
        bins=(21, 21),
        actions=tuple(tabq.gaussian_kernel_torques(9, sigma=0.5).round(6).tolist()),
    )

    def with_env(env_config):
        return dataclasses.replace(full, env=env_config)  # its test: none, the final table kept

    def torques(n_torques, sigma):
        kernel = tuple(tabq.gaussian_kernel_torques(n_torques, sigma=sigma))
        return with_env(dataclasses.replace(base_env, actions=kernel)), {}

    base = with_env(base_env)
    cos_sin = dataclasses.replace(base_env, angle_features=False, bins=(10, 10, 10))
    return {
        "base: angle/velocity 21x21, 9 torques": (base, {}),
        "truncation as terminal": (base, {"truncation_is_terminal": True}),
        "cos/sin/velocity 10x10x10": (with_env(cos_sin), {}),
        **{
            f"angle/velocity {bins[0]}x{bins[1]}": (
                with_env(dataclasses.replace(base_env, bins=bins)),
                {},
            )
            for bins in [(11, 11), (51, 41), (101, 81)]
        },
        **{f"{n} torques, sigma 0.5": torques(n, 0.5) for n in (3, 5, 9, 17)},
        **{f"9 torques, sigma {sigma}": torques(9, sigma) for sigma in (0.25, 1.0)},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=500)
    args = parser.parse_args()
    seeds = list(range(args.seeds))
    print("| configuration | mean return [95% interval] | seconds |")
    print("| --- | --- | --- |")
    for label, (preset, changes) in configurations().items():
        started = time.perf_counter()
        result = tabq.train_runs(preset, seeds, progress=False, **changes)
        seconds = time.perf_counter() - started
        scores = tabq.held_out_returns(preset.env, result.q_tables, args.episodes).mean(axis=1)
        low, high = tabq.bootstrap_ci(scores)
        print(
            f"| {label} | {np.mean(scores):.1f} [{low:.1f}, {high:.1f}] | {seconds:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
