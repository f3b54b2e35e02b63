"""The env recipe: which gymnasium env, its keyword arguments, and the wrappers, in order.

An :class:`EnvConfig` is data (a run file stores it as JSON), so it is checked whole before
anything is built: the id against an explicit allowlist, checked before gymnasium is asked
(``gymnasium.make("module:Env")`` would import ``module``), every keyword argument by name,
type and range, and every size (map, time limit, bins, actions) against a bound, so that a
crafted file can neither run code nor exhaust memory nor loop for ever.

>>> env = EnvConfig("FrozenLake-v1", {"is_slippery": False}).make()
>>> env.observation_space, env.action_space
(Discrete(16), Discrete(4))
>>> EnvConfig("evilmod:FrozenLake-v1")
Traceback (most recent call last):
...
ValueError: env id must be one of FrozenLake-v1, FrozenLake8x8-v1, CliffWalking-v1, \
CliffWalkingSlippery-v1, Taxi-v3, Taxi-v4, tabq/MaximizationBias-v0, Pendulum-v1, got \
'evilmod:FrozenLake-v1'
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import gymnasium as gym

from tabq.checks import (
    check_bool,
    check_choice,
    check_fields,
    check_int,
    check_real,
    check_table_entries,
    printable,
)
from tabq.toy_envs import MAXIMIZATION_BIAS_ID, check_n_b_actions
from tabq.wrappers import (
    AngleFeatures,
    DiscreteActions,
    DiscretizeBox,
    TimeBuckets,
)

__all__ = [
    "MAX_EPISODE_STEPS",
    "MAX_MAP_CELLS",
    "SUPPORTED_ENV_IDS",
    "EnvConfig",
]

TOY_TEXT_IDS = (
    "FrozenLake-v1",
    "FrozenLake8x8-v1",
    "CliffWalking-v1",
    "CliffWalkingSlippery-v1",
    "Taxi-v3",
    "Taxi-v4",
    MAXIMIZATION_BIAS_ID,
)
"""gymnasium's toy-text envs with a transition table ``P`` (Taxi-v3 on gymnasium < 1.3), and
tabq's own (:mod:`tabq.toy_envs`)."""
SUPPORTED_ENV_IDS = (*TOY_TEXT_IDS, "Pendulum-v1")
"""Every env id tabq builds. Anything else is refused before gymnasium sees it."""

MAX_EPISODE_STEPS = 100_000
"""The longest time limit accepted: a greedy evaluation episode must end."""
MAX_MAP_CELLS = 32 * 32
"""The largest FrozenLake map: the exact model holds n_states^2 * n_actions floats."""

_FROZEN_LAKE_KWARGS = {
    "map_name": lambda value: check_choice("map_name", value, ("4x4", "8x8")),
    "desc": lambda value: _check_map(value),
    "is_slippery": lambda value: check_bool("is_slippery", value),
    "success_rate": lambda value: check_real("success_rate", value, 0.0, 1.0),
    "reward_schedule": lambda value: _check_reward_schedule(value),
}
_ALLOWED_KWARGS = {
    **dict.fromkeys(("FrozenLake-v1", "FrozenLake8x8-v1"), _FROZEN_LAKE_KWARGS),
    **dict.fromkeys(
        ("CliffWalking-v1", "CliffWalkingSlippery-v1"),
        {"is_slippery": lambda value: check_bool("is_slippery", value)},
    ),
    **dict.fromkeys(
        ("Taxi-v3", "Taxi-v4"),
        {
            "is_rainy": lambda value: check_bool("is_rainy", value),
            "fickle_passenger": lambda value: check_bool("fickle_passenger", value),
            "rainy_probability": lambda value: check_real("rainy_probability", value, 0.0, 1.0),
            "fickle_probability": lambda value: check_real("fickle_probability", value, 0.0, 1.0),
        },
    ),
    MAXIMIZATION_BIAS_ID: {"n_b_actions": check_n_b_actions},
    "Pendulum-v1": {"g": lambda value: check_real("g", value, 0.0, 100.0, low_open=True)},
}


