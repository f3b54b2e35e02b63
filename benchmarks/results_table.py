"""Write README's results section and benchmarks/README.md from the figures saved in
benchmarks/results/.

    python benchmarks/results_table.py [--seeds 5] [--blog-seeds 3] [--episodes 10000]
    python benchmarks/results_table.py --saved

Without ``--saved`` it first re-measures every preset (``preset_quality.measure_preset``:
trained on seeds 0.., the kept table scored on fresh episodes) and saves the figures, dated,
in benchmarks/results/presets.json (about a minute on two cores). Then it writes, from the
saved files alone (nothing in them is typed by hand):

- README.md, between the ``results:begin`` and ``results:end`` markers: each preset's score
  beside its reference. The scores depend on the seeds and the code, not on the machine, so a
  re-measurement leaves the README as it was unless the code changed.
- benchmarks/README.md, the timings: what training a preset takes (presets.json), the
  throughput (throughput.json, saved by ``throughput.py``) and the compile cost
  (compile_cost.json, saved by ``compile_cost.py``), each with the date it was measured.

The external anchors are quoted as such: RL Baselines3 Zoo's published scores with their
protocol, and the dynamic-programming lower bound on the optimum that
``pendulum_lower_bound.py --angles 501 --velocities 501`` saved.
"""

from __future__ import annotations

import argparse
import datetime
import json
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BENCHMARKS_README = ROOT / "benchmarks" / "README.md"
RESULTS = ROOT / "benchmarks" / "results"
PRESETS_SAVED = RESULTS / "presets.json"
THROUGHPUT_SAVED = RESULTS / "throughput.json"
COMPILE_SAVED = RESULTS / "compile_cost.json"
LOWER_BOUND = RESULTS / "pendulum-lower-bound-501x501.npz"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
ZOO_ANCHORS = (
    "RL Baselines3 Zoo (published; one training run each, its mean over 750 episodes, standard "
    "error about 3): TQC −151.3, TD3 −151.9, SAC −157.0, PPO −172.2"
)
RATIO_COLUMNS = {  # throughput.py's paired ratio -> its column in the two-cores table
    "threads": "two runs in threads",
    "threads, tested": "the same, tested",
    "processes": "two runs in processes",
    "arithmetic": "the arithmetic loop",
    "threads / processes": "threads / processes",
}


def measure_presets(n_seeds: int, n_blog_seeds: int, n_episodes: int) -> dict:
    """Train and score every preset; what presets.json keeps of it (each figure's mean, min
    and max over the seeds)."""
    from preset_quality import measure_preset

    import tabq

    presets = {}
    for name, preset in tabq.PRESETS.items():
        seeds = n_blog_seeds if name == "pendulum-blog" else n_seeds
        figures = measure_preset(
            name, seeds, n_episodes, report=lambda line: print(line, flush=True)
        )
        exact = figures["optimum"] is not None
        success = preset.env.success_return is not None
        presets[name] = {
            "seeds": seeds,
            "kind": ("exact success" if success else "exact return") if exact else "mean return",
            "scores": summary(figures["scores"]),
            "optimum": figures["optimum"],
            "max_error": None if exact else max(figures["errors"]),
            "best_test": summary(figures["best_test"]) if name == "pendulum-blog" else None,
            "seconds": float(np.mean(figures["seconds"])),
        }
    return {
        "measured": datetime.datetime.now(datetime.timezone.utc).date().isoformat(),
        "command": "python benchmarks/results_table.py",
        "episodes": n_episodes,
        "presets": presets,
    }


def summary(values) -> dict:
    return {
        "mean": float(np.mean(values)),
        "min": float(np.min(values)),
        "max": float(np.max(values)),
    }


def spread(figure: dict, digits: int) -> str:
    mean, low, high = (f"{figure[key]:.{digits}f}" for key in ("mean", "min", "max"))
    return minus(f"{mean} (min {low}, max {high})")


