"""What an env declares about itself: observation fields, log columns, parameters, its context.

A :class:`~contactgym.envs.base.ContactEnv` subclass lists

- ``observation_fields``: one :class:`Field` per entry of its ``Dict`` observation (key, size,
  bounds, unit, meaning). ``_observe`` returns the values by key; the base packs them into one
  float64 buffer in the space's key order, so no env packs by position.
- ``log_columns``: one :class:`Column` per quantity its :class:`EpisodeLog` keeps per control
  step (name, shape, unit, meaning); metrics and report plots read the log by column name.
- ``params`` and ``reset_options``: one :class:`Param` per constructor argument and per reset
  option (name, kind, range, unit, meaning). :func:`check_params` validates both with the same
  messages.
- a :class:`ControllerContext` subclass: the typed, documented record of what a baseline may
  know (never the true unknown environment parameters).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import chain
from operator import itemgetter
from typing import Any

import numpy as np

__all__ = [
    "Column",
    "ControllerContext",
    "EpisodeLog",
    "Field",
    "Param",
    "Params",
    "check_params",
    "field_table",
]


# --------------------------------------------------------------------------- observations
@dataclass(frozen=True)
class Field:
    """One entry of a Dict observation: a 1-D float64 Box of ``size`` values.

    ``low``/``high`` are numbers, sequences of ``size`` numbers, or callables ``f(env)`` for
    bounds that depend on the constructor arguments (evaluated once, after ``_setup``).
    """

    key: str
    size: int
    unit: str
    doc: str
    low: Any = -math.inf
    high: Any = math.inf

    def bounds(self, env) -> tuple[np.ndarray, np.ndarray]:
        low = self.low(env) if callable(self.low) else self.low
        high = self.high(env) if callable(self.high) else self.high
        shape = (self.size,)
        return (
            np.broadcast_to(np.asarray(low, np.float64), shape).copy(),
            np.broadcast_to(np.asarray(high, np.float64), shape).copy(),
        )


def field_table(fields) -> str:
    """The markdown table of an env's observation fields (key, shape, unit, meaning)."""
    rows = ["| key | shape | unit | meaning |", "|---|---|---|---|"]
    rows += [f"| ``{f.key}`` | ({f.size},) | {f.unit} | {f.doc} |" for f in fields]
    return "\n".join(rows)


# ------------------------------------------------------------------------------- the log
@dataclass(frozen=True)
class Column:
    """One quantity an :class:`EpisodeLog` records per control step: ``shape`` per row."""

    name: str
    shape: tuple = ()
    unit: str = ""
    doc: str = ""
    dtype: Any = float


class EpisodeLog:
    """Rows of named values, one per control step, turned into arrays by column on demand.

    ``append(**values)`` is the per-step call (it stores the keyword dict as it is, so it costs
    one call); :meth:`arrays` checks every row against the declared columns and returns
    ``{name: (N, *shape) array}``, empty arrays of the right shape for an empty log.
    """

    def __init__(self, columns):
        self.columns = tuple(columns)
        self._names = frozenset(c.name for c in self.columns)
        if len(self._names) != len(self.columns):
            raise ValueError("EpisodeLog columns must have distinct names")
        self.rows: list[dict] = []
        self._cache = None

    def clear(self) -> None:
        self.rows = []
        self._cache = None

    def append(self, **values) -> None:
        self.rows.append(values)

    def __len__(self) -> int:
        return len(self.rows)

    def arrays(self) -> dict:
        rows = self.rows
        if self._cache is not None and self._cache[0] == len(rows) and self._cache[1] is rows:
            return dict(self._cache[2])
        names = self._names
        for i, row in enumerate(rows):
            if row.keys() != names:
                missing, extra = sorted(names - row.keys()), sorted(row.keys() - names)
                raise ValueError(
                    f"episode log row {i} does not match the declared columns: "
                    f"missing {missing}, undeclared {extra}"
                )
        n = len(rows)
        out = {c.name: _column(rows, c, n) for c in self.columns}
        self._cache = (n, rows, out)
        return dict(out)


def _column(rows: list, column: Column, n: int) -> np.ndarray:
    """One column of the rows as an (n, *shape) array (``np.fromiter`` over the values, taken
    from the rows by ``itemgetter`` in C: several times faster than ``np.array`` of a list of
    tuples, and the same array)."""
    name, shape = column.name, column.shape
    size = math.prod(shape)
    try:
        if size == 1 and not shape:
            flat = np.fromiter(map(itemgetter(name), rows), dtype=column.dtype, count=n)
        else:
            values = chain.from_iterable(map(itemgetter(name), rows))
            flat = np.fromiter(values, dtype=column.dtype, count=n * size)
    except (TypeError, ValueError):  # rows whose entries are not plain numbers of that size
        flat = np.array([r[name] for r in rows], dtype=column.dtype)
    return flat.reshape((n, *shape))


# -------------------------------------------------------------------------- parameters
_KINDS = ("float", "int", "bool", "str", "vector", "any")


