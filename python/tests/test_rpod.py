"""The Python package against the command line it wraps: the same datasets byte for byte, the same
errors, the same flights; Ctrl-C, resume and the GIL as a Python user meets them.

Needs the package installed (``pip install ./python``) and the command line built (``cargo test``
builds it and keeps the bad-input cases in target/tmp/bad-manifests); ``RPOD_BIN`` names another
binary.
"""

from __future__ import annotations

import filecmp
import json
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

import polars as pl
import pytest

import rpod

ROOT = pathlib.Path(__file__).resolve().parents[2]
RPOD = pathlib.Path(os.environ.get("RPOD_BIN", ROOT / "target" / "debug" / "rpod"))
BAD = pathlib.Path(os.environ.get("RPOD_BAD_MANIFESTS", ROOT / "target" / "tmp" / "bad-manifests"))
PRECISION = ROOT / "experiments" / "precision.toml"

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = None

DISPERSED = """name = "dispersed"
seed = 11
samples = 40
[[scenario]]
maneuver = ["nmc", "forced-circle"]
size_km = [1, 10, 100]
impulses = 16
altitude_km = { dist = "normal", mean = 2000.0, std = 20.0 }
[scenario.dispersion]
initial_position_m = 10.0
burn_magnitude = 0.01
nav_position_m = 5.0
[scenario.safety]
keep_out_m = 200.0
"""


def cli(*args: str, cwd: pathlib.Path | None = None) -> subprocess.CompletedProcess[str]:
    if not RPOD.exists():
        pytest.skip(f"{RPOD} is not built: run `cargo build` (or set RPOD_BIN)")
    return subprocess.run([str(RPOD), *args], cwd=cwd, capture_output=True, text=True)


def files(d: pathlib.Path) -> dict[str, bytes]:
    """Every file of a dataset but its figures, by relative path."""
    return {
        str(p.relative_to(d)): p.read_bytes()
        for p in sorted(d.rglob("*"))
        if p.is_file() and "plots" not in p.parts
    }


