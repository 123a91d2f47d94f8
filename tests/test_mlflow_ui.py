"""The MLflow UI as a person sees it: scripts/mlflow_ui.sh serves the store, headless Chromium opens one sweep.

The capacity sweep's runs are one selection (``tags.servonet.sweep_id``), on the experiment's
training view (``mlflow.experimentKind``), each with its ``val_mae`` curve: checked in the
rendered page's DOM and kept as a screenshot. Chromium is Debian's (/usr/bin/chromium, driven by
playwright without a browser download); scripts/test.sh installs it in CI, where this test must not skip.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
import urllib.request
from pathlib import Path
from urllib.parse import quote

import pytest
from mlflow import MlflowClient

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _browser_or_skip() -> None:
    if Path(CHROMIUM).is_file():
        return
    if os.environ.get("CI") == "true":
        pytest.fail(f"{CHROMIUM} missing in CI: scripts/test.sh installs Debian's chromium when CI=true")
    pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium); CI installs it")


def _wait_http(url: str, timeout_s: float, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"scripts/mlflow_ui.sh exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=5) as resp:
                if resp.status == 200:
                    return
        except OSError:
            time.sleep(1.0)
    raise AssertionError(f"{url} did not answer within {timeout_s} s")


@pytest.mark.timeout(900)
def test_the_ui_shows_the_capacity_sweep_as_one_selection_with_val_mae_curves(two_sweeps, tmp_path, free_port):
    _browser_or_skip()
    from playwright.sync_api import sync_playwright

    uri = two_sweeps.uri  # another sweep in the same experiment first: the selection must leave it out
    client = MlflowClient(uri)
    exp = client.get_experiment_by_name("servonet-coarse")
    assert exp is not None and exp.tags["mlflow.experimentKind"] == "custom_model_development"
    capacity = [r for r in client.search_runs([exp.experiment_id]) if r.data.tags.get("servonet.sweep") == "capacity"]
    (sweep_id,) = {r.data.tags["servonet.sweep_id"] for r in capacity}
    names = sorted(r.info.run_name for r in capacity)
    assert len(names) == 4 and all(len(client.get_metric_history(r.info.run_id, "val_mae")) == 3 for r in capacity)

    port = free_port()
    ui = subprocess.Popen(
        ["bash", str(REPO / "scripts" / "mlflow_ui.sh"), str(port), uri],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        base = f"http://127.0.0.1:{port}"
        _wait_http(base + "/", 240, ui)
        search = quote(f"tags.`servonet.sweep_id` = '{sweep_id}'")
        url = f"{base}/#/experiments/{exp.experiment_id}/runs?searchFilter={search}&compareRunsMode=CHART"
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
            page = browser.new_page(viewport={"width": 1600, "height": 4000})  # every lazy chart in view
            page.goto(url)
            page.get_by_text("4 matching runs").wait_for(timeout=120_000)  # the sweep, and only it
            assert "Training runs" in page.inner_text("body")  # the experiment opened on its training view
            page.get_by_placeholder("Search metric charts").fill("val_mae")
            try:
                for name in names:  # each run's val_mae curve is in the chart's legend
                    page.get_by_text(f"{name} (val_mae)", exact=True).first.wait_for(timeout=60_000)
            except Exception:
                page.screenshot(path=str(tmp_path / "mlflow_ui_failed.png"), full_page=True)  # what was shown
                raise
            body = page.inner_text("body")
            assert "capacity" in body and "-d8" not in body  # the other sweep's run is not selected
            shot = tmp_path / "mlflow_ui_capacity.png"
            page.screenshot(path=str(shot), full_page=True)
            browser.close()
        assert shot.stat().st_size > 50_000  # a rendered page, not a blank one
        keep = os.environ.get("SERVONET_UI_SCREENSHOT")  # where a person wants to look at it
        if keep:
            shutil.copy2(shot, keep)
    finally:
        os.killpg(ui.pid, signal.SIGTERM)
        ui.wait(timeout=30)
