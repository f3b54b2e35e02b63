"""The command line: ``python -m tabq {presets,train,evaluate,record}``.

    python -m tabq presets
    python -m tabq train PRESET [--seed N] [--steps N] [--rule RULE] [--out RUN.npz]
    python -m tabq evaluate RUN.npz [--episodes N] [--seed N]
    python -m tabq record RUN.npz --gif PATH [--episodes N] [--seed N] [--downsample N]
    python -m tabq --version

Errors print one line (no traceback) and exit with status 2; Ctrl-C or SIGTERM prints
one line, writes nothing, and exits with status 130, from the first line of this module on.
"""

from __future__ import annotations

import signal
import sys

EXIT_INTERRUPTED = 130
INTERRUPTED = "interrupted; nothing was written"


def _exit_interrupted(signum, frame):
    """Ctrl-C or SIGTERM before :func:`main` takes over: nothing has begun yet."""
    print(f"\n{INTERRUPTED}", file=sys.stderr)
    raise SystemExit(EXIT_INTERRUPTED)


if __name__ == "__main__":  # before the imports below, which take seconds on a busy machine
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # (unless ignored)
        signal.signal(signal.SIGINT, _exit_interrupted)
    signal.signal(signal.SIGTERM, _exit_interrupted)

import argparse
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from tabq import __version__  # (tabq itself imports nothing until a name is used)
from tabq.bounds import MAX_EVALUATION_EPISODES, MAX_STEPS
from tabq.checks import printable
from tabq.config import UPDATE_RULES
from tabq.engine import held_out_returns, steps_env
from tabq.envs import EnvConfig
from tabq.evaluation import (
    EVALUATION_SEED,
    ExactTest,
    greedy_returns,
    success_rate,
)
from tabq.files import check_writable
from tabq.planning import optimal_return
from tabq.presets import PRESETS, get_preset, train_preset, with_learning
from tabq.recording import record_gif
from tabq.runs import Run, load_run, save_run
from tabq.wrappers import time_limit

EXIT_ERROR = 2
MAX_SEED = 2**63 - 1
MAX_COMPILED_STEPS = 50_000_000
"""The most steps (episodes x time limit) one evaluation plays on the compiled engine: 100
episodes of 100,000 steps of a 32 x 32 map, a fifth as many, took 0.6 s here."""
MAX_GYMNASIUM_STEPS = 500_000
"""The most steps one evaluation plays on gymnasium's env, for an env the compiled engine does
not step (Taxi's fickle passenger: 100,000 steps took 2.7 s here)."""
MAX_EXACT_OPERATIONS = 2_000_000_000
"""The most multiply-adds of the exact evaluation and the optimum, n_states^2 x (n_actions +
1) per step of the time limit: the exact return alone of a 32 x 32 map over 100,000 steps,
1,024^2 x 100,000 = 10^11 of them, took 70 s here."""


