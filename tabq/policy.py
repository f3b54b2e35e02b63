"""Action selection: greedy with uniform random tie-breaking, epsilon-greedy, epsilon schedules.

:func:`greedy_action` chooses from one row of Q-values; the compiled engine makes the same
choice from the same random keys (see :mod:`tabq.kernels`).

A rate (epsilon, or alpha) is a constant float or a :class:`Schedule`. A schedule is one
object in three forms: called at a step (the tutorial's loop), as data (:meth:`Schedule.to_dict`,
a run file's JSON) and compiled (:meth:`Schedule.compiled`, the tuple the compiled loop reads);
:func:`compiled_rate`, :func:`rate_to_dict` and :func:`rate_from_dict` take a constant too.
"""

from __future__ import annotations

import dataclasses
import math
import operator
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tabq.checks import check_bool, check_choice, check_fields, check_int, check_real

__all__ = [
    "SCHEDULES",
    "ExponentialDecay",
    "LinearDecay",
    "Schedule",
    "compiled_rate",
    "greedy_action",
    "rate_from_dict",
    "rate_to_dict",
]


def greedy_action(
    q_values: np.ndarray,
    rng: np.random.Generator | np.ndarray,
    random_ties: bool = True,
    n_valid: int | None = None,
) -> np.intp:
    """A maximizer of the Q-values, chosen uniformly at random among ties.

    ``np.argmax`` returns the *first* maximizer, so on an all-zero Q-table it always picks
    action 0 (LEFT in FrozenLake) and the agent never discovers the rest. Here every tied
    action is equally likely::

        a = argmax_a Q(s, a),   ties broken uniformly at random

    It checks shapes only: it runs every step of the scalar loop, so the values that feed it
    are checked at the public boundary, once (:func:`tabq.checks.check_q_table` in
    :func:`tabq.greedy_returns`, :class:`tabq.BlogTest`, :func:`tabq.record_gif`) or as an
    env returns them (:func:`tabq.q_learning` refuses a reward that is not a finite real
    number); given NaN, strings or objects directly, it answers nonsense or fails deep inside.

    >>> rng = np.random.default_rng(0)
    >>> sorted({int(greedy_action(np.zeros(4), rng)) for _ in range(100)})
    [0, 1, 2, 3]
    >>> int(greedy_action(np.array([0.1, 0.7, 0.2]), rng))
    1

    Args:
        q_values: the Q-values of one state, shape ``(n_actions,)``.
        rng: the generator that breaks ties (it draws ``n_actions`` keys), or the uniform
            random keys themselves (among tied actions the one with the largest key wins).
        random_ties: False gives ``np.argmax``'s choice, the first tied action (kept to
            measure what random tie-breaking is worth).
        n_valid: if given, only actions ``0 .. n_valid - 1`` are candidates (the state's
            action set, :func:`tabq.toy_envs.action_counts`); the keys are still one per
            action, and the first ``n_valid`` of them are read.

    Returns:
        The chosen action's index.

    Raises:
        TypeError: if ``rng`` is neither a Generator nor an array, or ``random_ties`` is not
            a bool.
        ValueError: if ``q_values`` is not one non-empty row (a whole Q-table, say), or the
            keys are not one per action.
    """
    q_values = np.asarray(q_values)
    if q_values.ndim != 1 or q_values.size == 0:
        raise ValueError(
            f"q_values must be one state's Q-values, shape (n_actions,), got shape {q_values.shape}"
        )
    # the keys the scalar loop passes first: this runs every step, and each check costs
    if isinstance(rng, np.ndarray) and rng.shape == q_values.shape:
        random_keys = rng
    elif isinstance(rng, np.random.Generator):
        random_keys = rng.random(q_values.shape)
    elif isinstance(rng, np.ndarray):
        raise ValueError(
            f"expected one random key per action, shape {q_values.shape}, got {rng.shape}"
        )
    else:
        raise TypeError(
            f"rng must be a numpy Generator or an array of keys, got {type(rng).__name__}"
        )
    if n_valid is not None:
        n_valid = check_int("n_valid", n_valid, 1, q_values.size)
        q_values, random_keys = q_values[:n_valid], random_keys[:n_valid]
    if random_ties is not True and not check_bool("random_ties", random_ties):
        return np.argmax(q_values)
    # lexsort orders by its last key first (Q), then by the random key: the last position
    # holds the maximizer with the largest key, so each tied action wins with equal chance
    return np.lexsort((random_keys, q_values))[-1]


