"""VideoRecorder: a Ctrl-C during a frame write waits for the frame, so the mp4 keeps its index."""

from __future__ import annotations

import signal

import imageio.v2 as imageio
import numpy as np
import pytest

from servonet.apps.video import VideoRecorder

FRAME = np.zeros((48, 64, 3), np.uint8)


class _Frame:
    image = FRAME


def _interrupting(writer, on_call: int):
    """Wraps ``writer.append_data`` so that its ``on_call``-th call receives SIGINT mid-write."""
    real, calls = writer.append_data, []

    def append(image):
        calls.append(1)
        if len(calls) == on_call:
            signal.raise_signal(signal.SIGINT)  # lands inside the write
        real(image)

    writer.append_data = append
    return writer


@pytest.fixture
def sigint_before(request):
    """Installs ``request.param`` as the SIGINT disposition for one test; puts the original back after.

    The test must not depend on how pytest was started: an interactive shell gives Python's
    ``default_int_handler``, a background job or a CI runner ``SIG_IGN``.
    """
    original = signal.signal(signal.SIGINT, request.param)
    yield request.param
    signal.signal(signal.SIGINT, original)


@pytest.mark.parametrize("sigint_before", [signal.default_int_handler], indirect=True, ids=["default_int_handler"])
def test_ctrl_c_mid_write_finishes_the_frame_then_raises(sigint_before, tmp_path, monkeypatch):
    get_writer = imageio.get_writer
    monkeypatch.setattr(imageio, "get_writer", lambda *a, **k: _interrupting(get_writer(*a, **k), on_call=2))
    rec = VideoRecorder(tmp_path, fps=20.0, scene=False, overlay=False)
    rec.add(_Frame(), None, {})
    with pytest.raises(KeyboardInterrupt):
        rec.add(_Frame(), None, {})
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back
    (path,) = rec.close()
    with imageio.get_reader(path) as reader:  # opens: the index was written
        assert reader.count_frames() == 2  # the interrupted frame is in it


@pytest.mark.parametrize("sigint_before", [signal.SIG_IGN], indirect=True, ids=["SIG_IGN"])
def test_an_ignored_ctrl_c_stays_ignored(sigint_before, tmp_path, monkeypatch):
    """Started from a background job: the SIGINT is ignored, every frame is written, SIG_IGN stays."""
    get_writer = imageio.get_writer
    monkeypatch.setattr(imageio, "get_writer", lambda *a, **k: _interrupting(get_writer(*a, **k), on_call=2))
    rec = VideoRecorder(tmp_path, fps=20.0, scene=False, overlay=False)
    for _ in range(3):
        rec.add(_Frame(), None, {})  # nothing raised
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    (path,) = rec.close()
    with imageio.get_reader(path) as reader:
        assert reader.count_frames() == 3


def test_a_handler_that_stops_the_arm_is_never_held(tmp_path, monkeypatch):
    get_writer = imageio.get_writer
    monkeypatch.setattr(imageio, "get_writer", lambda *a, **k: _interrupting(get_writer(*a, **k), on_call=1))
    seen = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: seen.append(signum))
    try:
        rec = VideoRecorder(tmp_path, fps=20.0, scene=False, overlay=False)
        rec.add(_Frame(), None, {})  # the handler ran during the write, nothing was raised
        assert seen == [signal.SIGINT]
        rec.close()
    finally:
        signal.signal(signal.SIGINT, previous)
