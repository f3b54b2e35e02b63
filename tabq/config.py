"""Training configuration as data: the hyperparameters, the periodic test, the preset.

Each is a frozen dataclass that checks its fields when it is made, and round-trips through
JSON: ``Preset.from_dict(preset.to_dict()) == preset``. An epsilon schedule is stored with
its kind (``{"kind": "exponential", ...}``, :func:`tabq.policy.rate_to_dict`), never guessed
from which keys are present; so is a scheduled alpha.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from tabq.bounds import MAX_ENVS, MAX_STEPS, MAX_TEST_LENGTH
from tabq.checks import (
    check_bool,
    check_choice,
    check_fields,
    check_instance,
    check_int,
    check_real,
)
from tabq.envs import EnvConfig
from tabq.policy import SCHEDULES, ExponentialDecay, Schedule, rate_from_dict, rate_to_dict

__all__ = [
    "ENGINES",
    "TEST_KINDS",
    "UPDATE_RULES",
    "CheckpointTest",
    "Preset",
    "QLearningConfig",
]

UPDATE_RULES = {
    "q-learning": "Q-learning",
    "sarsa": "SARSA",
    "expected-sarsa": "Expected SARSA",
    "double-q": "Double Q-learning",
}
"""The TD targets the learners know (see :mod:`tabq.learner`), by name, with their titles."""


@dataclass(frozen=True)
class QLearningConfig:
    """The hyperparameters of tabular Q-learning. Defaults are the blog's FrozenLake run."""

    alpha: float | Schedule = 0.1
    """learning rate, in (0, 1]; or a schedule of it, ``alpha(t)`` at step t (the schedules of
    epsilon, with a floor above 0): a step size that decays averages out the noise of the
    targets that a constant one keeps."""
    gamma: float = 0.99
    """discount factor, in [0, 1]."""
    n_steps: int = 100_000
    """environment steps to train for (all episodes together)."""
    epsilon: float | Schedule = field(default_factory=ExponentialDecay)
    """exploration rate, in [0, 1], at every step (0.1, as in Sutton and Barto's chapter 6);
    or a schedule of it, ``epsilon(t)`` at step t."""
    random_ties: bool = True
    """break ties among greedy actions uniformly at random; False takes ``np.argmax``'s
    first tied action (to measure what random tie-breaking is worth)."""
    truncation_is_terminal: bool = False
    """the blog's choice: a time-limit truncation ends the bootstrap like a terminal state.
    False (correct) bootstraps from the state reached when time ran out."""
    callback_freq: int = 5_000
    """steps between two calls of the callback (the periodic greedy test)."""
    update_rule: str = "q-learning"
    """the TD target: "q-learning" (max over the next actions), "sarsa" (the next action
    taken), "expected-sarsa" (the expectation under the epsilon-greedy policy) or "double-q"
    (two tables, each evaluating the other's argmax)."""

    def __post_init__(self) -> None:
        set_field = object.__setattr__  # frozen: store numpy scalars as Python numbers
        set_field(self, "alpha", _checked_rate("alpha", self.alpha, low_open=True))
        set_field(self, "epsilon", _checked_rate("epsilon", self.epsilon, low_open=False))
        set_field(self, "gamma", check_real("gamma", self.gamma, 0.0, 1.0))
        set_field(self, "n_steps", check_int("n_steps", self.n_steps, 1, MAX_STEPS))
        set_field(
            self, "callback_freq", check_int("callback_freq", self.callback_freq, 1, MAX_STEPS)
        )
        set_field(self, "random_ties", check_bool("random_ties", self.random_ties))
        set_field(
            self,
            "truncation_is_terminal",
            check_bool("truncation_is_terminal", self.truncation_is_terminal),
        )
        check_choice("update_rule", self.update_rule, UPDATE_RULES)

    def alpha_at(self, step: int) -> float:
        """The learning rate of step ``step``: ``alpha``, or ``alpha(step)`` for a schedule."""
        return self.alpha if isinstance(self.alpha, float) else self.alpha(step)

    def epsilon_at(self, step: int) -> float:
        """The exploration rate of step ``step``: ``epsilon``, or ``epsilon(step)`` for a
        schedule."""
        return self.epsilon if isinstance(self.epsilon, float) else self.epsilon(step)

    def to_dict(self) -> dict:
        data = dataclasses.asdict(self)
        return {**data, "alpha": rate_to_dict(self.alpha), "epsilon": rate_to_dict(self.epsilon)}

    @classmethod
    def from_dict(cls, data) -> QLearningConfig:
        data = dict(check_fields(cls, data, "learning"))
        for name in ("alpha", "epsilon"):
            if name in data:
                data[name] = rate_from_dict(name, data[name])
        return cls(**data)