MAX_SCHEDULE_STEP = 2**63 - 1
"""The last step a schedule is defined at (the compiled engine counts steps in int64)."""


def _check_step(step) -> None:
    """A schedule is defined at the integer steps from 0 on (before 0, ``start * factor ** t``
    would exceed ``start``, and the linear one would rise above it). ``operator.index``, not
    :func:`tabq.checks.check_int`, because a schedule is called every step of the scalar loop
    and this costs a sixth as much (about 90 against 530 ns here); ``check_int`` then words
    the error."""
    try:
        index = operator.index(step)
    except TypeError:
        index = None
    if index is None or isinstance(step, bool) or not 0 <= index <= MAX_SCHEDULE_STEP:
        check_int("a schedule's step", step, 0, MAX_SCHEDULE_STEP)  # raises, with its message


def _first_step_at_floor(schedule, estimate: int) -> int:
    """The first step at which ``schedule`` returns its floor, found from ``estimate`` (the
    formula's answer in exact arithmetic) in the schedule's own floating-point arithmetic,
    which can put it steps either side: 10^15 of them for a floor near the smallest float,
    where a walk a step at a time never ended. A bracket around it doubles until it holds the
    step, then is halved down to it."""

    def at_floor(step: int) -> bool:
        return schedule(step) <= schedule.floor

    before, gap = estimate, 1  # a step before the floor's, or -1
    while before >= 0 and at_floor(before):
        before, gap = max(-1, before - gap), 2 * gap
    at, gap = estimate, 1  # a step at the floor
    while not at_floor(at):
        at, gap = min(MAX_SCHEDULE_STEP, at + gap), 2 * gap
    while at - before > 1:
        middle = (before + at) // 2
        before, at = (before, middle) if at_floor(middle) else (middle, at)
    return at


def _check_start_and_floor(schedule) -> None:
    start = check_real("schedule start", schedule.start, 0.0, 1.0)
    floor = check_real("schedule floor", schedule.floor, 0.0, 1.0)
    object.__setattr__(schedule, "start", start)  # frozen: store Python floats
    object.__setattr__(schedule, "floor", floor)
    if floor > start:
        raise ValueError(f"schedule floor must not exceed start, got floor {floor} > start {start}")


class Schedule:
    """What the schedules share: a rate that never rises, from ``start`` down to ``floor``,
    named by its ``kind`` in a config file and by its ``code`` in the compiled loop."""

    kind: ClassVar[str]
    """its name in a config file's ``{"kind": ..., fields}``."""
    code: ClassVar[int]
    """its code in the compiled form (:func:`tabq.kernels._scheduled` branches on it)."""
    start: float
    floor: float

    def to_dict(self) -> dict:
        """The schedule as JSON-ready data, its kind first: ``{"kind": ..., fields}``."""
        return {"kind": self.kind, **dataclasses.asdict(self)}

    def compiled(self) -> tuple[int, float, float, float, int]:
        """The schedule as the compiled loop reads it, ``(code, start, parameter, floor,
        floor_step)``: ``parameter`` its factor or its n_steps, ``floor_step`` the first step
        at its floor (:attr:`steps_to_floor`; the last step for one that never gets there)."""
        try:
            floor_step = self.steps_to_floor
        except ValueError:  # it never reaches its floor
            floor_step = MAX_SCHEDULE_STEP
        return self.code, self.start, float(self._parameter), self.floor, int(floor_step)