def _check_map(desc) -> list[str]:
    """A FrozenLake map: equal-length rows of S, F, H, G, at least one S and one G."""
    if not isinstance(desc, (list, tuple)) or not all(isinstance(row, str) for row in desc):
        raise TypeError(f"desc must be a list of strings, got {type(desc).__name__}")
    if not desc:
        raise ValueError("desc must hold at least one row, got none")
    lengths = [len(row) for row in desc]
    if min(lengths) != max(lengths) or not desc[0]:
        raise ValueError(
            f"desc's rows must share one non-zero length, got {min(lengths)} to {max(lengths)}"
        )
    n_cells = len(desc) * len(desc[0])
    if n_cells > MAX_MAP_CELLS:
        raise ValueError(
            f"desc must have at most {MAX_MAP_CELLS} cells, got {len(desc)}x{len(desc[0])}"
        )
    letters = set("".join(desc))
    if not letters <= set("SFHG"):
        raise ValueError(
            f"desc may hold only S, F, H and G, got {printable(''.join(sorted(letters)))}"
        )
    if "S" not in letters or "G" not in letters:
        raise ValueError("desc needs a start S and a goal G")
    return list(desc)


def _render_modes(env_id: str) -> list[str]:
    """The render modes of a registered env's class, as ``gymnasium.make`` reads them."""
    entry_point = gym.spec(env_id).entry_point
    if not callable(entry_point):  # "module:Class", the module gymnasium's or tabq's own
        entry_point = gym.envs.registration.load_env_creator(entry_point)
    return list(entry_point.metadata.get("render_modes", []))


def _check_reward_schedule(value) -> tuple:
    expected = "reward_schedule must be 3 numbers (goal, hole, frozen)"
    if not isinstance(value, (list, tuple)):
        raise TypeError(f"{expected}, got {type(value).__name__}")
    if len(value) != 3:
        raise ValueError(f"{expected}, got {len(value)} entries")
    return tuple(check_real("reward_schedule entry", entry, -1e6, 1e6) for entry in value)


def _check_tuple(name: str, value, check_entry, max_length: int) -> tuple | None:
    if value is None:
        return None
    if not isinstance(value, (list, tuple)):
        raise TypeError(f"{name} must be a list, got {type(value).__name__}")
    if not 1 <= len(value) <= max_length:
        raise ValueError(f"{name} must have 1 to {max_length} entries, got {len(value)}")
    return tuple(check_entry(entry) for entry in value)


def _optional_real(name: str):
    return lambda value: None if value is None else check_real(name, value)


