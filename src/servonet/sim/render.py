"""The render thread of a simulated world: MuJoCo renderers on one private thread.

A GL context is current in one thread only, so every render of a world runs on
its :class:`RenderThread`; callers on any thread (servo loop, twin MJPEG
server, ...) submit to it and wait.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

import mujoco
import numpy as np

__all__ = ["RenderThread"]

T = TypeVar("T")


def _load_triton_before_gl() -> None:
    """Loads triton's bundled LLVM before the first GL context is made.

    With software EGL (Mesa llvmpipe, CPU machines) importing triton (which
    ``import torch`` / torchvision do lazily) *after* a MuJoCo renderer exists
    crashes the process (two LLVMs); loaded first, both work and renders are
    bit-identical. No-op when triton is not installed.
    """
    if importlib.util.find_spec("triton") is not None:
        importlib.import_module("triton._C.libtriton")


class RenderThread:
    """One ``mujoco.Renderer`` per image size, all owned by one private thread.

    Args:
        model: the compiled model the renderers draw.
    """

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}  # owned by the thread
        self._pool: ThreadPoolExecutor | None = None

    def _submit_and_wait(self, fn: Callable[..., T], *args: Any) -> T:
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="SimWorld-render")
        return self._pool.submit(fn, *args).result()

    def prepare(self, height: int, width: int) -> None:
        """Creates the (height, width) renderer once (GL setup, ~0.5 s; call it without the world lock)."""
        if (height, width) not in self._renderers:
            self._submit_and_wait(self._make, height, width)

    def _make(self, height: int, width: int) -> None:
        if (height, width) not in self._renderers:
            _load_triton_before_gl()
            self._renderers[(height, width)] = mujoco.Renderer(self.model, height, width)

    def render(
        self, data: mujoco.MjData, camera: str, height: int, width: int, option: mujoco.MjvOption | None
    ) -> np.ndarray:
        """RGB uint8 (height, width, 3) view of ``camera`` in ``data`` (the caller holds the world lock)."""
        self.prepare(height, width)
        return self._submit_and_wait(self._draw, data, camera, height, width, option)

    def _draw(
        self, data: mujoco.MjData, camera: str, height: int, width: int, option: mujoco.MjvOption | None
    ) -> np.ndarray:
        renderer = self._renderers[(height, width)]
        renderer.update_scene(data, camera=camera, scene_option=option)
        return renderer.render().copy()

    def close(self) -> None:
        """Frees the renderers and the thread; safe to call twice."""
        if self._pool is None:
            return

        def _close_renderers() -> None:
            for renderer in self._renderers.values():
                renderer.close()
            self._renderers.clear()

        self._pool.submit(_close_renderers).result()
        self._pool.shutdown()
        self._pool = None
