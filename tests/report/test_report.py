"""`rpod report` as a person meets it: the numbers are the summary's, the verdict is `rpod regress`'s,
and in a real browser (Debian's chromium, driven by selenium) with the network cut off, the cell
table sorts and filters, every figure renders, and the page asks for nothing.

    RPOD_BIN=target/debug/rpod python -m pytest tests/report

The browser tests are skipped, saying so, where chromium, chromedriver or selenium is missing
(`apt-get install chromium chromium-driver`, `pip install selenium`). A screenshot of each report is
written to ``$RPOD_SCREENSHOTS`` (default: the test's folder) to be looked at.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import subprocess
from typing import Any, Iterator

import polars as pl
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
RPOD = pathlib.Path(os.environ.get("RPOD_BIN", ROOT / "target" / "debug" / "rpod"))
NIGHTLY = ROOT / "experiments" / "nightly.toml"
BASELINE = ROOT / "data" / "baselines" / "nightly"


def rpod(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(RPOD), *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def datasets(tmp_path_factory: pytest.TempPathFactory) -> dict[str, pathlib.Path]:
    """The nightly experiment, and the same with the burn magnitude error tripled (the injected
    regression of the nightly test), each with its report against the committed baseline."""
    if not RPOD.exists():
        pytest.skip(f"{RPOD} is not built: run `cargo build` (or set RPOD_BIN)")
    work = tmp_path_factory.mktemp("report")
    tripled = work / "tripled.toml"
    text = NIGHTLY.read_text()
    assert text.count("burn_magnitude = 0.0067") == 2
    tripled.write_text(text.replace("burn_magnitude = 0.0067", "burn_magnitude = 0.0201"))
    out = {}
    for name, manifest in (("same", NIGHTLY), ("tripled", tripled)):
        d = work / name
        r = rpod("run", str(manifest), "--out", str(d), "--quiet")
        assert r.returncode == 0, r.stderr
        out[name] = d
    return out


def embedded(html: str, table: str) -> dict[str, Any]:
    m = re.search(rf'<script type="application/json" id="{table}-data">(.*?)</script>', html, re.S)
    assert m, f"no table {table}"
    t: dict[str, Any] = json.loads(m.group(1))
    return t


def test_the_reports_numbers_are_the_summarys(datasets: dict[str, pathlib.Path]) -> None:
    d = datasets["same"]
    r = rpod("report", str(d))
    assert r.returncode == 0, r.stderr
    assert f"written: {d / 'report.html'}" in r.stdout
    html = (d / "report.html").read_text()
    t = embedded(html, "t-cells")
    summary = pl.read_parquet(d / "summary.parquet")
    names = [c["name"] for c in t["columns"]]
    assert names == summary.columns
    assert len(t["rows"]) == summary.height
    for k, name in enumerate(names):
        got = [row[k] for row in t["rows"]]
        want = summary[name].to_list()
        if summary[name].dtype.is_float():
            want = [None if (x is None or x != x) else x for x in want]
        assert got == want, name
    # Self-contained: nothing is fetched from anywhere (no src or href but the page's own anchors).
    assert not re.search(r'\s(src|href)="(?!#)', html)
    assert "http://" not in html.replace('xmlns="http://www.w3.org/2000/svg"', "")
    assert "https://" not in html
    # Every figure `rpod plot` draws is in it, inline.
    drawn = sorted(p.stem for p in (d / "plots").glob("*.svg"))
    assert drawn and sorted(re.findall(r'<figure data-figure="([^"]+)"><svg', html)) == drawn


def test_with_a_baseline_the_verdict_and_moved_cells_are_rpod_regresss(
    datasets: dict[str, pathlib.Path],
) -> None:
    for name, status in (("same", 0), ("tripled", 1)):
        d = datasets[name]
        said = rpod("regress", str(BASELINE), str(d))
        assert said.returncode == status, said.stdout
        r = rpod("report", str(d), "--baseline", str(BASELINE))
        assert r.returncode == status, r.stdout + r.stderr
        html = (d / "report.html").read_text()
        verdict = re.search(r'<section id="verdict" class="verdict (\w+)" data-exit-status="(\d)"', html)
        assert verdict and verdict.groups() == (("pass", "0") if status == 0 else ("fail", "1"))
        # The regression's own report, word for word, and the cells it names marked.
        regress_text = said.stdout.strip().split("\n", 1)[-1] if said.stdout.startswith("note:") else said.stdout.strip()
        body = html.replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
        assert regress_text in body
        moved = {int(c) for c in re.findall(r"^cell (\d+) \(", said.stdout, re.M)}
        assert {int(k) for k in embedded(html, "t-cells")["marked"]} == moved
        assert bool(moved) == (status == 1)
        if status:
            assert '<figure data-figure="moved-cells">' in html


# --- in a real browser -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_bin = shutil.which("chromedriver")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        pytest.skip("selenium is not installed: `pip install selenium`")
    if not (chromium and driver_bin):
        pytest.skip("chromium or chromedriver is missing: `apt-get install chromium chromium-driver`")
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
              # Any request off this machine fails: the page must not need one.
              "--proxy-server=127.0.0.1:9", "--host-resolver-rules=MAP * ~NOTFOUND"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_bin), options=opts)
    yield driver
    driver.quit()


def cells_column(driver: Any, name: str) -> list[str]:
    return list(driver.execute_script(
        """const t = document.querySelector('#t-cells table');
           const k = [...t.querySelectorAll('thead th')].findIndex(th => th.dataset.col === arguments[0]);
           return [...t.querySelectorAll('tbody tr')].map(tr => tr.children[k].dataset.v);""", name))


def test_in_a_browser_the_table_sorts_filters_and_every_figure_renders_offline(
    browser: Any, datasets: dict[str, pathlib.Path]
) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select, WebDriverWait

    d = datasets["tripled"]
    assert rpod("report", str(d), "--baseline", str(BASELINE)).returncode == 1
    summary = pl.read_parquet(d / "summary.parquet")
    browser.get_log("performance")
    browser.get((d / "report.html").as_uri())
    WebDriverWait(browser, 20).until(lambda b: b.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "1")
    # The table has the summary's rows (50 a page) and values.
    count = browser.find_element(By.CSS_SELECTOR, "#t-cells .count").text
    assert count == f"{summary.height} of {summary.height} rows"
    shown = cells_column(browser, "dv_mean_mps")
    assert [float(v) for v in shown] == summary["dv_mean_mps"].to_list()[: len(shown)]
    assert cells_column(browser, "cell") == [str(c) for c in summary["cell"].to_list()[: len(shown)]]
    # The moved cells are marked (all 36 cells are on the first page).
    marked = embedded((d / "report.html").read_text(), "t-cells")["marked"]
    rows = browser.find_elements(By.CSS_SELECTOR, "#t-cells tr.moved")
    assert marked and sorted(r.get_attribute("data-row") for r in rows) == sorted(marked)
    # A click on a header sorts by it, a second the other way.
    header = browser.find_element(By.CSS_SELECTOR, '#t-cells th[data-col="dv_mean_mps"]')
    header.click()
    up = [float(v) for v in cells_column(browser, "dv_mean_mps")]
    assert up == sorted(summary["dv_mean_mps"].to_list())[: len(up)]
    browser.find_element(By.CSS_SELECTOR, '#t-cells th[data-col="dv_mean_mps"]').click()
    down = [float(v) for v in cells_column(browser, "dv_mean_mps")]
    assert down == sorted(summary["dv_mean_mps"].to_list(), reverse=True)[: len(down)]
    # A filter narrows it.
    Select(browser.find_element(By.CSS_SELECTOR, '#t-cells select[data-filter="maneuver"]')).select_by_value("nmc")
    nmc = summary.filter(pl.col("maneuver") == "nmc").height
    assert 0 < nmc < summary.height
    assert browser.find_element(By.CSS_SELECTOR, "#t-cells .count").text == f"{nmc} of {summary.height} rows"
    assert set(cells_column(browser, "maneuver")) == {"nmc"}
    # Every figure rendered with a size.
    boxes = browser.execute_script(
        "return [...document.querySelectorAll('figure svg')].map(s => { const r = s.getBoundingClientRect(); return [r.width, r.height]; });")
    drawn = len(list((d / "plots").glob("*.svg"))) + 1  # and the moved cells' comparison
    assert len(boxes) == drawn and all(w > 50 and h > 50 for w, h in boxes), boxes
    # No request but the page itself.
    urls = [json.loads(e["message"])["message"]["params"].get("request", {}).get("url", "")
            for e in browser.get_log("performance")
            if json.loads(e["message"])["message"]["method"] == "Network.requestWillBeSent"]
    assert urls and all(u.startswith("file://") for u in urls), urls
    shots = pathlib.Path(os.environ.get("RPOD_SCREENSHOTS", d))
    shots.mkdir(parents=True, exist_ok=True)
    browser.execute_script("window.scrollTo(0, 0)")
    assert browser.save_screenshot(str(shots / "report-tripled.png"))
    print(f"screenshot: {shots / 'report-tripled.png'}")
