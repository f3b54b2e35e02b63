"""The command line: ``python -m tabq {presets,train,evaluate,record}``.

    python -m tabq presets
    python -m tabq train PRESET [--seed N] [--steps N] [--out RUN.npz]
    python -m tabq evaluate RUN.npz [--episodes N] [--seed N]
    python -m tabq record RUN.npz --gif PATH [--episodes N]

Errors print one line (no traceback) and exit with status 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from tabq.evaluation import EVALUATION_SEED, greedy_returns, success_rate
from tabq.planning import greedy_return, optimal_return, tabular_model
from tabq.presets import PRESETS, get_preset, train_preset
from tabq.recording import record_gif
from tabq.runs import Run, load_run, save_run

EXIT_ERROR = 2


class _ArgumentParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr."""

    def error(self, message: str):
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {value}")
    return value


def _parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="python -m tabq", description="Tabular Q-learning, done right.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_ArgumentParser)

    commands.add_parser("presets", help="list the presets")

    train = commands.add_parser("train", help="train a preset and write a run file")
    train.add_argument("preset", help="a preset name (see `python -m tabq presets`)")
    train.add_argument("--seed", type=_seed, default=0, help="training seed (default 0)")
    train.add_argument(
        "--steps",
        type=_positive_int,
        default=None,
        help="environment steps (default: the preset's)",
    )
    train.add_argument(
        "--out", type=Path, default=None, help="run file to write (default: runs/PRESET-seedN.npz)"
    )
    train.add_argument(
        "--episodes",
        type=_positive_int,
        default=1_000,
        help="held-out evaluation episodes after training (default 1000)",
    )

    evaluate = commands.add_parser("evaluate", help="greedy return of a run on fresh seeds")
    evaluate.add_argument("run", type=Path, help="a run file (.npz)")
    evaluate.add_argument(
        "--episodes", type=_positive_int, default=1_000, help="episodes (default 1000)"
    )
    evaluate.add_argument(
        "--seed",
        type=_seed,
        default=EVALUATION_SEED,
        help=f"first evaluation seed (default {EVALUATION_SEED})",
    )

    record = commands.add_parser("record", help="write a GIF of greedy episodes")
    record.add_argument("run", type=Path, help="a run file (.npz)")
    record.add_argument("--gif", type=Path, required=True, help="GIF file to write")
    record.add_argument("--episodes", type=_positive_int, default=3, help="episodes (default 3)")
    record.add_argument(
        "--seed",
        type=_seed,
        default=EVALUATION_SEED,
        help=f"first episode's seed (default {EVALUATION_SEED})",
    )
    return parser


def _report(run: Run, n_episodes: int, seed: int) -> str:
    """Held-out evaluation of a run, as lines of text."""
    env = run.make_env()
    returns = greedy_returns(env, run.q_table, n_episodes, seed)
    lines = [
        f"greedy return over {n_episodes} episodes (seeds from {seed}): "
        f"{returns.mean():.4f} ± {returns.std():.4f}"
    ]
    success_return = run.env_config.success_return
    if success_return is not None:
        lines.append(f"success rate: {success_rate(returns, success_return):.4f}")
    if hasattr(env.unwrapped, "P"):
        model = tabular_model(env)
        lines.append(
            f"exact expected return within the {model.horizon}-step limit: "
            f"{greedy_return(model, run.q_table):.4f} (optimum {optimal_return(model):.4f})"
        )
    return "\n".join(lines)


def _train(args: argparse.Namespace) -> None:
    preset = get_preset(args.preset)
    out = args.out or Path("runs") / f"{preset.name}-seed{args.seed}.npz"
    started = time.perf_counter()
    result = train_preset(preset, seed=args.seed, n_steps=args.steps)
    seconds = time.perf_counter() - started
    config = preset.to_dict()
    config["learning"]["n_steps"] = args.steps or preset.learning.n_steps
    config.update(
        preset=preset.name,
        seed=args.seed,
        train_seconds=round(seconds, 3),
        best_test_score=None if np.isnan(result.best_score) else result.best_score,
    )
    save_run(out, result.best_q_table, config)
    print(f"trained {preset.name} (seed {args.seed}) in {seconds:.1f} s; wrote {out}")
    print(_report(load_run(out), args.episodes, EVALUATION_SEED))


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "presets":
            for preset in PRESETS.values():
                print(f"{preset.name:16} {preset.description}")
        elif args.command == "train":
            _train(args)
        elif args.command == "evaluate":
            print(_report(load_run(args.run), args.episodes, args.seed))
        elif args.command == "record":
            run = load_run(args.run)
            n_frames = record_gif(
                run.make_env(render_mode="rgb_array"),
                run.q_table,
                args.gif,
                args.episodes,
                args.seed,
            )
            print(f"wrote {args.gif}: {args.episodes} episodes, {n_frames} frames")
    except (ValueError, TypeError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_ERROR
    return 0


if __name__ == "__main__":
    sys.exit(main())