@dataclass(frozen=True)
class Param:
    """One constructor argument or reset option.

    kind:
        ``"float"``/``"int"``: a finite number in [``low``, ``high``] (``open_low``/
        ``open_high`` exclude the ends); ``"bool"``; ``"str"`` (one of ``choices`` when given,
        which also works for other kinds); ``"vector"``: ``size`` finite floats within the range,
        a scalar broadcast when ``broadcast``; ``"any"``: anything ``check`` accepts.
    optional: None is a valid value (it means "not set": the doc says what happens then).
    check: an extra ``f(value) -> value`` after the kind's own check; it raises ``ValueError``
        with a sentence that is appended to the standard message.
    """

    name: str
    default: Any = None
    kind: str = "float"
    low: float | None = None
    high: float | None = None
    unit: str = ""
    doc: str = ""
    open_low: bool = False
    open_high: bool = False
    size: int | None = None
    broadcast: bool = False
    choices: tuple | None = None
    optional: bool = False
    check: Callable | None = None

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"Param {self.name!r}: kind must be one of {_KINDS}")

    def describe(self) -> str:
        """The accepted values in words, as the error messages say them."""
        if self.choices is not None:
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        elif self.kind == "bool":
            text = "a bool"
        elif self.kind == "str":
            text = "a string"
        elif self.kind == "any":
            text = self.doc or "a valid value"
        else:
            what = {"float": "a number", "int": "an integer"}.get(
                self.kind, f"a {self.size}-vector" + (" or a number" if self.broadcast else "")
            )
            text = what + self._range()
        if self.optional:
            text += " or None"
        return text

    def _range(self) -> str:
        if self.low is None and self.high is None:
            return " (finite)"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if self.open_low or self.low is None else "["
        right = ")" if self.open_high or self.high is None else "]"
        unit = f" {self.unit}" if self.unit else ""
        return f" in {left}{lo}, {hi}{right}{unit}"

    def _in_range(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        if self.low is not None and (v < self.low or (self.open_low and v == self.low)):
            return False
        if self.high is not None and (v > self.high or (self.open_high and v == self.high)):
            return False
        return True

    def validate(self, value, where: str = "argument"):
        """``value`` normalised (float, int, bool, str, float64 array) or ``ValueError``."""

        def bad(extra: str = ""):
            return ValueError(
                f"{where} {self.name!r} must be {self.describe()}, got {value!r}"
                + (f": {extra}" if extra else "")
            )

        if value is None:
            if self.optional:
                return None
            raise bad()
        kind = self.kind
        if kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise bad()
            out = bool(value)
        elif kind == "str":
            if not isinstance(value, str):
                raise bad()
            out = value
        elif kind in ("float", "int"):
            if isinstance(value, (bool, np.bool_)) or not isinstance(
                value, (int, float, np.number)
            ):
                raise bad()
            if kind == "int":
                if isinstance(value, float) and not float(value).is_integer():
                    raise bad()
                if not math.isfinite(float(value)):
                    raise bad()
                out = int(value)
            else:
                out = float(value)
            if not self._in_range(float(out)):
                raise bad()
        elif kind == "vector":
            try:
                arr = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                raise bad() from None
            if arr.ndim == 0 and self.broadcast:
                arr = np.full(self.size, float(arr))
            if arr.shape != (self.size,):
                raise bad()
            if not all(self._in_range(float(v)) for v in arr):
                raise bad()
            out = arr.copy()
        else:
            out = value
        if self.choices is not None and out not in self.choices:
            raise bad()
        if self.check is not None:
            try:
                out = self.check(out)
            except ValueError as err:
                raise bad(str(err)) from None
        return out


class Params:
    """The validated constructor arguments of an env, read as attributes (read-only)."""

    __slots__ = ("_values",)

    def __init__(self, values: dict):
        object.__setattr__(self, "_values", dict(values))

    def __getattr__(self, name):
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"no parameter {name!r}") from None

    def __setattr__(self, name, value):
        raise AttributeError("env parameters are read-only; make a new env to change them")

    def __getitem__(self, name):
        return self._values[name]

    def __contains__(self, name) -> bool:
        return name in self._values

    def asdict(self) -> dict:
        return dict(self._values)

    def __repr__(self) -> str:
        return f"Params({self._values!r})"


def check_params(schema: dict, values, where: str, *, fill_defaults: bool) -> dict:
    """``values`` validated against ``schema`` (name -> :class:`Param`): unknown names raise
    ``ValueError`` listing the valid ones; with ``fill_defaults`` the missing names get their
    defaults (constructor arguments), otherwise they stay absent (reset options: absent means
    "draw it" or "keep the constructor's")."""
    if values is None:
        values = {}
    if not isinstance(values, dict):
        raise ValueError(f"{where}s must be a dict, got {type(values).__name__}")
    unknown = set(values) - set(schema)
    if unknown:
        raise ValueError(f"unknown {where}s {sorted(unknown)}; valid: {sorted(schema)}")
    out = {}
    for name, param in schema.items():
        if name in values:
            out[name] = param.validate(values[name], where)
        elif fill_defaults:
            default = param.default
            out[name] = default.copy() if isinstance(default, np.ndarray) else default
    return out


# -------------------------------------------------------------------------- the context
@dataclass(frozen=True)
class ControllerContext:
    """What a baseline may know about the task at ``reset``: the control period, the action
    scaling and the nominal conditions. Each env extends it with its robot model(s) and known
    task quantities, never the true unknown environment parameters (surface, stiffness, the
    conditions drawn for the episode, sampled noise)."""

    #: control period (s)
    dt: float
    #: joint torque (or actuator force) that an action of 1 commands, per joint
    torque_limit: np.ndarray
    #: the conditions a designer knows (``env.nominal_conditions``: a sensor's rated noise, the
    #: encoder resolution, the nominal friction), None for an env without conditions
    conditions: Params | None = field(default=None, kw_only=True)
