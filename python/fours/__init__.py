"""The 4S simulator from Python: runs, sweeps, solves and fits as pandas DataFrames.

    import fours
    r = fours.run("scenes/thesis/table-2.3-closed-loop.toml", set={"sampling.eta_s": 500})
    r.samples.plot(x="t", y=["x1", "u1", "u2"])
    print(r.metrics["x1_rms"], r.summary)

Every function is the `fours` command of the same name: the same scenes, keys, options (as
keyword arguments, `--max-runs` as `max_runs=`) and files. A run releases the GIL and Ctrl-C
stops it as it stops the CLI, keeping what it wrote; the KeyboardInterrupt then carries what ran
(`.run` of a run, the table on disk of a sweep).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import pandas as pd

from . import _native

try:
    from tqdm.auto import tqdm as _tqdm
except ImportError:  # tqdm is optional: no bar without it
    _tqdm = None

__version__ = _native.VERSION
SCENES_DIR = Path(_native.SCENES_DIR)
"""The scenes of this checkout."""
DEFAULT_SCENE = SCENES_DIR / _native.DEFAULT_SCENE
"""The scene `cargo run --release` runs."""

Scene = Union[str, "os.PathLike[str]", Mapping[str, Any]]
Overrides = Union[None, Mapping[str, Any], Sequence[str]]

__all__ = [
    "Run", "FoursError", "SceneError", "RunError", "run", "compare", "sweep", "solve", "fit",
    "merge", "scenes", "laws", "metrics", "load_scene", "SCENES_DIR", "DEFAULT_SCENE",
]


class FoursError(Exception):
    """An error of fours, carrying the CLI's message."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class SceneError(FoursError):
    """A scene, sweep, solve or option that is not valid: the file, the 1-based line and the
    dotted key at fault (when known), and the rule it breaks (`allowed`)."""

    def __init__(self, message: str, file: Optional[str] = None, line: Optional[int] = None,
                 key: Optional[str] = None, allowed: Optional[str] = None):
        super().__init__(message)
        self.file, self.line, self.key, self.allowed = file, line, key, allowed


class RunError(FoursError):
    """A run or command that started and failed (an output it cannot write, a diverged state)."""

    def __init__(self, message: str, exit_code: Optional[int] = None):
        super().__init__(message)
        self.exit_code = exit_code


def _raise(e: "_native.NativeError"):
    kind, message, file, line, key, rule = e.args
    if kind == "scene":
        raise SceneError(message, file=file, line=line, key=key, allowed=rule) from None
    raise RunError(message) from None


@dataclass
class Run:
    """A run: its samples (the CSV's columns, or every recorded signal), metrics, events, the
    summary `fours run` prints and the recordings it wrote."""

    samples: pd.DataFrame
    metrics: Dict[str, float]
    events: pd.DataFrame
    summary: str
    recordings: List[Path] = field(default_factory=list)
    interrupted: bool = False
    diverged: Optional[str] = None

    def __repr__(self) -> str:
        return f"<fours.Run {len(self.samples)} rows, {len(self.metrics)} metrics>\n{self.summary}"


class _Bar:
    """A tqdm bar for work that goes on for over half a second, when tqdm is installed. The
    native side calls it with (done, total) while the work runs; a thread of its own draws
    the bar. Not the caller's thread: on the main thread Ctrl-C's KeyboardInterrupt can be
    raised anywhere, inside tqdm's locks too, and would leave them held, every later bar of the
    process then waiting for ever. Signal handlers never run on other threads."""

    def __init__(self, unit: str, wanted: Optional[bool]):
        self.unit, self.progress = unit, (0, 0)
        self.ended = threading.Event()
        on = _tqdm is not None and wanted is not False
        self.drawer = threading.Thread(target=self._draw, name="fours-progress", daemon=True) if on else None

    def __call__(self, done: int, total: int) -> None:
        self.progress = (done, total)

    def _draw(self) -> None:
        bar, start = None, time.monotonic()
        while not self.ended.wait(0.05):
            done, total = self.progress
            if total == 0 or (bar is None and time.monotonic() - start < 0.5):
                continue
            if bar is None:
                bar = _tqdm(total=total, unit=self.unit, unit_scale=True, leave=False)
            bar.total, bar.n = total, done
            bar.refresh()
        if bar is not None:
            bar.close()

    def __enter__(self) -> "_Bar":
        if self.drawer is not None:
            self.drawer.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.drawer is not None:
            self.ended.set()
            self.drawer.join()


