"""The one way every servonet command runs: a Hydra app whose errors end as one line and an exit code.

    @hydra_app("servo")
    def main(cfg: DictConfig) -> None:
        servo(cfg)

``main`` is then the console entry point: it registers the schemas, runs Hydra
(overrides and ``-m`` work as usual), validates the whole composed config
(every schema's ``__post_init__`` range check, before the task starts, so before
anything moves), and runs the task. A :class:`~servonet.errors.ServonetError`
ends the command with one line on stderr, ``servonet-servo: ConfigError: ...``,
and the error's ``exit_code`` (table in :mod:`servonet.errors`); Ctrl-C ends it
with ``interrupted`` and 130. Anything else is a bug: Hydra prints its traceback
and exits 1. ``--debug`` (or ``SERVONET_DEBUG=1``) prints the traceback of our
errors too.
"""

from __future__ import annotations

import functools
import os
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig

from servonet.conf import CONFIG_PATH
from servonet.config_utils import validate_config
from servonet.errors import EXIT_INTERRUPTED, ServonetError
from servonet.schemas import register_all

__all__ = ["DEBUG_ENV", "DEBUG_FLAG", "hydra_app"]

DEBUG_FLAG = "--debug"
DEBUG_ENV = "SERVONET_DEBUG"


def _debug() -> bool:
    return os.environ.get(DEBUG_ENV, "") not in ("", "0")


def _fail(message: str, code: int) -> None:
    if _debug():
        traceback.print_exc()
    print(f"{Path(sys.argv[0]).name}: {message}", file=sys.stderr, flush=True)
    sys.exit(code)


def hydra_app(
    config_name: str, argv: Callable[[list[str]], list[str]] | None = None
) -> Callable[[Callable[[DictConfig], Any]], Callable[[], Any]]:
    """Turns ``task(cfg)`` into the entry point of the Hydra app over ``conf/<config_name>.yaml``.

    Args:
        config_name: the root config.
        argv: rewrites ``sys.argv`` before Hydra parses it (e.g. ``servonet-data check DIR``).

    Returns:
        A decorator; the decorated name becomes a zero-argument ``main()`` returning the
        task's value (what sweepers optimise).
    """

    def decorate(task: Callable[[DictConfig], Any]) -> Callable[[], Any]:
        @functools.wraps(task)  # keeps the module name: Hydra names the job after it
        def job(cfg: DictConfig) -> Any:
            try:
                validate_config(cfg)
                return task(cfg)
            except ServonetError as exc:
                _fail(f"{type(exc).__name__}: {exc}", exc.exit_code)
            except KeyboardInterrupt:
                _fail("interrupted", EXIT_INTERRUPTED)

        hydra_job = hydra.main(version_base="1.3", config_path=CONFIG_PATH, config_name=config_name)(job)

        @functools.wraps(task)
        def main() -> Any:
            if DEBUG_FLAG in sys.argv[1:]:
                sys.argv = [a for a in sys.argv if a != DEBUG_FLAG]
                os.environ[DEBUG_ENV] = "1"
            register_all()
            if argv is not None:
                sys.argv = argv(sys.argv)
            return hydra_job()

        return main

    return decorate