@dataclass(frozen=True)
class EnvConfig:
    """How to build the env: ``gymnasium.make(id, **kwargs)``, then the wrappers, in order:
    angle features, observation bins, a discrete action set, time buckets.

    Raises:
        TypeError, ValueError: for an id off the allowlist, an unknown keyword argument, a
            value of the wrong type or range, or a size past its bound, naming the field.
    """

    id: str
    """the registered gymnasium id, one of :data:`SUPPORTED_ENV_IDS`."""
    kwargs: dict = field(default_factory=dict)
    """keyword arguments of ``gymnasium.make`` (map_name, is_slippery, max_episode_steps)."""
    success_return: float | None = None
    """an episode whose return reaches this succeeded (1.0 on FrozenLake); None: no notion."""
    angle_features: bool = False
    """Pendulum: observe (angle, velocity) instead of (cos, sin, velocity)."""
    bins: tuple[int, ...] | None = None
    """bins per observation dimension (:class:`tabq.wrappers.DiscretizeBox`), or None."""
    bins_low: tuple[float | None, ...] | None = None
    """per-dimension lower bounds overriding the space's (None entries keep it)."""
    bins_high: tuple[float | None, ...] | None = None
    """per-dimension upper bounds overriding the space's."""
    extra_top_bin: bool = False
    """reproduce the blog's off-by-one: an extra bin per dimension for ``x = high``."""
    actions: tuple[float, ...] | None = None
    """a discrete action set (:class:`tabq.wrappers.DiscreteActions`): Pendulum's torques."""
    time_buckets: int | None = None
    """add the elapsed time in this many slices of the time limit to the state
    (:class:`tabq.wrappers.TimeBuckets`), or None."""

    def __post_init__(self) -> None:
        check_choice("env id", self.id, SUPPORTED_ENV_IDS)
        if self.id not in gym.registry:
            raise ValueError(f"{self.id} is not registered in gymnasium {gym.__version__}")
        set_field = object.__setattr__  # frozen: store lists as tuples, numpy scalars as Python's
        set_field(self, "kwargs", self._checked_kwargs())
        if self.success_return is not None:
            set_field(self, "success_return", check_real("success_return", self.success_return))
        set_field(self, "angle_features", check_bool("angle_features", self.angle_features))
        set_field(self, "extra_top_bin", check_bool("extra_top_bin", self.extra_top_bin))
        is_pendulum = self.id == "Pendulum-v1"
        bins = _check_tuple("bins", self.bins, lambda n: check_int("bins", n, 1, 10_000), 3)
        set_field(self, "bins", bins)
        for name in ("bins_low", "bins_high"):
            bounds = _check_tuple(name, getattr(self, name), _optional_real(name), 3)
            if bounds is not None and (bins is None or len(bounds) != len(bins)):
                raise ValueError(f"{name} must give one bound per bins entry, got {bounds}")
            set_field(self, name, bounds)
        actions = _check_tuple(
            "actions", self.actions, lambda a: check_real("actions", a, -1e6, 1e6), 1_000
        )
        set_field(self, "actions", actions)
        if is_pendulum and (bins is None or actions is None):
            raise ValueError("Pendulum-v1 is tabular only with bins and actions; give both")
        # (bins and actions are None or non-empty tuples here)
        if not is_pendulum and (bins or actions or self.angle_features or self.extra_top_bin):
            raise ValueError(
                f"{self.id} is already tabular: bins, extra_top_bin, actions and angle "
                "features apply to Pendulum-v1 only"
            )
        if self.time_buckets is not None:
            limit = self.kwargs.get("max_episode_steps", gym.spec(self.id).max_episode_steps)
            set_field(self, "time_buckets", check_int("time_buckets", self.time_buckets, 1, limit))
        # Python ints do not overflow: the product is the true number of states
        n_states = math.prod(n + self.extra_top_bin for n in bins) if bins else 1
        check_table_entries(n_states * (self.time_buckets or 1) * (len(actions) if actions else 1))

    def _checked_kwargs(self) -> dict:
        if not isinstance(self.kwargs, dict):
            raise TypeError(f"env kwargs must be a dict, got {type(self.kwargs).__name__}")
        allowed = _ALLOWED_KWARGS[self.id]
        checked = {}
        for name, value in self.kwargs.items():
            if name == "max_episode_steps":
                checked[name] = check_int(name, value, 1, MAX_EPISODE_STEPS)
            elif name in allowed:
                checked[name] = allowed[name](value)
            else:
                known = ", ".join([*allowed, "max_episode_steps"])
                raise ValueError(
                    f"{self.id} takes no argument {str(name)[:40]!r}; it takes {known}"
                )
        if self.kwargs.get("desc") is not None and "map_name" in self.kwargs:
            raise ValueError("give desc or map_name, not both")
        registered_limit = gym.spec(self.id).max_episode_steps
        if "max_episode_steps" not in checked and registered_limit is None:
            raise ValueError(
                f"{self.id} has no time limit; give max_episode_steps (1 to {MAX_EPISODE_STEPS})"
            )
        return checked

    def make(self, render_mode: str | None = None) -> gym.Env:
        """A new instance of the env, wrapped (the compiled engine reads its arrays off it).

        Raises:
            TypeError, ValueError: for a ``render_mode`` the env does not offer (its class's
                ``metadata["render_modes"]``, read before the env is built).
        """
        render_modes = _render_modes(self.id)
        if not render_modes and isinstance(render_mode, str):
            raise ValueError(
                f"{self.id} renders nothing (it has no render modes), "
                f"got render_mode {render_mode!r}"
            )
        check_choice(f"{self.id}'s render_mode", render_mode, (*render_modes, None))
        kwargs = dict(self.kwargs)
        if kwargs.get("desc") is not None:  # FrozenLake reads rows of one tile as one column
            kwargs["desc"] = [list(row) for row in kwargs["desc"]]
        env = gym.make(self.id, render_mode=render_mode, **kwargs)
        if self.angle_features:
            env = AngleFeatures(env)
        if self.bins is not None:
            env = DiscretizeBox(env, self.bins, self.bins_low, self.bins_high, self.extra_top_bin)
        if self.actions is not None:
            env = DiscreteActions(env, self.actions)
        if self.time_buckets is not None:
            env = TimeBuckets(env, self.time_buckets)
        return env

    def to_dict(self) -> dict:
        """The fields as JSON-ready data."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data) -> EnvConfig:
        """The inverse of :meth:`to_dict`; unknown keys are refused.

        Raises:
            TypeError, ValueError: as the constructor, and for a key it does not know.
        """
        return cls(**check_fields(cls, data, "env"))