def _value(v: Any) -> str:
    """A `--set` value as TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(v)


def _set(set: Overrides) -> List[str]:
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_value(v)}" for k, v in set.items()]
    return [str(s) for s in set]


def _scene(scene: Scene, name: Optional[str]):
    """(path, TOML text or None): a file, or a dict read as if from <cwd>/<name>.toml."""
    if isinstance(scene, Mapping):
        path = str(Path.cwd() / f"{name or 'scene'}.toml")
        try:
            return path, _native.scene_toml(json.dumps(scene), path)
        except _native.NativeError as e:
            _raise(e)
    return os.fspath(scene), None


def _make_run(d: dict, csv: Path, signals: str) -> Run:
    if signals == "all":
        columns = {"n": d["frame_n"], "t": d["frame_t"]}
        columns.update(zip(d["signal_names"], d["frame_columns"]))
        samples = pd.DataFrame(columns)
        samples.attrs["units"] = {"n": "1", "t": "s", **dict(zip(d["signal_names"], d["signal_units"]))}
    else:
        samples = _read_table(csv)
        samples.attrs["units"] = dict(zip(samples.columns, d["csv_units"]))
    events = pd.DataFrame(d["events"], columns=["n", "t", "level", "text"])
    events.attrs["units"] = {"n": "1", "t": "s"}
    return Run(samples=samples, metrics=dict(d["metrics"]), events=events, summary=d["summary"],
               recordings=[Path(p) for p in d["recordings"]], interrupted=d["interrupted"],
               diverged=d["diverged"])


# Every number as the CLI wrote it, to the last bit: pandas 3 parses so by default and
# deprecates the option that pandas 1 and 2 need for it.
_EXACT = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def _read_table(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, **_EXACT)


def run(scene: Scene = DEFAULT_SCENE, set: Overrides = None, record: bool = False,
        out: Optional[Union[str, "os.PathLike[str]"]] = None, signals: str = "csv", *,
        name: Optional[str] = None, force: bool = False, progress: Optional[bool] = None) -> Run:
    """Run a scene (a file, or a dict as `load_scene` gives) and return its `Run`.

    set: overrides, {"sampling.eta_s": 500} or ["sampling.eta_s=500"].
    record: write the `.rrd` and `.mcap` recordings into `out` (default `recordings/`).
    out: a folder that also keeps the samples' CSV, `<scene>.csv`.
    signals: "csv" for the CSV's columns (t, x1, v1, x2, u1, u2, s1, s2, SI units), "all" for
        every recorded signal of the plant (`group/name` columns). Units are in
        `samples.attrs["units"]`.
    name: a dict scene's name (its outputs' file names; default "scene").
    force: run even when the estimate is over an hour or 10 GB of outputs.
    progress: a tqdm bar of the samples (default: when tqdm is installed and the run takes
        over half a second).
    """
    if signals not in ("csv", "all"):
        raise SceneError(f"signals={signals!r}: give 'csv' or 'all'", key="signals",
                         allowed="'csv' or 'all'")
    path, text = _scene(scene, name)
    stem = Path(path).stem
    with tempfile.TemporaryDirectory(prefix="fours-") as tmp:
        folder = Path(out) if out is not None else None
        csv = (folder or Path(tmp)) / f"{stem}.csv"
        record_dir = folder or (Path("recordings") if record else Path(tmp))
        try:
            with _Bar("samples", progress) as bar:
                d = _native.run(path, text, _set(set), str(csv), str(record_dir), record,
                                signals == "all", force, bar)
        except _native.NativeError as e:
            _raise(e)
        except KeyboardInterrupt as e:
            ran = getattr(e, "fours_run", None)
            if ran is not None:
                e.run = _make_run(ran, csv, signals)
            raise
        return _make_run(d, csv, signals)


def _argv(command: str, positional: Sequence[str], options: Mapping[str, Any]) -> List[str]:
    """A command line from keyword arguments: max_runs=5 is --max-runs 5, a list repeats the
    option, True is a flag, None and False leave it out, set={...} becomes key=value items."""
    argv = [command, *positional]
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            argv.append(flag)
            continue
        if key == "set":
            values = _set(value)
        elif isinstance(value, Mapping):
            values = [f"{k}={v}" for k, v in value.items()]
        elif isinstance(value, (list, tuple)):
            values = [str(v) for v in value]
        else:
            values = [str(value)]
        for v in values:
            argv += [flag, v]
    return argv


def _cli(argv: List[str], progress: Optional[bool] = None) -> None:
    with _Bar("runs", progress) as bar:
        code, errors = _native.cli(argv, bar)
    if code != 0:
        message = "\n".join(errors) or f"fours {' '.join(argv)} exited with {code}"
        if code == 2:
            # The innermost "file[:line]: key: rule" of the message, as a scene error says it.
            at = _WHERE.search(message)
            if at is None:
                raise SceneError(message, allowed=message)
            line = int(at["line"]) if at["line"] else None
            raise SceneError(message, file=at["file"], line=line, key=at["key"], allowed=at["rule"])
        raise RunError(message, exit_code=code)


_WHERE = re.compile(r"(?P<file>[^\s:]+\.toml)(?::(?P<line>\d+))?: (?P<key>[\w.\[\]-]+): (?P<rule>[^\n]*)")


def _files(scenes: Union[Scene, Sequence[Scene]], tmp: str, name: Optional[str]) -> List[str]:
    """Scene files for a command line: a dict is written into `tmp` as <name>.toml."""
    if isinstance(scenes, (str, os.PathLike, Mapping)):
        scenes = [scenes]
    files = []
    for i, s in enumerate(scenes):
        path, text = _scene(s, name)
        if text is not None:
            path = str(Path(tmp) / (f"{name or 'scene'}-{i}.toml" if len(scenes) > 1 else f"{name or 'scene'}.toml"))
            Path(path).write_text(text)
        files.append(path)
    return files


def _name(files: List[str], name: Optional[str]) -> str:
    return name or (Path(files[0]).stem if len(files) == 1 else "sweep")


def _command(command: str, scenes: Union[Scene, Sequence[Scene]], out, name: Optional[str],
             options: Dict[str, Any], table=lambda n: f"{n}.csv") -> pd.DataFrame:
    """Runs the command on the scenes into `out` as `name`, and reads its table."""
    with tempfile.TemporaryDirectory(prefix="fours-") as tmp:
        files = _files(scenes, tmp, name)
        n = _name(files, name)
        progress = options.pop("progress", None)
        _cli(_argv(command, files, {**options, "out": str(out), "name": n}), progress)
        return _read_table(Path(out) / table(n))


def sweep(scenes: Union[Scene, Sequence[Scene]], *, out: Union[str, "os.PathLike[str]"] = "recordings/sweeps",
          name: Optional[str] = None, **options: Any) -> pd.DataFrame:
    """`fours sweep`: the table of a grid of runs, a row per run.

    scenes: scene files (or dicts), or one sweep file.
    options: the CLI's, e.g. vary=["base.eta_d=0.05:20:100:log"], variant=["gap-0.4:
        rig.air_gap=0.4e-3"], samples=64, dist=["plant.k1=normal:0.15:0.003"],
        metric=["x1_rms"], set={...}, jobs=2, shard="0/4", parquet=True, no_plot=True;
        progress=False hides the tqdm bar of the runs.
    The table (and its figures) are written into `out` as the CLI writes them.
    """
    shard = options.get("shard")
    return _command("sweep", scenes, out, name, options,
                    lambda n: f"{n}.shard-{shard.replace('/', '-of-')}.csv" if shard else f"{n}.csv")


def merge(shards: Sequence[Union[str, "os.PathLike[str]"]], table: Union[str, "os.PathLike[str]"],
          **options: Any) -> pd.DataFrame:
    """`fours merge`: a sweep's shards joined into the table of the whole sweep."""
    _cli(_argv("merge", [os.fspath(s) for s in shards], {**options, "table": os.fspath(table)}))
    return _read_table(Path(table))


