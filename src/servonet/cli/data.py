"""``servonet-data``: dataset tools (Hydra app over ``conf/data_tools.yaml``).

    servonet-data check DIR [overrides]   # = servonet-data cmd=check dir=DIR
    servonet-data stats DIR [overrides]   # = servonet-data cmd=stats dir=DIR

``check`` prints one line per problem (file and labels.csv line) and exits 1
when there is any, 0 when the dataset is clean; it never modifies anything.
``stats`` writes stats.json, labels_hist.png, cells.png and contact_sheet.png
to ``stats.out_dir`` (default: the Hydra run folder).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import cast

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from servonet.cli.app import hydra_app
from servonet.errors import ConfigError

__all__ = ["main", "translate_argv"]

COMMANDS = ("check", "stats")
_PLAIN = re.compile(r"^[A-Za-z0-9_./~+-]+$")


def _quote(value: str) -> str:
    """A path as a Hydra override value (quoted unless plain)."""
    if _PLAIN.match(value):
        return value
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def translate_argv(argv: list[str]) -> list[str]:
    """``[prog, CMD, DIR, *rest]`` -> ``[prog, cmd=CMD, dir=DIR, *rest]``; anything else unchanged."""
    is_path = len(argv) >= 3 and (("=" not in argv[2] and not argv[2].startswith("-")) or Path(argv[2]).exists())
    if is_path and argv[1] in COMMANDS:
        return [argv[0], f"cmd={argv[1]}", f"dir={_quote(argv[2])}", *argv[3:]]
    return list(argv)


@hydra_app("data_tools", argv=translate_argv)
def main(cfg: DictConfig) -> None:
    """``check`` (exit 1 when it finds problems) or ``stats``."""
    from omegaconf import OmegaConf

    from servonet.data.check import check_dataset, load_dataset

    folder = Path(cfg.dir)
    if cfg.cmd == "check":
        problems = check_dataset(folder, decode=cfg.decode)
        for p in problems:
            print(p)
        if problems:
            print(f"{folder}: {len(problems)} problem(s)", file=sys.stderr)
            sys.exit(1)
        meta, table = load_dataset(folder)
        print(f"{folder}: OK ({len(table)} frames, kind {meta.get('kind')}, hash {meta.get('content_hash')})")
    elif cfg.cmd == "stats":
        from omegaconf import OmegaConf

        from servonet.data.config import StatsConfig
        from servonet.data.stats import write_stats

        out_dir = Path(cfg.stats.out_dir or HydraConfig.get().runtime.output_dir)
        stats = write_stats(folder, out_dir, cast(StatsConfig, OmegaConf.to_object(cfg.stats)))
        print(
            f"{folder}: {stats['n_frames']} frames, {stats['n_trajectories']} trajectories, "
            f"{len(stats['cells'])} cells, {stats['n_blank_frames']} blank frames"
        )
        for c in stats["cells"]:
            print(f"  cell ({c['cell_row']:2d},{c['cell_col']:2d}): {c['trajectories']} traj, {c['frames']} frames")
        for name, s in stats["labels"].items():
            print(
                f"  {name}: mean {s['mean']:+.4f} std {s['std']:.4f} min {s['min']:+.4f} max {s['max']:+.4f} "
                f"zero {s['zero_fraction']:.3f}"
            )
        print(f"outputs: {out_dir}")
    else:
        raise ConfigError(f"cmd={cfg.cmd!r}: use one of {list(COMMANDS)}")


if __name__ == "__main__":
    main()