def minus(text: str) -> str:
    return text.replace("-", "−")


def pendulum_anchors(lower_bound: np.ndarray) -> str:
    """The Zoo's figures, and the lower bound on the optimum, with its standard error."""
    error = lower_bound.std(ddof=1) / np.sqrt(len(lower_bound))
    bound = minus(f"{lower_bound.mean():.1f} ± {error:.1f}")
    return (
        f"{ZOO_ANCHORS}; a dynamic-programming lower bound on the optimum, {bound} on the same "
        f"{len(lower_bound):,} episodes (`benchmarks/pendulum_lower_bound.py`, 501 x 501 grid)"
    )


def results_section(presets: dict, lower_bound: np.ndarray) -> str:
    """README's results section, its markers included: each preset's score and reference."""
    lines = [
        BEGIN,
        "Written by `python benchmarks/results_table.py`: each preset trained on seeds 0.., the "
        f"kept Q-table measured on {presets['episodes']:,} fresh episodes (episode j: "
        "gymnasium's env seeded `tabq.EVALUATION_SEED + j`, the notebooks' episodes) and, on the "
        "toy-text envs, exactly, by policy evaluation on the transition table.",
        "",
        "| preset | score on fresh seeds: mean over training seeds (min, max) | reference |",
        "| --- | --- | --- |",
    ]
    for name, figures in presets["presets"].items():
        if figures["optimum"] is not None:
            score = f"{figures['kind']} {spread(figures['scores'], 4)}, {figures['seeds']} seeds"
            optimum = minus(f"{figures['optimum']:.4f}")
            reference = f"optimum within the time limit {optimum}"
        else:
            score = (
                f"mean return {spread(figures['scores'], 1)}, {figures['seeds']} seeds (standard "
                f"error of each seed's mean at most {figures['max_error']:.1f})"
            )
            reference = (
                f"its own best test claims {spread(figures['best_test'], 1)}"
                if figures["best_test"] is not None
                else pendulum_anchors(lower_bound)
            )
        lines.append(f"| `{name}` | {score} | {reference} |")
    return "\n".join([*lines, END])


