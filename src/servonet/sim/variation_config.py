"""Typed schema of the world's variation (``world.randomize`` in ``conf/world/sim.yaml``).

One node per factor, each with an ``enabled`` switch and its own ranges
(``[low, high]`` pairs are drawn uniformly). :func:`servonet.sim.variation.draw_variation`
turns a seed into one world; collection draws one per trajectory (the plan's
``world_seed``), evaluation one per episode (the placement's ``seed``), and a
rig opened with any factor on starts in the world of ``randomize.seed``.
Units are in the field names (mm, deg, px, grey levels 0-255, 1/m, 1/m^2).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cache

from servonet.validation import check_colours, check_each_choice, check_interval, check_range

__all__ = [
    "CLUTTER_SHAPES",
    "FACTORS",
    "TABLE_PATTERNS",
    "CameraVariation",
    "ClutterVariation",
    "DieVariation",
    "LatencyVariation",
    "LightVariation",
    "MountVariation",
    "RandomizeConfig",
    "TableVariation",
    "clutter_palette",
]

FACTORS = ("die", "light", "table", "camera", "latency", "mount", "clutter")
"""The variation factors, in the order they are drawn and reported."""

CLUTTER_SHAPES = ("box", "cylinder", "capsule", "sphere")
TABLE_PATTERNS = ("checker", "wood", "granite", "linen", "blotches", "flat")


@dataclass
class DieVariation:
    """The die: any yaw over its 90-degree symmetry, small size, colour and pip changes.

    Attributes:
        enabled: draw this factor.
        yaw_deg: ``[lo, hi]`` yaw added to every placement's yaw, deg.
        size_scale: ``[lo, hi]`` factor on the edge length (the pips move with the faces).
        tint_jitter: body colour factor ``1 +- tint_jitter`` per channel.
        pip_spacing_scale: ``[lo, hi]`` factor on the pip spacing.
        pip_grey: ``[lo, hi]`` grey level of the pips in [0, 1].
    """

    enabled: bool = False
    yaw_deg: list[float] = field(default_factory=lambda: [0.0, 90.0])
    size_scale: list[float] = field(default_factory=lambda: [0.95, 1.05])
    tint_jitter: float = 0.05
    pip_spacing_scale: list[float] = field(default_factory=lambda: [0.92, 1.06])
    pip_grey: list[float] = field(default_factory=lambda: [0.03, 0.25])

    def __post_init__(self) -> None:
        check_interval(self, "yaw_deg", -360.0, 360.0)
        check_interval(self, "size_scale", 0.8, 1.2)
        check_range(self, "tint_jitter", 0.0, 0.3)
        check_interval(self, "pip_spacing_scale", 0.8, 1.1)
        check_interval(self, "pip_grey", 0.0, 1.0)


@dataclass
class LightVariation:
    """The room light (overhead + headlight) and the endoscope's LED ring.

    Attributes:
        enabled: draw this factor.
        intensity: ``[lo, hi]`` factor on the overhead light and the headlight.
        colour_jitter: white balance: per-channel factor ``1 +- colour_jitter`` on every light.
        direction_deg: the overhead light's direction tilts from the nominal one by an
            angle uniform in [0, direction_deg], towards any azimuth, deg.
        led_intensity: ``[lo, hi]`` factor on the LED ring.
        led_exponent: ``[lo, hi]`` spot fall-off exponent of the LED ring (nominal 2).
        led_attenuation_quadratic: ``[lo, hi]`` distance fall-off ``1 / (1 + q d^2)`` of the
            LEDs, 1/m^2 (d = distance from the lens, m).
    """

    enabled: bool = False
    intensity: list[float] = field(default_factory=lambda: [0.6, 1.4])
    colour_jitter: float = 0.1
    direction_deg: float = 40.0
    led_intensity: list[float] = field(default_factory=lambda: [0.7, 1.2])
    led_exponent: list[float] = field(default_factory=lambda: [1.0, 10.0])
    led_attenuation_quadratic: list[float] = field(default_factory=lambda: [0.0, 20.0])

    def __post_init__(self) -> None:
        check_interval(self, "intensity", 0.0, 3.0)
        check_range(self, "colour_jitter", 0.0, 0.5)
        check_range(self, "direction_deg", 0.0, 80.0)
        check_interval(self, "led_intensity", 0.0, 3.0)
        check_interval(self, "led_exponent", 0.0, 128.0)
        check_interval(self, "led_attenuation_quadratic", 0.0, 1000.0)


@dataclass
class TableVariation:
    """The table top: several procedural textures, colours, specks and scratches.

    ``textures`` textures are made when the world is built (from ``randomize.seed``),
    cycling through ``patterns``, each with its own speck and scratch density drawn in
    the ranges below; every draw picks one, tints it and slides and turns the table
    under the scene, so the specks and scratches lie elsewhere each time.

    Attributes:
        enabled: draw this factor (and build the textures).
        patterns: base patterns (``checker``, ``wood``, ``granite``, ``linen``, ``blotches``, ``flat``).
        textures: how many textures to build.
        texture_px: texture resolution, px (square).
        texture_mm: table length one texture covers, mm.
        hue_deg: ``[lo, hi]`` tint hue, deg.
        saturation: ``[lo, hi]`` tint saturation in [0, 1].
        value: ``[lo, hi]`` tint brightness in [0, 1] (the die is white: keep it below ~0.7).
        specks_per_dm2: ``[lo, hi]`` specks per square decimetre (per texture).
        scratches_per_dm2: ``[lo, hi]`` scratches per square decimetre (per texture).
        shift_mm: the table slides up to this far along x and y, mm.
    """

    enabled: bool = False
    patterns: list[str] = field(default_factory=lambda: list(TABLE_PATTERNS))
    textures: int = 6
    texture_px: int = 1024
    texture_mm: float = 300.0
    hue_deg: list[float] = field(default_factory=lambda: [0.0, 360.0])
    saturation: list[float] = field(default_factory=lambda: [0.0, 0.5])
    value: list[float] = field(default_factory=lambda: [0.15, 0.6])
    specks_per_dm2: list[float] = field(default_factory=lambda: [0.0, 40.0])
    scratches_per_dm2: list[float] = field(default_factory=lambda: [0.0, 6.0])
    shift_mm: float = 100.0

    def __post_init__(self) -> None:
        check_each_choice(self, "patterns", TABLE_PATTERNS)
        check_range(self, "textures", 1, 32)
        check_range(self, "texture_px", 64, 4096)
        check_range(self, "texture_mm", 10.0, 2000.0)
        check_interval(self, "hue_deg", -360.0, 720.0)
        check_interval(self, "saturation", 0.0, 1.0)
        check_interval(self, "value", 0.0, 1.0)
        check_interval(self, "specks_per_dm2", 0.0, 1000.0)
        check_interval(self, "scratches_per_dm2", 0.0, 100.0)
        check_range(self, "shift_mm", 0.0, 150.0)


@dataclass
class CameraVariation:
    """The endoscope's sensor: blur, exposure/gain, noise, MJPEG compression (in that order).

    Attributes:
        enabled: draw this factor (replaces ``camera.noise_std`` / ``blur_sigma_px``).
        blur_sigma_px: ``[lo, hi]`` Gaussian blur sigma, px (0 = sharp).
        gain: ``[lo, hi]`` exposure/gain factor on the pixel values (clipped at 255).
        noise_std: ``[lo, hi]`` std of the Gaussian sensor noise, grey levels.
        jpeg_quality: ``[lo, hi]`` MJPEG quality (integers 1-100; USB endoscopes stream ~60-90).
    """

    enabled: bool = False
    blur_sigma_px: list[float] = field(default_factory=lambda: [0.0, 1.2])
    gain: list[float] = field(default_factory=lambda: [0.75, 1.3])
    noise_std: list[float] = field(default_factory=lambda: [0.5, 4.0])
    jpeg_quality: list[int] = field(default_factory=lambda: [60, 90])

    def __post_init__(self) -> None:
        check_interval(self, "blur_sigma_px", 0.0, 5.0)
        check_interval(self, "gain", 0.1, 4.0)
        check_interval(self, "noise_std", 0.0, 30.0)
        check_interval(self, "jpeg_quality", 1, 100)


@dataclass
class LatencyVariation:
    """Frames delivered late.

    The camera captures at ``fps`` on the rig's clock and delivers each capture
    ``periods`` camera periods later (the loop keeps its own rate).

    Attributes:
        enabled: draw this factor.
        periods: ``[lo, hi]`` latency in whole camera periods (integers).
        fps: camera frame rate, frames per second.
    """

    enabled: bool = False
    periods: list[int] = field(default_factory=lambda: [1, 3])
    fps: float = 30.0

    def __post_init__(self) -> None:
        check_interval(self, "periods", 0, 30)
        check_range(self, "fps", 1.0, 1000.0)


@dataclass
class MountVariation:
    """The endoscope sits slightly off its nominal mount (the controller is not told).

    Attributes:
        enabled: draw this factor.
        tilt_deg: largest tilt of the optical axis (uniform angle, any direction), deg.
        offset_mm: largest lens offset along each tool axis, mm.
    """

    enabled: bool = False
    tilt_deg: float = 2.0
    offset_mm: float = 1.0

    def __post_init__(self) -> None:
        check_range(self, "tilt_deg", 0.0, 10.0)
        check_range(self, "offset_mm", 0.0, 5.0)


def clutter_palette() -> list[list[float]]:
    """The clutter colours, RGB in [0, 1], read from ``conf/clutter/palette.yaml`` (their one home).

    The schemas' default (library use without Hydra) for the world's objects and the pasted
    distractors alike; a fresh list per call.
    """
    return [list(rgb) for rgb in _palette_file()]


@cache
def _palette_file() -> tuple[tuple[float, ...], ...]:
    import yaml

    from servonet.conf import CONF_DIR

    colours = yaml.safe_load((CONF_DIR / "clutter" / "palette.yaml").read_text())["colours"]
    return tuple(tuple(float(c) for c in rgb) for rgb in colours)


@dataclass
class ClutterVariation:
    """Distractor objects on the table, outside the die's cell.

    Attributes:
        enabled: draw this factor.
        count: ``[lo, hi]`` number of objects (integers, at most 2).
        distance_mm: ``[lo, hi]`` distance of an object's centre from the die's, mm
            (raised where needed to keep ``clearance_mm``).
        clearance_mm: smallest gap between an object's footprint circle and the die's, mm.
        radius_mm: ``[lo, hi]`` footprint radius of an object, mm.
        height_mm: ``[lo, hi]`` object height, mm.
        shapes: shapes drawn from (``box``, ``cylinder`` upright, ``capsule`` lying, ``sphere``).
        colours: RGB colours in [0, 1] drawn from.
    """

    enabled: bool = False
    count: list[int] = field(default_factory=lambda: [0, 2])
    distance_mm: list[float] = field(default_factory=lambda: [20.0, 70.0])
    clearance_mm: float = 4.0
    radius_mm: list[float] = field(default_factory=lambda: [3.0, 14.0])
    height_mm: list[float] = field(default_factory=lambda: [2.0, 12.0])
    shapes: list[str] = field(default_factory=lambda: list(CLUTTER_SHAPES))
    colours: list[list[float]] = field(default_factory=clutter_palette)

    def __post_init__(self) -> None:
        check_interval(self, "count", 0, 2)
        check_interval(self, "distance_mm", 0.0, 500.0)
        check_range(self, "clearance_mm", 0.0, 100.0)
        check_interval(self, "radius_mm", 0.5, 100.0)
        check_interval(self, "height_mm", 0.5, 100.0)
        check_each_choice(self, "shapes", CLUTTER_SHAPES)
        check_colours(self, "colours")


@dataclass
class RandomizeConfig:
    """The world's variation (``world.randomize``): one node per factor (see :data:`FACTORS`).

    Attributes:
        seed: the world a rig starts in when any factor is on (collection and
            evaluation then draw their own per trajectory / episode).
        die, light, table, camera, latency, mount, clutter: the factors.
    """

    seed: int = 0
    die: DieVariation = field(default_factory=DieVariation)
    light: LightVariation = field(default_factory=LightVariation)
    table: TableVariation = field(default_factory=TableVariation)
    camera: CameraVariation = field(default_factory=CameraVariation)
    latency: LatencyVariation = field(default_factory=LatencyVariation)
    mount: MountVariation = field(default_factory=MountVariation)
    clutter: ClutterVariation = field(default_factory=ClutterVariation)

    def enabled_factors(self) -> tuple[str, ...]:
        """The factors switched on, in :data:`FACTORS` order."""
        return tuple(f.name for f in fields(self) if f.name in FACTORS and getattr(self, f.name).enabled)