def _checked_rate(name: str, rate, low_open: bool) -> float | Schedule:
    """``rate`` (alpha's or epsilon's) checked: a number in [0, 1] (``(0, 1]`` if
    ``low_open``), returned as a float, or a schedule whose floor lies there."""
    if isinstance(rate, Schedule):
        check_real(f"{name} floor", rate.floor, 0.0, 1.0, low_open=low_open)
        return rate
    kinds = ", ".join(schedule.__name__ for schedule in SCHEDULES.values())
    expected = f"a real number or a schedule ({kinds})"
    return check_real(name, rate, 0.0, 1.0, low_open=low_open, expected=expected)


TEST_KINDS = ("exact", "episodes", "blog")
ENGINES = ("scalar", "compiled")


@dataclass(frozen=True)
class CheckpointTest:
    """The periodic greedy test that picks the best checkpoint (see :mod:`tabq.evaluation`)."""

    kind: str | None = "exact"
    """"exact" (policy evaluation on P), "episodes" (whole greedy episodes), "blog" (greedy
    steps, the blog's protocol), or None for no test (the final Q-table is kept)."""
    length: int = 1_000
    """episodes per test for "episodes", steps per test for "blog"."""

    def __post_init__(self) -> None:
        check_choice("test kind", self.kind, (*TEST_KINDS, None))
        length = check_int("test length", self.length, 1, MAX_TEST_LENGTH)
        object.__setattr__(self, "length", length)  # frozen: a numpy int becomes a Python int

    @classmethod
    def from_dict(cls, data) -> CheckpointTest:
        return cls(**check_fields(cls, data, "test"))


@dataclass(frozen=True)
class Preset:
    """A named, reproducible training configuration."""

    name: str
    description: str
    env: EnvConfig
    learning: QLearningConfig
    test: CheckpointTest = field(default_factory=CheckpointTest)
    engine: str = "scalar"
    """"scalar" (the tutorial's loop on gymnasium's env) or "compiled" (the same loop,
    compiled: :mod:`tabq.engine`)."""
    n_envs: int = 1
    """envs per run on the compiled engine, stepped in turn."""

    def __post_init__(self) -> None:
        for name in ("name", "description"):
            value = getattr(self, name)
            if not isinstance(value, str):
                raise TypeError(f"preset {name} must be a string, got {type(value).__name__}")
            if len(value) > 1_000:
                raise ValueError(
                    f"preset {name} must be at most 1000 characters, got {len(value):,}"
                )
        for name, cls in (
            ("env", EnvConfig),
            ("learning", QLearningConfig),
            ("test", CheckpointTest),
        ):
            check_instance(f"preset {name}", getattr(self, name), cls)
        check_choice("engine", self.engine, ENGINES)
        object.__setattr__(self, "n_envs", check_int("n_envs", self.n_envs, 1, MAX_ENVS))
        if self.engine == "scalar" and self.n_envs != 1:
            raise ValueError(f"the scalar engine runs one env, got n_envs={self.n_envs}")

    def to_dict(self) -> dict:
        """The preset as JSON-ready data (see :meth:`from_dict`)."""
        return {
            **dataclasses.asdict(self),
            "env": self.env.to_dict(),
            "learning": self.learning.to_dict(),
        }

    @classmethod
    def from_dict(cls, data) -> Preset:
        """The inverse of :meth:`to_dict`, checking every field on the way.

        Raises:
            TypeError, ValueError: for a missing or unknown field or a bad value.
        """
        data = dict(check_fields(cls, data, "preset"))
        missing = [name for name in ("name", "description", "env", "learning") if name not in data]
        if missing:
            raise ValueError(f"preset lacks {', '.join(missing)}")
        data["env"] = EnvConfig.from_dict(data["env"])
        data["learning"] = QLearningConfig.from_dict(data["learning"])
        if "test" in data:
            data["test"] = CheckpointTest.from_dict(data["test"])
        return cls(**data)