@dataclass(frozen=True)
class ExponentialDecay(Schedule):
    """A rate multiplied by ``factor`` each step, down to ``floor``: the exploration rate
    epsilon, or a decaying step size alpha::

        epsilon(t) = max(floor, start * factor ** t)

    The blog's schedule is the default: 1.0, times 0.99995 a step, down to 0.1, which it
    reaches after ln(0.1) / ln(0.99995) = 46,050 steps.

    >>> schedule = ExponentialDecay()
    >>> schedule(0), round(schedule(10_000), 4), schedule(100_000)
    (1.0, 0.6065, 0.1)
    >>> schedule.steps_to_floor
    46051
    """

    kind: ClassVar[str] = "exponential"
    code: ClassVar[int] = 0
    start: float = 1.0
    """epsilon at step 0."""
    factor: float = 0.99995
    """multiplier applied once per environment step, in (0, 1]."""
    floor: float = 0.1
    """the smallest epsilon the schedule returns."""

    def __post_init__(self) -> None:
        _check_start_and_floor(self)
        factor = check_real("schedule factor", self.factor, 0.0, 1.0, low_open=True)
        object.__setattr__(self, "factor", factor)

    def __call__(self, step: int) -> float:
        _check_step(step)
        return max(self.floor, self.start * self.factor**step)

    @property
    def steps_to_floor(self) -> int:
        """The first step at which epsilon equals the floor, ``ceil(ln(floor / start) /
        ln(factor))`` in exact arithmetic.

        Raises:
            ValueError: for a factor of 1 or a floor of 0, which it never reaches.
        """
        if self.floor >= self.start:
            return 0
        if self.factor == 1.0 or self.floor == 0.0:
            raise ValueError("this schedule never reaches its floor")
        estimate = math.ceil(math.log(self.floor / self.start) / math.log(self.factor))
        return _first_step_at_floor(self, estimate)

    @property
    def _parameter(self) -> float:
        return self.factor


@dataclass(frozen=True)
class LinearDecay(Schedule):
    """A rate falling linearly from ``start`` to ``floor`` over ``n_steps`` steps (epsilon, or
    a decaying step size alpha)::

        epsilon(t) = max(floor, start - (start - floor) * t / n_steps)

    >>> schedule = LinearDecay(start=1.0, floor=0.1, n_steps=1_000)
    >>> schedule(0), schedule(500), schedule(1_000), schedule(5_000)
    (1.0, 0.55, 0.1, 0.1)
    """

    kind: ClassVar[str] = "linear"
    code: ClassVar[int] = 1
    start: float = 1.0
    """epsilon at step 0."""
    floor: float = 0.1
    """epsilon from step ``n_steps`` on."""
    n_steps: int = 46_051
    """steps to reach the floor (the default: where the blog's exponential schedule does)."""

    def __post_init__(self) -> None:
        _check_start_and_floor(self)
        object.__setattr__(
            self, "n_steps", check_int("schedule n_steps", self.n_steps, 1, MAX_SCHEDULE_STEP)
        )

    def __call__(self, step: int) -> float:
        _check_step(step)
        return max(self.floor, self.start - (self.start - self.floor) * step / self.n_steps)

    @property
    def steps_to_floor(self) -> int:
        """The first step at which epsilon equals the floor, ``n_steps`` in exact arithmetic."""
        return _first_step_at_floor(self, self.n_steps)

    @property
    def _parameter(self) -> float:
        return self.n_steps


SCHEDULES = {schedule.kind: schedule for schedule in (ExponentialDecay, LinearDecay)}
"""Each schedule by the kind a config file names."""


def compiled_rate(rate: float | Schedule) -> tuple[int, float, float, float, int]:
    """A rate as the compiled loop reads it (:meth:`Schedule.compiled`); a constant ``x`` is
    a linear schedule at its floor ``x`` from step 0.

    >>> compiled_rate(0.1), compiled_rate(LinearDecay(1.0, 0.1, 1_000))
    ((1, 0.1, 1.0, 0.1, 0), (1, 1.0, 1000.0, 0.1, 1000))
    """
    if isinstance(rate, Schedule):
        return rate.compiled()
    return LinearDecay.code, rate, 1.0, rate, 0


def rate_to_dict(rate: float | Schedule) -> float | dict:
    """A rate as JSON-ready data: a constant as itself, a schedule as its
    :meth:`~Schedule.to_dict`."""
    return rate.to_dict() if isinstance(rate, Schedule) else rate


def rate_from_dict(name: str, data) -> float | Schedule:
    """The inverse of :func:`rate_to_dict`: a number stays itself (the config checks it), a
    ``{"kind": ..., fields}`` object becomes the schedule of that kind, checked.

    Raises:
        TypeError, ValueError: for an object without a known kind, or with a field that its
            schedule does not take.
    """
    if not isinstance(data, dict):
        return data
    fields = dict(data)
    if "kind" not in fields:
        raise ValueError(f"{name} needs a kind, one of {', '.join(SCHEDULES)}; it has none")
    kind = check_choice(f"{name} kind", fields.pop("kind"), tuple(SCHEDULES))
    return SCHEDULES[kind](**check_fields(SCHEDULES[kind], fields, kind))