def benchmarks_page(presets: dict, throughput: dict, compile_cost: dict) -> str:
    """benchmarks/README.md: the timings, each table with the date it was measured."""
    lines = [
        "# Benchmarks",
        "",
        "Written by `python benchmarks/results_table.py` from the figures the scripts saved in "
        "`benchmarks/results/`. These are one machine's timings on the day each table says (a "
        "shared machine with two cores): re-measure a table when the code it measures changes, "
        "not when the machine's noise moves it. Why the engine is built the way it is: "
        "[docs/engine.md](../docs/engine.md).",
        "",
        "## Training a preset",
        "",
        f"Measured {presets['measured']} (`{presets['command']}`): the mean time to train one seed "
        "of each preset, as `python -m tabq train` trains it.",
        "",
        "| preset | seeds | training a seed |",
        "| --- | ---: | ---: |",
        *(
            f"| `{name}` | {figures['seeds']} | {figures['seconds']:.1f} s |"
            for name, figures in presets["presets"].items()
        ),
        "",
        "## Throughput",
        "",
        "Measured "
        + "; ".join(
            f"{env} {figures['measured']}, median of {figures['repeats']} rounds"
            for env, figures in throughput.items()
        )
        + " (`python benchmarks/throughput.py`, which says what each loop is): environment "
        "steps per second of each way to run Q-learning here, every loop once a round.",
        "",
        "| env | loop | env steps/s | × the blog's loop | × the bare loop's time |",
        "| --- | --- | ---: | ---: | ---: |",
    ]
    for env, figures in throughput.items():
        median = figures["medians"]
        for loop, rate in median.items():
            lines.append(
                f"| {env} | {loop} | {rate:,.0f} | {rate / median['blog']:.1f} | "
                f"{median['bare env.step'] / rate:.3g} |"
            )
    lines += [
        "",
        "Round by round, two cores against one (a round's rate on two cores over its rate on "
        "one) and threads against processes: the median (min to max) over the same rounds. The "
        "arithmetic loop, compiled and touching no memory, gives what two cores of the machine "
        "gave code that shares nothing in those rounds.",
        "",
        "| env | " + " | ".join(RATIO_COLUMNS.values()) + " |",
        "| --- |" + " --- |" * len(RATIO_COLUMNS),
    ]
    for env, figures in throughput.items():
        ratios = [figures["ratios"][name] for name in RATIO_COLUMNS]
        lines.append(
            f"| {env} | "
            + " | ".join(f"{r['median']:.2f} ({r['min']:.2f} to {r['max']:.2f})" for r in ratios)
            + " |"
        )
    lines += [
        "",
        "## Compile cost",
        "",
        f"Measured {compile_cost['measured']} (`{compile_cost['command']}`, medians of "
        f"{compile_cost['repeats']}, each on a new numba cache): a first `train_runs` compiles "
        "the training loop of one update rule and one kind of env, a first `held_out_returns` "
        "its evaluation loop; a second process loads both from the cache.",
        "",
        "| env | process | first train_runs (s) | first held_out_returns (s) | import (s) "
        "| functions compiled |",
        "| --- | --- | ---: | ---: | ---: | ---: |",
    ]
    for env, processes in compile_cost["envs"].items():
        for process, figures in processes.items():
            cache = "new cache" if process == "first" else "its cache"
            lines.append(
                f"| {env} | {process}, {cache} | {figures['train']:.2f} | "
                f"{figures['evaluate']:.2f} | {figures['import']:.2f} | {figures['compiled']} |"
            )
    lines += [
        "",
        "## The other scripts",
        "",
        "- `python benchmarks/preset_quality.py`: each preset's score on fresh episodes, seed by "
        "seed (the README's results table, which `results_table.py` writes from the same "
        "measurement).",
        "- `python benchmarks/time_to_quality.py`: the training time to a first check that "
        "passes, on the scalar loop and on the compiled engine (printed, not saved).",
        "- `python benchmarks/pendulum_lower_bound.py`: the dynamic-programming lower bound on "
        "Pendulum's optimum that the results table quotes (saved in `benchmarks/results/`).",
    ]
    return "\n".join(lines) + "\n"


def saved_inputs() -> tuple[dict, dict, dict, np.ndarray]:
    """What the two pages are written from: presets, throughput, compile cost, lower bound."""
    return (
        json.loads(PRESETS_SAVED.read_text()),
        json.loads(THROUGHPUT_SAVED.read_text()),
        json.loads(COMPILE_SAVED.read_text()),
        np.load(LOWER_BOUND)["returns"],
    )


def with_results_section(readme: str, section: str) -> str:
    """``readme`` with its results section replaced by ``section``."""
    if BEGIN not in readme or END not in readme:
        raise ValueError(f"README.md has no {BEGIN} ... {END} section to replace")
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.DOTALL)
    return pattern.sub(lambda _: section, readme)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--saved", action="store_true", help="write from the saved figures only")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--blog-seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=10_000)
    args = parser.parse_args()
    from tabq.files import write_atomically

    if not args.saved:
        measured = measure_presets(args.seeds, args.blog_seeds, args.episodes)
        write_atomically(PRESETS_SAVED, (json.dumps(measured, indent=1) + "\n").encode())
    presets, throughput, compile_cost, lower_bound = saved_inputs()
    readme = with_results_section(README.read_text(), results_section(presets, lower_bound))
    write_atomically(README, readme.encode())
    write_atomically(BENCHMARKS_README, benchmarks_page(presets, throughput, compile_cost).encode())
    print(f"wrote the results section of {README} and {BENCHMARKS_README}")


if __name__ == "__main__":
    main()
