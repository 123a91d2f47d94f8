"""One varied world drawn from a seed: :func:`draw_variation` -> :class:`Variation`.

Each factor of ``world.randomize`` (:mod:`servonet.sim.variation_config`) draws
from its own generator, seeded by ``(seed, factor name)``: the same seed gives
the same world, and switching one factor on or off leaves the others' draws as
they were (the light of seed 7 is the same alone and with everything else on).
Nothing here touches MuJoCo: :class:`servonet.sim.appearance.Appearance` applies
the world part, :class:`servonet.sim.camera.SimCamera` the sensor and latency.
"""

from __future__ import annotations

import functools
import math
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from servonet.errors import ConfigError
from servonet.sim.variation_config import (
    FACTORS,
    CameraVariation,
    ClutterVariation,
    DieVariation,
    LatencyVariation,
    LightVariation,
    MountVariation,
    RandomizeConfig,
    TableVariation,
)

__all__ = [
    "CameraDraw",
    "ClutterDraw",
    "ClutterObject",
    "DieDraw",
    "LatencyDraw",
    "LightDraw",
    "MountDraw",
    "TableDraw",
    "Variation",
    "draw_variation",
    "factor_rng",
]


@dataclass(frozen=True)
class DieDraw:
    """yaw_deg: added to every placement; size_scale, tint (3,), pip_spacing_scale, pip_grey."""

    yaw_deg: float
    size_scale: float
    tint: tuple[float, float, float]
    pip_spacing_scale: float
    pip_grey: float


@dataclass(frozen=True)
class LightDraw:
    """Factors on the room and LED lights, white balance (3,), overhead tilt/azimuth (deg), LED fall-off."""

    intensity: float
    colour: tuple[float, float, float]
    direction_tilt_deg: float
    direction_azimuth_deg: float
    led_intensity: float
    led_exponent: float
    led_attenuation_quadratic: float


@dataclass(frozen=True)
class TableDraw:
    """texture: index of the world's table texture; rgb: tint; shift_mm (2,); rotation_deg about z."""

    texture: int
    rgb: tuple[float, float, float]
    shift_mm: tuple[float, float]
    rotation_deg: float


@dataclass(frozen=True)
class CameraDraw:
    """The sensor: blur sigma (px), gain, noise std (grey levels), MJPEG quality."""

    blur_sigma_px: float
    gain: float
    noise_std: float
    jpeg_quality: int


@dataclass(frozen=True)
class LatencyDraw:
    """periods: delivery delay in camera periods; period_s: 1 / fps; phase_s: first capture after the draw, s."""

    periods: int
    period_s: float
    phase_s: float


@dataclass(frozen=True)
class MountDraw:
    """Tilt of the optical axis (deg) towards ``tilt_axis_deg`` (0 = image x axis), lens offset (3,) mm, tool frame."""

    tilt_deg: float
    tilt_axis_deg: float
    offset_mm: tuple[float, float, float]


@dataclass(frozen=True)
class ClutterObject:
    """One distractor object on the table.

    Shape, centre offset from the die (2,) mm, yaw deg, footprint radius and height mm,
    box aspect (short/long side), rgb.
    """

    shape: str
    offset_mm: tuple[float, float]
    yaw_deg: float
    radius_mm: float
    height_mm: float
    aspect: float
    rgb: tuple[float, float, float]


@dataclass(frozen=True)
class ClutterDraw:
    """The distractor objects (0-2)."""

    objects: tuple[ClutterObject, ...]


@dataclass(frozen=True)
class Variation:
    """One drawn world; a factor that is off is None (nominal).

    Attributes:
        seed: the seed it was drawn from (also seeds the camera's per-frame noise).
    """

    seed: int
    die: DieDraw | None = None
    light: LightDraw | None = None
    table: TableDraw | None = None
    camera: CameraDraw | None = None
    latency: LatencyDraw | None = None
    mount: MountDraw | None = None
    clutter: ClutterDraw | None = None

    def factors(self) -> tuple[str, ...]:
        """The factors drawn (not nominal), in :data:`FACTORS` order."""
        return tuple(f for f in FACTORS if getattr(self, f) is not None)

    def as_dict(self) -> dict:
        """Plain JSON-able dict (lists, floats, ints; None for nominal factors)."""
        return asdict(self)


def factor_rng(seed: int, factor: str) -> np.random.Generator:
    """The generator of one factor of the world of ``seed``."""
    if int(seed) < 0:
        raise ConfigError(f"variation seed must be >= 0, got {seed}")
    return np.random.default_rng([int(seed), zlib.crc32(factor.encode())])


def _uniform(rng: np.random.Generator, pair: Sequence[float]) -> float:
    return float(rng.uniform(float(pair[0]), float(pair[1])))


def _integer(rng: np.random.Generator, pair: Sequence[int]) -> int:
    return int(rng.integers(int(pair[0]), int(pair[1]) + 1))


def _triple(values: Iterable[float]) -> tuple[float, float, float]:
    a, b, c = (float(v) for v in values)
    return (a, b, c)


def _die(cfg: DieVariation, rng: np.random.Generator) -> DieDraw:
    return DieDraw(
        yaw_deg=_uniform(rng, cfg.yaw_deg),
        size_scale=_uniform(rng, cfg.size_scale),
        tint=_triple(1.0 + rng.uniform(-cfg.tint_jitter, cfg.tint_jitter, 3)),
        pip_spacing_scale=_uniform(rng, cfg.pip_spacing_scale),
        pip_grey=_uniform(rng, cfg.pip_grey),
    )


