"""What a first call of the compiled engine costs, and what a second process pays.

    python benchmarks/compile_cost.py [--repeats K]

For each env (FrozenLake8x8-v1; the `pendulum` preset's env, its angle features), in a new
numba cache directory, one fresh process times its first ``tabq.train_runs`` (a
1,000-step Q-learning run: numba compiles the training loop of that rule and env) and its
first ``tabq.held_out_returns`` (the evaluation loop); then a second process, on the
same cache, does the same. Each process also counts the functions numba compiled (tabq's and
numba's own, its ``numba:compile`` events; a function loaded from the cache is not compiled):
a second process should compile none. The median of ``K`` repeats (default 3), each on a new
cache, is reported, and saved, with the date, in benchmarks/results/compile_cost.json, which
``results_table.py`` reads to write benchmarks/README.md. Target: a first call compiles in
<= 5 s.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENVS = ("frozenlake8x8", "pendulum")
SAVED = Path(__file__).resolve().parent / "results" / "compile_cost.json"
"""Where the medians are saved: env -> process ("first", "second") -> figure -> value."""


def child(env_name: str) -> None:
    """In the fresh process: time the first calls, count the functions numba compiles (a load
    from the cache compiles none), print them as JSON."""
    start = time.perf_counter()
    from numba.core import event

    import tabq

    if env_name == "frozenlake8x8":
        env = tabq.EnvConfig("FrozenLake8x8-v1")
    else:
        env = tabq.get_preset("pendulum").env
    imported = time.perf_counter()
    with event.install_recorder("numba:compile") as recorder:
        config = tabq.QLearningConfig(n_steps=1000)
        result = tabq.train_runs(env, config, seeds=[0], progress=False)
        trained = time.perf_counter()
        tabq.held_out_returns(env, result.q_tables, 10)
        evaluated = time.perf_counter()
    compiled = sum(compile_event.is_end for _, compile_event in recorder.buffer)
    seconds = {"import": imported - start, "train": trained - imported}
    print(json.dumps({**seconds, "evaluate": evaluated - trained, "compiled": compiled}))


def first_calls(env_name: str, cache_dir: str) -> dict:
    """One fresh process's timings (s) and count of compiled functions on ``cache_dir``."""
    environment = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    output = subprocess.run(
        [sys.executable, __file__, "--child", env_name],
        env=environment,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return json.loads(output.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--child", choices=ENVS, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args.child)
        return
    print("| env | process | first train_runs (s) | first held_out_returns (s) | "
          "import (s) | functions compiled |")  # fmt: skip
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    saved = {
        "measured": datetime.datetime.now(datetime.timezone.utc).date().isoformat(),
        "command": "python benchmarks/compile_cost.py",
        "repeats": args.repeats,
        "envs": {},
    }
    for env_name in ENVS:
        runs = {"first": [], "second": []}
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as cache_dir:
                runs["first"].append(first_calls(env_name, cache_dir))
                runs["second"].append(first_calls(env_name, cache_dir))
        saved["envs"][env_name] = {}
        for process, rows in runs.items():
            median = {key: statistics.median(row[key] for row in rows) for key in rows[0]}
            median["compiled"] = max(row["compiled"] for row in rows)
            saved["envs"][env_name][process] = median
            print(
                f"| {env_name} | {process}, {'new' if process == 'first' else 'its'} cache | "
                f"{median['train']:.2f} | {median['evaluate']:.2f} | {median['import']:.2f} | "
                f"{median['compiled']} |"
            )
    SAVED.write_text(json.dumps(saved, indent=1) + "\n")
    print(f"saved in {SAVED}")


if __name__ == "__main__":
    main()
