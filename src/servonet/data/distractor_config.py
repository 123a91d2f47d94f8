"""Typed schema of the distractor augmentation (``data.augment.distractors``, issue 11's clutter).

Kept apart from :mod:`servonet.data.config` (which nests it in ``AugmentConfig``) so that
each file stays short; importing it loads neither OpenCV nor torch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from servonet.sim.variation_config import clutter_palette
from servonet.validation import check_colours, check_each_choice, check_interval, check_range

__all__ = ["DistractorConfig"]


@dataclass
class DistractorConfig:
    """Distractors drawn onto training frames, kept off the die (:mod:`servonet.data.distractors`).

    Distances and sizes are on the table, mm, drawn as the varied world draws its clutter
    (``conf/world/sim.yaml`` ``randomize.clutter``) and projected through each frame's camera.

    Attributes:
        enabled: draw them (with ``augment.enabled``).
        probability: share of augmented frames that get any.
        count: ``[min, max]`` objects on such a frame (uniform integer).
        distance_mm: object centre to die centre, mm (raised to the die's circumradius +
            ``clearance_mm`` + the object's radius where smaller).
        clearance_mm: least gap to the die and between objects, mm.
        radius_mm: half the long side (box) or the radius (cylinder), mm.
        height_mm: height above the table, mm.
        aspect: a box's short side over its long side.
        shapes: drawn from ``box`` and ``cylinder`` (upright).
        colours: RGB in [0, 1] drawn from (default: the varied world's clutter palette).
        shade: top-face brightness factor on the colour (the scene's light).
        side_shade: side brightness factor on the top face's.
        keep_out_px: least distance of any drawn pixel from the die's image, px at ``image_hw``
            (at least 1.5: then no pixel the die's image touches is blended).
        supersample: drawing resolution over ``image_hw`` (antialiasing).
        tries: placements tried per object before it is left out.
    """

    enabled: bool = False
    probability: float = 0.8
    count: list[int] = field(default_factory=lambda: [1, 2])
    distance_mm: list[float] = field(default_factory=lambda: [20.0, 70.0])
    clearance_mm: float = 4.0
    radius_mm: list[float] = field(default_factory=lambda: [3.0, 14.0])
    height_mm: list[float] = field(default_factory=lambda: [2.0, 12.0])
    aspect: list[float] = field(default_factory=lambda: [0.4, 1.0])
    shapes: list[str] = field(default_factory=lambda: ["box", "cylinder"])
    colours: list[list[float]] = field(default_factory=clutter_palette)
    shade: list[float] = field(default_factory=lambda: [0.4, 1.1])
    side_shade: list[float] = field(default_factory=lambda: [0.45, 0.8])
    keep_out_px: float = 1.5
    supersample: int = 4
    tries: int = 20

    def __post_init__(self) -> None:
        check_range(self, "probability", 0.0, 1.0)
        check_interval(self, "count", 0, 8)
        check_interval(self, "distance_mm", 0.0, 500.0)
        check_range(self, "clearance_mm", 0.0, 100.0)
        check_interval(self, "radius_mm", 0.5, 100.0)
        check_interval(self, "height_mm", 0.5, 100.0)
        check_interval(self, "aspect", 0.05, 1.0)
        check_each_choice(self, "shapes", ["box", "cylinder"])
        check_colours(self, "colours")
        check_interval(self, "shade", 0.0, 2.0)
        check_interval(self, "side_shade", 0.0, 1.0)
        check_range(self, "keep_out_px", 1.5, 100.0)
        check_range(self, "supersample", 1, 8)
        check_range(self, "tries", 1, 1000)
