"""The explorer as a person sees it: notebook 08 served by Voilà, opened in
headless Chromium, the μ slider moved with the keyboard; the plot and the
figures table must become those of ``sb.simulate`` at the new μ.  The
screenshot is saved under ``test-artifacts/``."""

import base64
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "notebooks" / "08_live_tuning.ipynb"
ARTIFACTS = Path(os.environ.get("SMTRACK_TEST_ARTIFACTS",
                                ROOT / "test-artifacts"))
CHROMIUM = os.environ.get("SMTRACK_CHROMIUM") or shutil.which("chromium")
# the closed network here refuses Chromium's background connections
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_for_port(port: int, process, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if process.poll() is not None:
            raise RuntimeError(f"voila exited with {process.returncode}")
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"voila did not listen on port {port}")


@pytest.fixture
def voila_page(tmp_path):
    if CHROMIUM is None:
        pytest.skip("no Chromium: apt-get install chromium (or set "
                    "SMTRACK_CHROMIUM to its path)")
    pytest.importorskip("voila")
    playwright = pytest.importorskip("playwright.sync_api")
    pytest.importorskip("numba")
    import smtrack_blocks as sb

    # the kernel in the cache before Voilà's kernel asks for it
    sb.simulate(sb.scenarios.get("fig3"), 1.0)
    port = _free_port()
    log = open(tmp_path / "voila.log", "w")
    server = subprocess.Popen(
        [sys.executable, "-m", "voila", str(NOTEBOOK), "--no-browser",
         f"--port={port}", "--Voila.ip=127.0.0.1", "--token=",
         "--show_tracebacks=True"],
        stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path)
    try:
        _wait_for_port(port, server, 120)
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM,
                                        args=CHROMIUM_FLAGS)
            page = browser.new_page(viewport={"width": 1100, "height": 1400})
            page.goto(f"http://127.0.0.1:{port}/", timeout=300_000)
            yield page
            browser.close()
    finally:
        server.terminate()
        server.wait(30)
        log.close()


def _table(explorer_box) -> dict:
    rows = explorer_box.locator("table.smtrack-figures tr[data-figure]")
    return {rows.nth(i).get_attribute("data-figure"):
            float(rows.nth(i).locator("td.value").inner_text())
            for i in range(rows.count())}


def _image(page, explorer_box) -> bytes:
    source = explorer_box.locator("img").first.get_attribute("src")
    data = page.evaluate(
        """async (src) => {
               const blob = await (await fetch(src)).blob();
               return await new Promise(done => {
                   const reader = new FileReader();
                   reader.onload = () => done(reader.result.split(',')[1]);
                   reader.readAsDataURL(blob);
               });
           }""", source)
    return base64.b64decode(data)


def _mu_run(explorer_box) -> float:
    """The exact mu of the last run: in the code the explorer shows."""
    code = explorer_box.locator("textarea").input_value()
    return float(re.search(r"'mu': ([-+.e\d]+)", code).group(1))


def test_moving_mu_in_the_browser_redraws_simulates_answer(voila_page):
    import smtrack_blocks as sb

    page = voila_page
    # the explorer, or the traceback of a cell that failed
    page.wait_for_function(
        """() => document.querySelector('.smtrack-explorer') ||
                 document.body.innerText.includes('Traceback')""",
        timeout=600_000)
    if "Traceback" in page.inner_text("body"):
        pytest.fail("notebook 08 failed in Voila:\n"
                    + page.inner_text("body")[-3000:])
    box = page.locator(".smtrack-explorer").first
    box.wait_for(timeout=60_000)
    box.locator("table.smtrack-figures").wait_for(timeout=60_000)
    before_table, before_image = _table(box), _image(page, box)
    slider = box.locator(".widget-slider", has_text="mu").first
    readout = slider.locator(".widget-readout")
    old_mu = _mu_run(box)
    assert float(readout.inner_text()) == pytest.approx(old_mu, rel=1e-3)
    slider.locator(".noUi-handle").focus()
    page.keyboard.press("ArrowRight")
    page.wait_for_function(
        """([box, old]) => {
               const cell = box.querySelector(
                   'tr[data-figure="steady_state_max_distance"] td.value');
               return cell && cell.innerText !== old;
           }""",
        arg=[box.element_handle(),
             f"{before_table['steady_state_max_distance']:.6g}"],
        timeout=120_000)
    page.wait_for_timeout(500)          # the image follows the table
    mu = _mu_run(box)
    assert mu > old_mu
    assert float(readout.inner_text()) == pytest.approx(mu, rel=1e-3)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "explorer-page.png"))
    box.screenshot(path=str(ARTIFACTS / "explorer.png"))

    # what sb.simulate answers at the new mu, drawn by an explorer here
    fig3 = sb.scenarios.get("fig3")
    expected = sb.metrics.summary(
        sb.simulate(fig3, params={"mu": mu, "eta": 10.0, "alpha": 0.01},
                    engine="compiled"), window=20.0)
    shown = _table(box)
    assert set(shown) == set(expected)
    for name, value in expected.items():
        assert shown[name] == pytest.approx(value, rel=1e-5, abs=1e-12), name
    assert shown != before_table
    here = sb.explore(fig3, params={"mu": (0.05, 2.0),
                                    "eta": (1.0, 100.0, "log"),
                                    "alpha": (0.001, 1.0, "log"),
                                    "switch": ["tanh", "sign"]})
    here.set(mu=0.3)                   # the notebook's move, then the key's:
    here.set(mu=mu)                    # the axes keep limits that still fit
    image = _image(page, box)
    assert image != before_image
    assert image == here.png