def solve(scenes: Union[Scene, Sequence[Scene]], *, out: Union[str, "os.PathLike[str]"] = "recordings/solves",
          name: Optional[str] = None, **options: Any) -> pd.DataFrame:
    """`fours solve`: the table of its runs (the keys tried, the targets' metrics, the error).

    options: free=["plant.coulomb1=0.0087"], target=["coulomb_lines=0.0087"], tol=1e-6,
        set={...}, step=1e-4, max_runs=200, jobs=2. The last row with status "ok" and the
        smallest error holds the keys found; a solve that misses its targets raises RunError.
    """
    return _command("solve", scenes, out, name, options)


def fit(scene: Scene, *, out: Union[str, "os.PathLike[str]"] = "recordings/fits",
        name: Optional[str] = None, **options: Any) -> pd.DataFrame:
    """`fours fit`: fits keys to the scene's [measured] log; the table of its runs. The fitted
    scene is <out>/<name>.fitted.toml (`load_scene` reads it).

    options: free=["plant.k1=0.1"], set={...}, measured="log.csv", jobs=2, ...
    """
    return _command("fit", scene, out, name, options)


def compare(scene: Scene, measured: Optional[Union[str, "os.PathLike[str]"]] = None,
            set: Overrides = None, *, name: Optional[str] = None) -> pd.DataFrame:
    """`fours compare`: the run against its scene's [measured] log (or `measured`), a row per
    compared signal: rms, max_error, nrmse, fit [%] and lag [s]."""
    overrides = _set(set)
    if measured is not None:
        overrides.append("measured.file=" + json.dumps(str(Path(measured).resolve())))
    path, text = _scene(scene, name)
    with tempfile.TemporaryDirectory(prefix="fours-") as tmp:
        try:
            d = _native.compare(path, text, overrides, str(Path(tmp) / "compare.csv"))
        except _native.NativeError as e:
            _raise(e)
    table = pd.DataFrame(d["signals"], columns=["signal", "column", "rms", "max_error", "nrmse",
                                                 "fit", "lag"])
    table.attrs["log"] = d["log"]
    table.attrs["compared"] = d["compared"]
    return table


def scenes(dir: Optional[Union[str, "os.PathLike[str]"]] = None) -> pd.DataFrame:
    """The scene, sweep, solve and study files under `dir` (the checkout's scenes/ by default),
    as `fours list` lists them: path, description, error."""
    folder = Path(dir) if dir is not None else SCENES_DIR
    return pd.DataFrame(_native.scenes(str(folder)), columns=["scene", "description", "error"])


def laws() -> pd.DataFrame:
    """The switching laws a scene's [law] kind can name, as `fours laws` lists them."""
    return pd.DataFrame(_native.laws(), columns=["law", "summary"])


def metrics() -> pd.DataFrame:
    """The metrics a run can report, as `fours sweep --metric help` lists them."""
    return pd.DataFrame(_native.metrics(), columns=["metric", "description"])


def load_scene(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """A scene file as a dict, to change in code and give to `run` or `sweep`."""
    try:
        return json.loads(_native.scene_json(os.fspath(path)))
    except _native.NativeError as e:
        _raise(e)