@pytest.fixture(scope="module")
def precision_cli(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("cli") / "precision"
    r = cli("run", str(PRECISION), "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_a_dataset_from_python_is_the_command_lines_byte_for_byte(
    tmp_path: pathlib.Path, precision_cli: pathlib.Path
) -> None:
    ticks: list[tuple[int, int, bool]] = []
    ds = rpod.run(PRECISION, tmp_path / "py", progress=lambda d, t, f: ticks.append((d, t, f)))
    assert ds.complete and ds.report is not None and ds.report.complete
    got, want = files(ds.path), files(precision_cli)
    assert got.keys() == want.keys()
    assert [k for k in got if got[k] != want[k]] == []
    # The progress callback saw the runs go by, ending with all of them done.
    assert ticks[-1][2] and ticks[-1][0] == ticks[-1][1] == ds.report.runs_done
    assert [d for d, _, _ in ticks] == sorted(d for d, _, _ in ticks)


@pytest.mark.skipif(tomllib is None, reason="tomllib (Python 3.11) reads the TOML twin")
def test_a_dict_manifest_is_its_toml_twin(tmp_path: pathlib.Path) -> None:
    (tmp_path / "m.toml").write_text(DISPERSED)
    assert cli("run", "m.toml", "--out", "cli", "--quiet", cwd=tmp_path).returncode == 0
    ds = rpod.run(tomllib.loads(DISPERSED), tmp_path / "dict", progress=False)
    got, want = files(ds.path), files(tmp_path / "cli")
    # The manifest's copy is the dict's TOML form (its own order, no comments); all else is equal.
    mine, theirs = got.pop("manifest.toml"), want.pop("manifest.toml")
    assert got == want
    engine = "# --- added by rpod"
    assert tomllib.loads(mine.decode().split(engine)[0]) == tomllib.loads(theirs.decode().split(engine)[0])
    assert ds.manifest == rpod.open(tmp_path / "cli").manifest == tomllib.loads(DISPERSED)
    # A sweep over a parameter is a dict comprehension.
    sizes = {k: {**tomllib.loads(DISPERSED), "name": f"s{k}"} for k in (1, 2)}
    for k, m in sizes.items():
        m["scenario"][0]["size_km"] = k
        assert rpod.run(m, tmp_path / f"s{k}", progress=False).summary().height == 2


def test_a_flight_is_the_dataset_row_and_rpod_replay(tmp_path: pathlib.Path) -> None:
    params = tomllib.loads(DISPERSED)["scenario"][0] if tomllib else None
    if params is None:
        pytest.skip("tomllib (Python 3.11)")
    params.pop("maneuver")
    params["size_km"] = 10.0
    m = {"name": "one", "seed": 11, "samples": 6, "scenario": [{"maneuver": "nmc", **params}]}
    ds = rpod.run(m, tmp_path / "one", progress=False)
    rows = ds.runs().sort("run").collect()
    for run in (0, 5):
        f = rpod.fly("nmc", seed=11, run=run, **params)
        row = rows.row(run, named=True)
        assert f.status == row["status"] == "ok"
        assert f.dv_total_mps == row["dv_total_mps"]
        assert f.miss_m == row["miss_m"]
        assert f.range_min_m == row["range_min_m"]
        assert f.burns["dv_mps"].sum() == pytest.approx(row["dv_total_mps"], rel=1e-12)
        again = ds.replay(run)
        assert again.dataset_dv_total_mps == row["dv_total_mps"] == again.dv_total_mps
        assert again.burns.equals(f.burns)
        text = cli("replay", str(ds.path), str(run)).stdout
        assert f"dv_total {f.dv_total_mps:.9f} m/s" in text
        table = [t for t in map(str.split, text.splitlines()) if len(t) == 8 and t[0].isdigit()]
        assert len(table) == 16
        assert [float(t[5]) for t in table] == [round(x, 6) for x in f.burns["dv_mps"]]
        assert [float(t[1]) for t in table] == pytest.approx(
            [round((x * x + y * y + z * z) ** 0.5 / 1e3, 4) for x, y, z in
             f.burns.select("x_m", "y_m", "z_m").rows()], abs=1e-4)
    # Burn times are the plan's: 16 a revolution.
    period = f.burns["t_s"][0] * 16
    assert f.burns["t_s"].to_list() == pytest.approx([period * k / 16 for k in range(1, 17)])


def test_a_numerical_failure_is_a_status_not_an_exception(tmp_path: pathlib.Path) -> None:
    f = rpod.fly("nmc", size_km=2000, impulses=8, altitude_km=200)
    assert f.status == "below-surface" and f.dv_total_mps is None and f.reason
    ds = rpod.run(
        {"name": "low", "seed": 1, "scenario": [
            {"maneuver": "nmc", "size_km": [1, 2000], "impulses": 8, "altitude_km": 200}]},
        tmp_path / "low", progress=False,
    )
    assert ds.report is not None and ds.report.failed == 1
    assert sorted(ds.runs().collect()["status"]) == ["below-surface", "ok"]


def bad_cases() -> list[pathlib.Path]:
    return sorted(p for p in BAD.iterdir() if (p / "expect.json").exists()) if BAD.exists() else []


@pytest.mark.skipif(not bad_cases(), reason=f"no cases in {BAD}: `cargo test` writes them")
@pytest.mark.parametrize("case", bad_cases(), ids=lambda p: p.name)
def test_every_bad_input_of_the_command_line_raises_the_same_manifest_error(
    case: pathlib.Path, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    expect = json.loads((case / "expect.json").read_text())
    shutil.copy(case / "bad.toml", tmp_path / "bad.toml")
    monkeypatch.chdir(tmp_path)
    for call in (lambda: rpod.check("bad.toml"), lambda: rpod.run("bad.toml", "out", progress=False)):
        with pytest.raises(rpod.ManifestError) as e:
            call()
        assert isinstance(e.value, ValueError)
        assert str(e.value) == expect["message"]
        assert e.value.file == "bad.toml"
        # (The command line's test leaves the line unchecked where it gives none.)
        assert expect["line"] is None or e.value.line == expect["line"]
        assert expect["key"] in str(e.value)
        # The key the command line named, as an attribute (None where it named none: a syntax error).
        named = re.search(r"key `([^`]*)`", expect["message"])
        assert e.value.key == (named.group(1) if named else None)
        assert e.value.why in str(e.value)
        assert expect["what"] in str(e.value).lower()
        assert e.value.exit_status == 2
    assert sorted(os.listdir(tmp_path)) == ["bad.toml"], "nothing written"


def test_a_dict_error_names_the_key_and_no_line() -> None:
    with pytest.raises(rpod.ManifestError) as e:
        rpod.check({"name": "x", "seed": 1, "scenario": [{"maneuver": "nmc", "siz_km": 3}]})
    assert e.value.key == "scenario[1].siz_km" and e.value.line is None
    assert e.value.file == "<dict>" and "unknown key" in e.value.why
    with pytest.raises(rpod.ManifestError) as e:
        rpod.check({"name": "x", "seed": object()})
    assert e.value.key == "seed"

def test_bad_arguments_raise_manifest_errors_naming_them(tmp_path: pathlib.Path) -> None:
    for kwargs, key in (({"threads": 0}, "threads"), ({"threads": -1}, "threads"),
                        ({"threads": "4"}, "threads"), ({"shard": (1, 2, 3)}, "shard"),
                        ({"shard": "3/2"}, "shard"), ({"resume": True, "force": True}, None)):
        with pytest.raises(rpod.ManifestError) as e:
            rpod.run(PRECISION, tmp_path / "never", progress=False, **kwargs)
        assert e.value.key == key, (kwargs, str(e.value))
    with pytest.raises(rpod.ManifestError) as e:
        rpod.fly("nmc", run=-1, size_km=1, impulses=8, altitude_km=2000)
    assert e.value.key == "run"
    assert not (tmp_path / "never").exists()
    # A folder that is no dataset is the folder's fault.
    with pytest.raises(rpod.DatasetError) as e2:
        rpod.open(tmp_path / "typo")
    assert e2.value.exit_status == 2


def test_numpy_values_and_tuples_are_manifest_values(tmp_path: pathlib.Path) -> None:
    np = pytest.importorskip("numpy")
    m = {"name": "np", "seed": 1, "scenario": [{"maneuver": ("nmc",), "size_km": np.logspace(0, 2, 3),
                                                 "impulses": np.int64(8), "altitude_km": 2000.0}]}
    c = rpod.check(m)
    assert c.cells == 3 and c.table["size_km"].to_list() == [1.0, 10.0, 100.0]


def test_an_interrupted_sweep_raises_keyboardinterrupt_and_resumes_to_the_same_bytes(
    tmp_path: pathlib.Path, precision_cli: pathlib.Path
) -> None:
    out = tmp_path / "killed"
    sent: list[int] = []

    def interrupt_once_runs_are_done(done: int, total: int, finished: bool) -> None:
        if done > 0 and not sent:
            sent.append(done)
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        rpod.run(PRECISION, out, progress=interrupt_once_runs_are_done)
    assert sent
    done = sorted((out / "runs").glob("part-*.parquet"))
    assert 0 < len(done) < len(list((precision_cli / "runs").glob("part-*.parquet")))
    assert not (out / "COMPLETE").exists()
    # What is there is whole; the dataset opens as the partial one it is.
    assert not rpod.open(out).complete
    ds = rpod.run(None, out, resume=True, progress=False)
    assert ds.report is not None and ds.report.runs_skipped > 0
    assert files(out) == files(precision_cli)


def test_the_gil_is_released_while_the_engine_runs(tmp_path: pathlib.Path) -> None:
    ticks = 0
    running = True

    def count() -> None:
        nonlocal ticks
        while running:
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    start = time.monotonic()
    rpod.run(PRECISION, tmp_path / "p", progress=False)
    secs = time.monotonic() - start
    running = False
    t.join()
    # Held for the sweep, the GIL would leave the counter a handful of ticks.
    assert ticks > 100 * secs, (ticks, secs)


def test_a_damaged_dataset_is_refused_until_resumed(tmp_path: pathlib.Path) -> None:
    ds = rpod.run(DISPERSED, tmp_path / "d", progress=False)
    part = sorted((ds.path / "runs").glob("part-*.parquet"))[0]
    part.write_bytes(part.read_bytes()[:-100])
    for call in (lambda: rpod.open(ds.path), lambda: rpod.plot(ds.path),
                 lambda: rpod.regress(ds.path, ds.path)):
        with pytest.raises(rpod.DatasetError) as e:
            call()
        assert "truncated" in str(e.value) and "repair" in str(e.value)
        assert e.value.dir == str(ds.path)
    healed = rpod.run(None, ds.path, resume=True, progress=False)
    assert healed.report is not None and healed.report.healed
    assert rpod.open(ds.path).complete


def test_check_regress_lincov_sensitivity_and_plot(tmp_path: pathlib.Path) -> None:
    c = rpod.check(PRECISION)
    said = cli("check", str(PRECISION)).stdout
    most = "at most " if c.runs_bounded else ""
    assert f"{c.scenarios} scenarios, {c.cells} cells, {most}{c.runs} runs" in said
    assert c.table.height == c.cells and c.text in said
    assert c.stopping[0] is not None
    a = rpod.run(DISPERSED, tmp_path / "a", progress=False)
    r = rpod.regress(a.path, a.path)
    assert r.passed and r.exit_status == 0 and r.report.startswith("consistent")
    assert r.report == cli("regress", str(a.path), str(a.path)).stdout
    budget = ROOT / "experiments" / "error-budget.toml"
    lc = rpod.lincov(budget, tmp_path / "lc")
    assert cli("lincov", str(budget), "--out", str(tmp_path / "lc-cli")).returncode == 0
    assert lc.equals(pl.read_parquet(tmp_path / "lc-cli" / "lincov.parquet"))
    sens = {"name": "sens", "seed": 3, "samples": 64, "sensitivity": True, "scenario": [
        {"maneuver": "nmc", "size_km": 10, "impulses": 16, "altitude_km": 2000,
         "dispersion": {"initial_position_m": 10.0, "burn_magnitude": 0.01}}]}
    s = rpod.run(sens, tmp_path / "sens", progress=False)
    shutil.copytree(s.path, tmp_path / "sens-cli")
    assert cli("sensitivity", str(tmp_path / "sens-cli")).returncode == 0
    assert s.sensitivity().equals(pl.read_parquet(tmp_path / "sens-cli" / "sensitivity.parquet"))
    figures = rpod.plot(a.path)
    assert figures and all(f.exists() for f in figures)
    page = a.write_report()
    assert page == a.path / "report.html" and "rpod report: dispersed" in page.read_text()
    with pytest.raises(rpod.ManifestError) as e:
        rpod.regress(a.path, a.path, alpha=2.0)
    assert e.value.key == "alpha"
    with pytest.raises(rpod.DatasetError) as e2:
        rpod.run(DISPERSED, a.path, progress=False)
    assert "force=True" in str(e2.value) and e2.value.exit_status == 2
    assert a.to_pandas("summary").shape == a.summary().shape
