"""The Python package against the CLI it wraps: the same numbers to the last bit, the same
tables, its errors' attributes, Ctrl-C and the GIL. Run by .ci/run: `pytest python/tests`."""

import os
import signal
import sys
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import fours

REPO = Path(__file__).resolve().parents[2]
FOURS = Path(os.environ.get("FOURS_BIN", REPO / "target" / "release" / "fours"))
TABLE_2_3 = REPO / "scenes/thesis/table-2.3-closed-loop.toml"
SIS = REPO / "scenes/thesis/fig-6.6-4s-sis-gamma-0.5.toml"
LONG = REPO / "scenes/thesis/fig-3.7-extended.toml"


def cli(*args, cwd=REPO):
    out = subprocess.run([str(FOURS), *map(str, args)], cwd=cwd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


def bits(column):
    return np.asarray(column, dtype=np.float64).view(np.uint64)


def test_table_2_3_samples_equal_the_cli_csv_to_the_last_bit(tmp_path):
    cli("run", TABLE_2_3, "--no-record", "--csv", tmp_path / "cli.csv")
    r = fours.run(TABLE_2_3)
    # The CLI's CSV read by Python's own float(): exact, no pandas parser in between.
    lines = (tmp_path / "cli.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert list(r.samples.columns) == header == ["t", "x1", "v1", "x2", "u1", "u2", "s1", "s2"]
    rows = [[float(x) for x in line.split(",")] for line in lines[1:]]
    assert len(r.samples) == len(rows) == 15916
    for k, name in enumerate(header):
        want = np.array([row[k] for row in rows])
        assert np.array_equal(bits(r.samples[name]), bits(want)), name
    assert r.samples.attrs["units"]["x1"] == "m" and r.samples.attrs["units"]["t"] == "s"
    # The summary is the one `fours run` prints; its metrics are the run's.
    printed = cli("run", TABLE_2_3, "--no-record")
    assert r.summary.splitlines()[0] == printed.splitlines()[0]
    assert r.metrics["switches"] == 2898
    assert abs(r.metrics["x1_rms"] - np.sqrt(np.mean(np.square(r.samples.x1)))) < 1e-3 * r.metrics["x1_rms"]
    assert (r.events.text.str.startswith("switch to S")).sum() == r.metrics["switches"]
    assert r.recordings == []


def test_every_signal_with_its_unit(tmp_path):
    r = fours.run(TABLE_2_3, signals="all")
    units = r.samples.attrs["units"]
    assert units["displacement/x1"] == "m" and units["force/disturbance"] == "N"
    assert units["energy/kinetic"] == "J"
    csv = fours.run(TABLE_2_3).samples
    # The recorded frames are the CSV's rows: the same x1, bit for bit.
    assert np.array_equal(bits(r.samples["displacement/x1"]), bits(csv.x1))


def test_a_scene_as_a_dict_runs_as_its_file():
    scene = fours.load_scene(TABLE_2_3)
    assert scene["plant"]["kind"] == "ideal" and scene["sampling"]["eta_s"] == 1000
    a, b = fours.run(scene, name="table-2.3"), fours.run(TABLE_2_3)
    assert a.metrics == b.metrics
    scene["sampling"]["eta_s"] = 500
    assert fours.run(scene).metrics == fours.run(TABLE_2_3, set={"sampling.eta_s": 500}).metrics


def test_a_sweep_from_python_equals_fours_sweep(tmp_path):
    grid = ["--vary", "base.eta_d=0.5:4:4:log", "--vary", "initial.gamma=-0.5:0:3",
            "--metric", "x_s_max,x_r_max,switches", "--no-plot"]
    cli("sweep", SIS, *grid, "--out", tmp_path / "cli")
    df = fours.sweep(SIS, vary=["base.eta_d=0.5:4:4:log", "initial.gamma=-0.5:0:3"],
                     metric=["x_s_max,x_r_max,switches"], no_plot=True, out=tmp_path / "py")
    name = SIS.stem + ".csv"
    assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    assert len(df) == 12 and list(df.columns[:3]) == ["run", "base.eta_d", "initial.gamma"]
    assert df.equals(pd.read_csv(tmp_path / "cli" / name, **fours._EXACT))


def test_lists_are_the_clis():
    laws = [line.split()[0] for line in cli("laws").splitlines() if not line.startswith(" ")]
    assert list(fours.laws().law) == laws
    scenes = fours.scenes()
    listed = [line.split()[0] for line in cli("list").splitlines()]
    assert list(scenes.scene) == listed
    assert scenes.error.isna().all()
    metrics = fours.metrics()
    assert "x1_rms" in set(metrics.metric) and metrics.description.str.len().min() > 0


def test_errors_carry_file_line_key_and_rule():
    with pytest.raises(fours.SceneError) as e:
        fours.run(TABLE_2_3, set={"plant.m1": -1})
    err = e.value
    assert Path(err.file) == TABLE_2_3
    line = next(i + 1 for i, l in enumerate(TABLE_2_3.read_text().splitlines()) if l.startswith("m1"))
    assert err.line == line
    assert err.key == "plant.m1"
    assert "> 0" in err.allowed
    assert str(err).startswith(f"{TABLE_2_3}:{line}: plant.m1: ")
    # A command's error names the scene's file and key too.
    with pytest.raises(fours.SceneError) as e:
        fours.sweep(SIS, vary=["base.nope=0:1:2"], no_plot=True)
    assert Path(e.value.file).resolve() == SIS and e.value.key == "base.nope"
    assert e.value.allowed.startswith("unknown field `nope`")
    with pytest.raises(fours.SceneError) as e:
        fours.sweep(SIS, vary=["base.eta_d=0.5:4:4:log"], set={"plant.m1": -1}, no_plot=True)
    line = next(i + 1 for i, l in enumerate(SIS.read_text().splitlines()) if l.startswith("m1"))
    assert (e.value.key, e.value.line) == ("plant.m1", line) and "> 0" in e.value.allowed
    with pytest.raises(fours.SceneError):
        fours.run({"plant": {"kind": "ideal"}})
    with pytest.raises(fours.FoursError):
        fours.run(TABLE_2_3, signals="every")


def ctrl_c_after(seconds):
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


@pytest.fixture
def sigint_raises():
    """Python's own SIGINT handler, which it leaves out when started with SIGINT ignored (a
    background job of a script, as CI may start it)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_ctrl_c_from_a_thread_raises_keyboard_interrupt_and_keeps_what_ran(tmp_path, sigint_raises):
    start = time.monotonic()
    ctrl_c_after(0.5)
    with pytest.raises(KeyboardInterrupt) as e:
        fours.run(LONG, out=tmp_path, record=True)
    assert time.monotonic() - start < 30
    ran = e.value.run
    # Stopped inside the run, wherever this machine's speed had got it to by then.
    t_end = fours.load_scene(LONG)["run"]["t_end"]
    assert ran.interrupted and 0 < ran.samples.t.iloc[-1] < t_end
    # The CSV on disk is whole: every row complete, the same rows as the DataFrame's.
    kept = pd.read_csv(tmp_path / "fig-3.7-extended.csv", **fours._EXACT)
    assert kept.equals(ran.samples)
    assert sorted(p.suffix for p in ran.recordings) == [".mcap", ".rrd"]
    assert all(p.stat().st_size > 0 for p in ran.recordings)
    # A sweep stops too, its table holding every run that started.
    ctrl_c_after(1.0)
    with pytest.raises(KeyboardInterrupt):
        fours.sweep(REPO / "scenes/sweeps/rig-design-map.toml", out=tmp_path, no_plot=True, jobs=2)
    table = pd.read_csv(tmp_path / "rig-design-map.csv")
    assert 0 < len(table) < 90 and table.status.str.startswith("interrupted").any()


def test_the_gil_is_released_while_a_run_runs():
    spans = []

    def one():
        t0 = time.monotonic()
        # About half a second each here: long beside the ticks and the threads' start.
        fours.run(LONG, set={"run.t_end": 300000})
        spans.append((t0, time.monotonic()))

    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    # Python goes on beside the runs.
    ticks = 0
    while any(t.is_alive() for t in threads):
        ticks += 1
        time.sleep(0.01)
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = sorted(spans)
    # Both runs were under way at once: the second started before the first ended, and
    # overlapped it for most of its length.
    assert b0 < a1 and (min(a1, b1) - b0) > 0.5 * (b1 - b0), spans
    assert ticks > 10


def test_progress_shows_as_a_tqdm_bar_drawn_off_the_main_thread(monkeypatch):
    bars = []

    class Bar:  # records what tqdm would draw, and on which threads
        def __init__(self, total, unit, **_):
            self.total, self.unit, self.n, self.shown, self.closed = total, unit, 0, [], False
            self.threads = {threading.current_thread()}
            bars.append(self)

        def refresh(self):
            self.threads.add(threading.current_thread())
            self.shown.append((self.n, self.total))

        def close(self):
            self.threads.add(threading.current_thread())
            self.closed = True

    monkeypatch.setattr(fours, "_tqdm", Bar)
    # Long enough to outlast the bar's half second on a fast machine: 3·10⁵ s now takes
    # about that long here.
    fours.run(LONG, set={"run.t_end": 1000000})
    [bar] = bars
    assert bar.unit == "samples" and bar.closed
    done = [n for n, _ in bar.shown]
    assert done == sorted(done) and 0 < done[-1] <= bar.total
    # 10⁶ s at T_s = 2π/η_s (η_s = 1000, ω0 = 1 rad/s): the run's samples.
    assert bar.total == int(1000000 / (2 * np.pi / 1000)) == 159154943
    # Ctrl-C raises KeyboardInterrupt only on the main thread, and raised inside tqdm's two
    # locks it left one held: the next run's bars then waited for ever (a CI run hung so).
    assert threading.main_thread() not in bar.threads
    bars.clear()
    fours.run(LONG, set={"run.t_end": 300000}, progress=False)
    assert bars == []


def test_the_example_notebook_is_the_example_script():
    out = subprocess.run([sys.executable, str(REPO / "examples/python/make_notebook.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