class _ArgumentParser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (an argument's control characters
    escaped), and says where the usage is."""

    def error(self, message: str):
        shown = printable(message)
        self.exit(EXIT_ERROR, f"{self.prog}: error: {shown} (see {self.prog} --help)\n")


def _integer(low: int, high: int, what: str):
    """An argparse type: an integer in [low, high]."""

    def parse(text: str) -> int:
        if len(text) > 40:  # no count or seed needs more digits; never parse a part of it
            raise argparse.ArgumentTypeError(f"expected {what}, got {len(text):,} characters")
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text[:40]!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected {what} up to {high:,}, got {value}")
        return value

    return parse


def _file_path(text: str) -> str:
    """An argparse type: a path that is not empty (an unset ``"$OUT"`` gives one)."""
    if not text:
        raise argparse.ArgumentTypeError("expected a file path, got an empty one")
    return text


_steps = _integer(1, MAX_STEPS, "a positive integer")
_episodes = _integer(1, MAX_EVALUATION_EPISODES, "a positive integer")
_gif_episodes = _integer(1, 1_000, "a positive integer")
_downsample = _integer(1, 16, "a positive integer")
_seed = _integer(0, MAX_SEED, "a non-negative integer")


def _parser() -> argparse.ArgumentParser:
    parser = _ArgumentParser(prog="python -m tabq", description="Tabular Q-learning, done right.")
    parser.add_argument("--version", action="version", version=f"tabq {__version__}")
    commands = parser.add_subparsers(
        dest="command",
        required=True,
        metavar="{presets,train,evaluate,record}",  # a missing command is named by its choices
        parser_class=_ArgumentParser,
    )

    commands.add_parser("presets", help="list the presets")

    train = commands.add_parser("train", help="train a preset and write a run file")
    train.add_argument("preset", help="a preset name (see `python -m tabq presets`)")
    train.add_argument("--seed", type=_seed, default=0, help="training seed (default 0)")
    train.add_argument(
        "--steps",
        type=_steps,
        default=None,
        help="environment steps (default: the preset's)",
    )
    train.add_argument(
        "--rule",
        choices=list(UPDATE_RULES),
        default=None,
        help="the update rule (default: the preset's)",
    )
    train.add_argument(
        "--out",
        type=_file_path,
        default=None,
        help="run file to write (default: runs/PRESET-seedN.npz)",
    )
    train.add_argument(
        "--episodes",
        type=_episodes,
        default=1_000,
        help="held-out evaluation episodes after training (default 1000)",
    )

    evaluate = commands.add_parser("evaluate", help="greedy return of a run on fresh seeds")
    evaluate.add_argument("run", type=str, help="a run file (.npz)")
    evaluate.add_argument(
        "--episodes", type=_episodes, default=1_000, help="episodes (default 1000)"
    )
    evaluate.add_argument(
        "--seed",
        type=_seed,
        default=EVALUATION_SEED,
        help=f"first evaluation seed (default {EVALUATION_SEED})",
    )

    record = commands.add_parser("record", help="write a GIF of greedy episodes")
    record.add_argument("run", type=str, help="a run file (.npz)")
    record.add_argument("--gif", type=_file_path, required=True, help="GIF file to write")
    record.add_argument("--episodes", type=_gif_episodes, default=3, help="episodes (default 3)")
    record.add_argument(
        "--seed",
        type=_seed,
        default=EVALUATION_SEED,
        help=f"first episode's seed (default {EVALUATION_SEED})",
    )
    record.add_argument(
        "--downsample",
        type=_downsample,
        default=1,
        help="keep every N-th pixel in each direction (default 1; 2 quarters the GIF)",
    )
    return parser


def _evaluation_returns(run: Run, env: gym.Env, n_episodes: int, seed: int) -> np.ndarray:
    """The run's greedy returns on ``n_episodes`` episodes, episode ``j`` gymnasium's env
    seeded ``seed + j``: :func:`tabq.engine.held_out_returns`'s episodes (the notebooks' and
    the README's results table's, from ``EVALUATION_SEED``), compiled, or, for an env the
    compiled engine does not step, one :func:`greedy_returns` episode of ``env`` at a time."""
    if steps_env(run.env_config):
        return held_out_returns(run.env_config, run.q_table, n_episodes, seed)
    episodes = [greedy_returns(env, run.q_table, 1, seed + j) for j in range(n_episodes)]
    return np.concatenate(episodes)


def _check_evaluation_work(env_config: EnvConfig, n_episodes: int) -> None:
    """Refuse, before any step, an evaluation whose episodes could take more steps than
    :data:`MAX_COMPILED_STEPS` (:data:`MAX_GYMNASIUM_STEPS` on gymnasium's env), saying how
    many episodes fit."""
    limit = time_limit(env_config.make())
    compiled = steps_env(env_config)
    bound = MAX_COMPILED_STEPS if compiled else MAX_GYMNASIUM_STEPS
    if n_episodes * limit > bound:
        on = "" if compiled else " on gymnasium's env (the compiled engine does not step it)"
        raise ValueError(
            f"{n_episodes:,} episodes of up to {limit:,} steps could take "
            f"{n_episodes * limit:,} steps{on}, more than one evaluation plays ({bound:,}); "
            f"ask for at most {bound // limit:,} with --episodes"
        )


def _exact_line(env: gym.Env, q_table: np.ndarray) -> str:
    """The exact expected return of the greedy policy and the optimum, or why they are not
    computed: past :data:`MAX_EXACT_OPERATIONS`."""
    exact_test = ExactTest(env)  # time-aware where the env has time in its state
    model = exact_test.model
    operations = model.n_states**2 * (model.n_actions + 1) * model.horizon
    if operations > MAX_EXACT_OPERATIONS:
        return (
            f"exact expected return: not computed, as {model.n_states:,} states over the "
            f"{model.horizon:,}-step limit take {operations:,} operations, more than one "
            f"evaluation does ({MAX_EXACT_OPERATIONS:,})"
        )
    return (
        f"exact expected return within the {model.horizon}-step limit: "
        f"{exact_test(q_table):.4f} (optimum {optimal_return(model):.4f})"
    )


def _report(run: Run, n_episodes: int, seed: int) -> str:
    """Held-out evaluation of a run, as lines of text."""
    _check_evaluation_work(run.env_config, n_episodes)
    env = run.make_env()
    returns = _evaluation_returns(run, env, n_episodes, seed)
    if n_episodes == 1:
        lines = [f"greedy return of 1 episode (seed {seed}): {returns[0]:.4f}"]
    else:
        deviation = returns.std(ddof=1)  # the sample standard deviation over the episodes
        lines = [
            f"greedy return over {n_episodes} episodes (seeds {seed} to "
            f"{seed + n_episodes - 1}): mean {returns.mean():.4f}, standard error "
            f"{deviation / np.sqrt(n_episodes):.4f} (standard deviation {deviation:.4f})"
        ]
    env_config = run.env_config
    if env_config.success_return is not None:
        lines.append(f"success rate: {success_rate(returns, env_config.success_return):.4f}")
    if hasattr(env.unwrapped, "P"):
        lines.append(_exact_line(env, run.q_table))
    return "\n".join(lines)


def _train(args: argparse.Namespace) -> None:
    preset = get_preset(args.preset)
    changes = {"n_steps": args.steps, "update_rule": args.rule}
    preset = with_learning(preset, **{k: v for k, v in changes.items() if v is not None})
    default_out = Path("runs") / f"{preset.name}-seed{args.seed}.npz"
    out = check_writable(default_out if args.out is None else args.out)
    _check_evaluation_work(preset.env, args.episodes)  # before training, not after it
    started = time.perf_counter()
    result = train_preset(preset, seed=args.seed)
    seconds = time.perf_counter() - started
    best_score = None if np.isnan(result.best_score) else result.best_score
    save_run(out, result.best_q_table, preset, args.seed, best_score)
    print(f"trained {preset.name} (seed {args.seed}) in {seconds:.1f} s; wrote {printable(out)}")
    print(_report(load_run(out), args.episodes, EVALUATION_SEED))


def _record(args: argparse.Namespace) -> None:
    gif = check_writable(args.gif)
    run_file = Path(args.run)
    if gif.exists() and run_file.exists() and gif.samefile(run_file):
        raise ValueError(f"refusing to write the GIF over its own run file {args.run}")
    # rgb_array frames need no display: SDL's dummy driver, unless the user chose one
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    run = load_run(args.run)
    n_frames = record_gif(
        run.make_env(render_mode="rgb_array"),
        run.q_table,
        args.gif,
        args.episodes,
        args.seed,
        downsample=args.downsample,
    )
    episodes = "1 episode" if args.episodes == 1 else f"{args.episodes} episodes"
    print(f"wrote {printable(args.gif)}: {episodes}, {n_frames} frames")


class _Terminated(BaseException):
    """SIGTERM, raised where the program is so that cleanup runs. A BaseException, as
    KeyboardInterrupt is, so that no ``except Exception`` on the way (numba's compiler has
    some) can swallow it."""


def _raise_terminated(signum, frame):
    raise _Terminated


def main(argv: list[str] | None = None) -> int:
    if signal.getsignal(signal.SIGINT) is _exit_interrupted:  # Ctrl-C raises from here on
        signal.signal(signal.SIGINT, signal.default_int_handler)
    args = _parser().parse_args(argv)
    signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        if args.command == "presets":
            width = max(map(len, PRESETS))
            for preset in PRESETS.values():
                print(f"{preset.name:{width}}  {preset.description}")
        elif args.command == "train":
            _train(args)
        elif args.command == "evaluate":
            print(_report(load_run(args.run), args.episodes, args.seed))
        elif args.command == "record":
            _record(args)
    except (ValueError, TypeError, OSError, gym.error.Error) as error:
        print(f"error: {printable(error)}", file=sys.stderr)  # one line, whatever it quotes
        return EXIT_ERROR
    except (KeyboardInterrupt, _Terminated):
        # on a line of its own, whatever state the progress bar was left in
        print(f"\n{INTERRUPTED}", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


if __name__ == "__main__":
    sys.exit(main())
