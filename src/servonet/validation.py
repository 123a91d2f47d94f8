"""Range checks for config schemas, called from their ``__post_init__``.

``OmegaConf.to_object`` (and :func:`servonet.config_utils.as_schema`) build the schema
dataclasses, so a value out of range fails there, before anything moves, with a
:class:`~servonet.errors.ConfigError` naming the schema field, the value and the
allowed range::

    @dataclass
    class SafetyConfig:
        speed_limit_fraction: float = 1.0

        def __post_init__(self) -> None:
            check_range(self, "speed_limit_fraction", 0.0, 1.0, lo_open=True)
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

from servonet.errors import ConfigError

__all__ = [
    "check_choice",
    "check_colours",
    "check_each_choice",
    "check_each_in_range",
    "check_interval",
    "check_length",
    "check_range",
]


def _interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    return f"{left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}{right}"


def _inside(value: float, lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> bool:
    if not math.isfinite(value):
        return False
    if lo is not None and (value < lo or (lo_open and value == lo)):
        return False
    return not (hi is not None and (value > hi or (hi_open and value == hi)))


def _field(owner: Any, name: str) -> str:
    return f"{type(owner).__name__}.{name}"


def check_range(
    owner: Any,
    name: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    allow_none: bool = False,
) -> None:
    """Raises unless ``owner.name`` is a finite number inside ``[lo, hi]``.

    Args:
        owner: the schema instance.
        name: its field.
        lo: lower bound (None: unbounded below).
        hi: upper bound (None: unbounded above).
        lo_open: exclude ``lo`` itself.
        hi_open: exclude ``hi`` itself.
        allow_none: None is accepted (an optional setting left unset).

    Raises:
        ConfigError: naming ``Schema.field``, the value and the interval.
    """
    value = getattr(owner, name)
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{_field(owner, name)}={value!r} must be a number in {_interval(lo, hi, lo_open, hi_open)}")
    if not _inside(float(value), lo, hi, lo_open, hi_open):
        raise ConfigError(
            f"{_field(owner, name)}={value!r} is out of range: must be in {_interval(lo, hi, lo_open, hi_open)}"
        )


def check_each_in_range(
    owner: Any,
    name: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> None:
    """Raises unless every entry of the sequence ``owner.name`` lies inside ``[lo, hi]``.

    Raises:
        ConfigError: naming ``Schema.field[i]``, the value and the interval.
    """
    values: Iterable[Any] = getattr(owner, name)
    for i, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not _inside(float(v), lo, hi, lo_open, hi_open):
            raise ConfigError(
                f"{_field(owner, name)}[{i}]={v!r} is out of range: must be in {_interval(lo, hi, lo_open, hi_open)}"
            )


def check_choice(owner: Any, name: str, choices: Sequence[Any]) -> None:
    """Raises unless ``owner.name`` is one of ``choices``.

    Raises:
        ConfigError: naming the field, the value and the choices.
    """
    value = getattr(owner, name)
    if value not in choices:
        raise ConfigError(f"{_field(owner, name)}={value!r} is not one of {list(choices)}")


def check_length(owner: Any, name: str, length: int) -> None:
    """Raises unless the sequence ``owner.name`` has exactly ``length`` entries.

    Raises:
        ConfigError: naming the field, its length and the one expected.
    """
    value = getattr(owner, name)
    if len(value) != length:
        raise ConfigError(f"{_field(owner, name)} has {len(value)} values {list(value)}; expected {length}")


def check_interval(owner: Any, name: str, lo: float | None = None, hi: float | None = None) -> None:
    """Raises unless ``owner.name`` is a ``[low, high]`` pair inside ``[lo, hi]`` with ``low <= high``.

    Raises:
        ConfigError: naming the field, the pair and what is wrong with it.
    """
    check_length(owner, name, 2)
    check_each_in_range(owner, name, lo, hi)
    low, high = getattr(owner, name)
    if low > high:
        raise ConfigError(
            f"{_field(owner, name)}={list(getattr(owner, name))}: the low end {low!r} exceeds the high end"
        )


def check_each_choice(owner: Any, name: str, choices: Sequence[Any]) -> None:
    """Raises unless ``owner.name`` is a non-empty sequence whose every entry is one of ``choices``.

    Raises:
        ConfigError: naming ``Schema.field[i]``, the entry and the choices (or the empty list).
    """
    values = list(getattr(owner, name))
    if not values:
        raise ConfigError(f"{_field(owner, name)} is empty; give at least one of {list(choices)}")
    for i, v in enumerate(values):
        if v not in choices:
            raise ConfigError(f"{_field(owner, name)}[{i}]={v!r} is not one of {list(choices)}")


def check_colours(owner: Any, name: str) -> None:
    """Raises unless ``owner.name`` is a non-empty list of ``[r, g, b]`` colours, each channel in [0, 1].

    Raises:
        ConfigError: naming ``Schema.field[i]`` and the colour (or the empty list).
    """
    colours = list(getattr(owner, name))
    if not colours:
        raise ConfigError(f"{_field(owner, name)} is empty; give at least one [r, g, b] in [0, 1]")
    for i, rgb in enumerate(colours):
        if len(rgb) != 3 or not all(0.0 <= float(c) <= 1.0 for c in rgb):
            raise ConfigError(f"{_field(owner, name)}[{i}]={list(rgb)} must be [r, g, b] with each in [0, 1]")