def _light(cfg: LightVariation, rng: np.random.Generator) -> LightDraw:
    return LightDraw(
        intensity=_uniform(rng, cfg.intensity),
        colour=_triple(1.0 + rng.uniform(-cfg.colour_jitter, cfg.colour_jitter, 3)),
        direction_tilt_deg=float(rng.uniform(0.0, cfg.direction_deg)),
        direction_azimuth_deg=float(rng.uniform(0.0, 360.0)),
        led_intensity=_uniform(rng, cfg.led_intensity),
        led_exponent=_uniform(rng, cfg.led_exponent),
        led_attenuation_quadratic=_uniform(rng, cfg.led_attenuation_quadratic),
    )


def _hsv_to_rgb(h_deg: float, s: float, v: float) -> tuple[float, float, float]:
    h = (h_deg % 360.0) / 60.0
    c = v * s
    x = c * (1.0 - abs(h % 2.0 - 1.0))
    r, g, b = [(c, x, 0), (x, c, 0), (0, c, x), (0, x, c), (x, 0, c), (c, 0, x)][int(h) % 6]
    m = v - c
    return (r + m, g + m, b + m)


def _table(cfg: TableVariation, rng: np.random.Generator) -> TableDraw:
    rgb = _hsv_to_rgb(_uniform(rng, cfg.hue_deg), _uniform(rng, cfg.saturation), _uniform(rng, cfg.value))
    return TableDraw(
        texture=int(rng.integers(cfg.textures)),
        rgb=_triple(rgb),
        shift_mm=(float(rng.uniform(-cfg.shift_mm, cfg.shift_mm)), float(rng.uniform(-cfg.shift_mm, cfg.shift_mm))),
        rotation_deg=float(rng.uniform(0.0, 360.0)),
    )


def _camera(cfg: CameraVariation, rng: np.random.Generator) -> CameraDraw:
    return CameraDraw(
        blur_sigma_px=_uniform(rng, cfg.blur_sigma_px),
        gain=_uniform(rng, cfg.gain),
        noise_std=_uniform(rng, cfg.noise_std),
        jpeg_quality=_integer(rng, cfg.jpeg_quality),
    )


def _latency(cfg: LatencyVariation, rng: np.random.Generator) -> LatencyDraw:
    period = 1.0 / float(cfg.fps)
    return LatencyDraw(periods=_integer(rng, cfg.periods), period_s=period, phase_s=float(rng.uniform(0.0, period)))


def _mount(cfg: MountVariation, rng: np.random.Generator) -> MountDraw:
    return MountDraw(
        tilt_deg=float(rng.uniform(0.0, cfg.tilt_deg)),
        tilt_axis_deg=float(rng.uniform(0.0, 360.0)),
        offset_mm=_triple(rng.uniform(-cfg.offset_mm, cfg.offset_mm, 3)),
    )


_PLACEMENT_TRIES = 50


def _clutter(cfg: ClutterVariation, rng: np.random.Generator, die_radius_mm: float) -> ClutterDraw:
    objects: list[ClutterObject] = []
    for _ in range(_integer(rng, cfg.count)):
        radius = _uniform(rng, cfg.radius_mm)
        nearest = die_radius_mm + cfg.clearance_mm + radius
        for _ in range(_PLACEMENT_TRIES):  # away from the die, and from the objects already placed
            distance = max(_uniform(rng, cfg.distance_mm), nearest)
            angle = float(rng.uniform(0.0, 2.0 * math.pi))
            offset = (distance * math.cos(angle), distance * math.sin(angle))
            if all(math.dist(offset, o.offset_mm) > radius + o.radius_mm + cfg.clearance_mm for o in objects):
                break
        else:
            continue  # no room left for this one
        objects.append(
            ClutterObject(
                shape=str(cfg.shapes[int(rng.integers(len(cfg.shapes)))]),
                offset_mm=offset,
                yaw_deg=float(rng.uniform(0.0, 360.0)),
                radius_mm=radius,
                height_mm=_uniform(rng, cfg.height_mm),
                aspect=float(rng.uniform(0.3, 1.0)),
                rgb=_triple(cfg.colours[int(rng.integers(len(cfg.colours)))]),
            )
        )
    return ClutterDraw(objects=tuple(objects))


def draw_variation(cfg: RandomizeConfig, seed: int, die_size_mm: float = 16.0) -> Variation:
    """The world of ``seed``: every enabled factor drawn from its own generator.

    Args:
        cfg: ``world.randomize``.
        seed: non-negative integer (a trajectory's ``world_seed``, a placement's ``seed``).
        die_size_mm: nominal die edge, mm (the clutter keeps its clearance from the largest die drawn).

    Returns:
        The :class:`Variation` (nominal factors are None).
    """
    drawn: dict = {}
    die_radius = die_size_mm * math.sqrt(0.5) * (float(cfg.die.size_scale[1]) if cfg.die.enabled else 1.0)
    makers: dict[str, Callable[[Any, np.random.Generator], Any]] = {
        "die": _die,
        "light": _light,
        "table": _table,
        "camera": _camera,
        "latency": _latency,
        "mount": _mount,
        "clutter": functools.partial(_clutter, die_radius_mm=die_radius),
    }
    for factor in cfg.enabled_factors():
        drawn[factor] = makers[factor](getattr(cfg, factor), factor_rng(seed, factor))
    return Variation(seed=int(seed), **drawn)
