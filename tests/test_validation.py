"""servonet.validation: the range checks every schema's __post_init__ uses."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest
from omegaconf import OmegaConf

from servonet.errors import ConfigError
from servonet.validation import check_choice, check_each_in_range, check_length, check_range


@dataclass
class _Schema:
    fraction: float = 1.0
    limit: float | None = None
    mode: str = "a"
    speeds: list[float] = field(default_factory=lambda: [1.0, 2.0])

    def __post_init__(self) -> None:
        check_range(self, "fraction", 0.0, 1.0, lo_open=True)
        check_range(self, "limit", 0.0, None, allow_none=True)
        check_choice(self, "mode", ("a", "b"))
        check_each_in_range(self, "speeds", 0.0, 10.0)
        check_length(self, "speeds", 2)


@pytest.mark.parametrize("value", [1.0, 0.5, 1e-9])
def test_inside_the_interval_passes(value):
    assert _Schema(fraction=value).fraction == value


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fraction": 0.0}, r"_Schema.fraction=0.0 is out of range: must be in \(0, 1\]"),
        ({"fraction": 1.0000001}, r"_Schema.fraction=1.0000001 is out of range"),
        ({"fraction": float("nan")}, r"_Schema.fraction=nan is out of range"),
        ({"fraction": True}, r"_Schema.fraction=True must be a number"),
        ({"limit": -1.0}, r"_Schema.limit=-1.0 is out of range: must be in \[0, inf\)"),
        ({"mode": "c"}, r"_Schema.mode='c' is not one of \['a', 'b'\]"),
        ({"speeds": [1.0, 11.0]}, r"_Schema.speeds\[1\]=11.0 is out of range: must be in \[0, 10\]"),
        ({"speeds": [1.0]}, r"_Schema.speeds has 1 values \[1.0\]; expected 2"),
    ],
)
def test_outside_is_refused_naming_field_value_and_range(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        _Schema(**kwargs)


def test_omegaconf_to_object_raises_the_config_error_itself():
    node = OmegaConf.merge(OmegaConf.structured(_Schema), {"fraction": 5})
    with pytest.raises(ConfigError, match=r"_Schema.fraction=5.0 is out of range"):
        OmegaConf.to_object(node)


@dataclass
class _Pairs:
    window: list[float] = field(default_factory=lambda: [0.0, 1.0])
    shapes: list[str] = field(default_factory=lambda: ["box"])

    def __post_init__(self) -> None:
        from servonet.validation import check_each_choice, check_interval

        check_interval(self, "window", 0.0, 5.0)
        check_each_choice(self, "shapes", ("box", "sphere"))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"window": [2.0, 1.0]}, r"_Pairs.window=\[2.0, 1.0\]: the low end 2.0 exceeds the high end"),
        ({"window": [1.0, 6.0]}, r"_Pairs.window\[1\]=6.0 is out of range: must be in \[0, 5\]"),
        ({"window": [1.0]}, r"_Pairs.window has 1 values"),
        ({"shapes": []}, r"_Pairs.shapes is empty; give at least one of \['box', 'sphere'\]"),
        ({"shapes": ["box", "cone"]}, r"_Pairs.shapes\[1\]='cone' is not one of"),
    ],
)
def test_intervals_and_lists_of_choices(kwargs, message):
    assert _Pairs(window=[1.0, 1.0]).window == [1.0, 1.0]  # a point interval is allowed
    with pytest.raises(ConfigError, match=message):
        _Pairs(**kwargs)
