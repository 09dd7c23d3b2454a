"""report_I.html in a real browser: headless Chromium (Debian's ``chromium`` and
``chromium-driver``, installed by ``make test``) driven by Selenium.

Two short episodes (the robot starts in sight of the table): one that succeeds, one whose dock
must finish in 0.5 s and so fails. About 15 s on one core.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from hybrid_nav.runner import run_scenario
from hybrid_nav.scenario import load_scenario

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1500,1000",
)

SCENARIO = """
name: {name}
seed: 7
world:
  arena: {{size: [6.0, 6.0]}}
  robot: {{start: [0.2, 0.4, 10.0]}}
  table: {{position: [2.0, 0.0], yaw_deg: 0}}
  landmark: {{colour: red}}
tree: {tree}
controllers: {{approach: scripted, dock: scripted, grasp: ik}}
episodes: 1
limits: {{max_sim_seconds: 60}}
"""


def _run(tmp: Path, name: str, tree: str) -> Path:
    path = tmp / f"{name}.yaml"
    path.write_text(SCENARIO.format(name=name, tree=tree))
    out = tmp / name
    run_scenario(load_scenario(path), out=out, progress=False)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("report")
    return {
        "ok": _run(tmp, "ok", "lecture"),
        "fail": _run(tmp, "fail", "{lecture: {dock_attempts: 1, dock: {timeout_s: 0.5}}}"),
    }


def _data(page: str) -> dict:
    blob = re.search(r'<script id="data" type="application/json">(.*?)</script>', page, re.S)
    assert blob is not None
    return json.loads(blob.group(1))


@pytest.mark.slow
def test_report_is_one_self_contained_file(runs: dict[str, Path]):
    out = runs["ok"]
    page = (out / "report_0.html").read_text()
    # nothing fetched from anywhere: no external script, stylesheet, image or font
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", page)
    assert "@import" not in page and "url(http" not in page
    data = _data(page)
    ticks = [json.loads(line) for line in (out / "ticks.jsonl").read_text().splitlines()]
    assert len(data["ticks"]) == len(ticks) - 1  # all but the tree record
    assert len(data["omni"]) == len(data["ticks"]) and data["images"]
    assert data["top"] and data["tree"][0]["name"] == "lecture"
    assert max(data["forward"]) >= 0  # the dock's forward-camera frames are there
    index = (out / "report.html").read_text()
    assert 'href="report_0.html"' in index


def _browser(tmp: Path):
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
        pytest.skip(
            "chromium / chromedriver not installed (Debian: apt-get install chromium "
            "chromium-driver; `make test` does it)"
        )
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={tmp / 'chromium-profile'}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def _fill(driver, node_id: int) -> str:
    return driver.find_element("id", f"node-{node_id}").get_attribute("fill")


@pytest.mark.slow
def test_slider_moves_the_tree_and_the_robot(runs: dict[str, Path], tmp_path: Path):
    from selenium.webdriver.common.keys import Keys

    page = runs["ok"] / "report_0.html"
    data = _data(page.read_text())
    grasp = next(n["id"] for n in data["tree"] if n["name"] == "grasp")
    driver = _browser(tmp_path)
    try:
        driver.get(page.as_uri())
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert errors == []
        assert driver.execute_script("return window.report.ticks") == len(data["ticks"])
        slider = driver.find_element("id", "slider")
        assert slider.get_attribute("value") == "0"
        first = (
            _fill(driver, grasp),
            driver.find_element("id", "robot").get_attribute("transform"),
            driver.find_element("id", "omni").get_attribute("src"),
        )
        slider.send_keys(Keys.END)  # the user drags the slider to the last tick
        assert slider.get_attribute("value") == str(len(data["ticks"]) - 1)
        last = (
            _fill(driver, grasp),
            driver.find_element("id", "robot").get_attribute("transform"),
            driver.find_element("id", "omni").get_attribute("src"),
        )
        colours = data["status_colours"]
        assert first[0] == colours["INVALID"] and last[0] == colours["SUCCESS"]
        assert first[1] != last[1] and first[2] != last[2]
        slider.send_keys(Keys.HOME)
        assert _fill(driver, grasp) == colours["INVALID"]
        assert "/phase" in driver.find_element("id", "bb").text
        shot = tmp_path / "report.png"
        driver.save_screenshot(str(shot))
        assert shot.stat().st_size > 10_000
        assert [e for e in driver.get_log("browser") if e["level"] == "SEVERE"] == []
    finally:
        driver.quit()


@pytest.mark.slow
def test_buttons_jump_to_the_failure(runs: dict[str, Path], tmp_path: Path):
    page = runs["fail"] / "report_0.html"
    data = _data(page.read_text())
    assert not data["episode"]["success"]
    marks = [i for i, m in enumerate(data["marks"]) if m["label"] == "dock failed"]
    assert marks, data["marks"]
    dock = next(n["id"] for n in data["tree"] if n["name"] == "dock")
    driver = _browser(tmp_path)
    try:
        driver.get(page.as_uri())
        assert [e for e in driver.get_log("browser") if e["level"] == "SEVERE"] == []
        driver.find_element("id", f"mark-{marks[0]}").click()
        k = int(driver.find_element("id", "slider").get_attribute("value"))
        assert abs(data["ticks"][k]["t"] - data["marks"][marks[0]]["t"]) < 0.11
        assert _fill(driver, dock) == data["status_colours"]["FAILURE"]
    finally:
        driver.quit()
