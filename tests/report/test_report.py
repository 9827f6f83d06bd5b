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
    for name, manifest in (("same", NIGHTLY), ("tripled", tripled), ("paper", ROOT / "experiments" / "paper.toml")):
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
        regress_text = said.stdout.strip()
        body = html.replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&")
        assert regress_text in body
        moved = {int(c) for c in re.findall(r"^cell (\d+) \(", said.stdout, re.M)}
        assert {int(k) for k in embedded(html, "t-cells")["marked"]} == moved
        assert bool(moved) == (status == 1)
        if status:
            # A figure for each metric that moved, baseline and candidate together.
            metrics = set(re.findall(r"^cell \d+ \(.*?\)\s+(\w+)", said.stdout, re.M))
            assert metrics and all(f'<figure data-figure="moved-{m}">' in html for m in metrics)
            # And the dataset's Δv-against-size curves of the moved families, the baseline drawn under
            # the candidate (dashed), the moved cells ringed.
            curves = re.findall(r'<figure data-figure="moved-curve-\d+"><svg.*?</svg>', html, re.S)
            assert curves and all('stroke-dasharray' in c and c.count("<polyline") == 2 and "<circle" in c
                                  for c in curves)


def test_bad_input_is_refused_and_nothing_overwritten(datasets: dict[str, pathlib.Path], tmp_path: pathlib.Path) -> None:
    d = datasets["same"]
    assert rpod("report", str(tmp_path / "nothing")).returncode == 2
    assert rpod("report", str(d), "--baseline", str(tmp_path / "nothing")).returncode == 2
    assert rpod("report", str(d), "--alpha", "2").returncode == 2
    manifest = (d / "manifest.toml").read_bytes()
    r = rpod("report", str(d), "--out", str(d / "manifest.toml"))
    assert r.returncode == 2 and "--out" in r.stderr
    assert (d / "manifest.toml").read_bytes() == manifest
    assert rpod("report", str(d), "--out", str(tmp_path)).returncode == 2
    r = rpod("report", str(d), "--out", str(tmp_path / "elsewhere.html"))
    assert r.returncode == 0 and (tmp_path / "elsewhere.html").stat().st_size < 5e6


# --- in a real browser -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_bin = shutil.which("chromedriver")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        if os.environ.get("RPOD_REQUIRE_BROWSER"):
            pytest.fail("RPOD_REQUIRE_BROWSER is set and selenium is missing")
        pytest.skip("selenium is not installed: `pip install selenium`")
    if not (chromium and driver_bin):
        if os.environ.get("RPOD_REQUIRE_BROWSER"):
            pytest.fail("RPOD_REQUIRE_BROWSER is set and chromium or chromedriver is missing")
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


def html_count(d: pathlib.Path, needle: str) -> int:
    return (d / "report.html").read_text().count(needle)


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
    # and a comparison of the moved cells for each metric that moved
    drawn = len(list((d / "plots").glob("*.svg"))) + html_count(d, '<figure data-figure="moved-')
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


def test_in_a_browser_a_large_table_is_paged_not_dropped(browser: Any, datasets: dict[str, pathlib.Path]) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    d = datasets["paper"]
    assert rpod("report", str(d)).returncode == 0
    summary = pl.read_parquet(d / "summary.parquet")
    assert summary.height > 100
    browser.get((d / "report.html").as_uri())
    WebDriverWait(browser, 20).until(lambda b: b.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "1")
    assert cells_column(browser, "cell") == [str(c) for c in range(50)]
    browser.find_element(By.CSS_SELECTOR, '#t-cells button[data-page="next"]').click()
    assert cells_column(browser, "cell") == [str(c) for c in range(50, 100)]
    pages = -(-summary.height // 50)
    for _ in range(pages):
        browser.find_element(By.CSS_SELECTOR, '#t-cells button[data-page="next"]').click()
    last = cells_column(browser, "cell")
    assert last == [str(c) for c in range(50 * (pages - 1), summary.height)]
    # A range narrows by size; rows without a size (the intercepts) fall out of it.
    lo = browser.find_element(By.CSS_SELECTOR, '#t-cells input[data-range="lo"]')
    lo.send_keys("100")
    want = summary.filter(pl.col("size_km") >= 100).height
    assert browser.find_element(By.CSS_SELECTOR, "#t-cells .count").text == f"{want} of {summary.height} rows"
    # Burn counts are offered in numeric order.
    options = browser.execute_script(
        "return [...document.querySelectorAll('#t-cells select[data-filter=impulses] option')].slice(1).map(o => Number(o.value));")
    assert options == sorted(options) and len(options) > 2
