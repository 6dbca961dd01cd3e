"""Checks recordings with the official readers: rerun-sdk (rrd verify and a dataframe query)
and the mcap package. Usage: check_recordings.py DIR [KILLED [LIVE.rrd]]: DIR holds <name>.rrd,
<name>.mcap and <name>.csv written by the same runs. Each folder in KILLED is a run killed
with SIGKILL and then finished by `fours repair`: its <name>.rrd, <name>.mcap and run.csv,
with the files as the kill left them in before/. Every <name>.parquet in DIR (a sweep table)
is read with pyarrow and compared with <name>.csv cell by cell."""

import csv
import json
import math
import pathlib
import subprocess
import sys

import rerun as rr
from mcap.reader import make_reader


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {round(float(r["t"]) * 1e9): r for r in rows}


def check_rrd(rrd, rows, verify=True, missing=0):
    """x1 of every row of the .rrd equals the CSV's at the same time; all but `missing` of
    the CSV's rows are in the .rrd."""
    if verify:
        subprocess.run([str(pathlib.Path(sys.executable).with_name("rerun")), "rrd", "verify", str(rrd)], check=True, capture_output=True)
    with rr.server.Server(host="127.0.0.1", datasets={"runs": [str(rrd)]}) as srv:
        client = srv.client()
        ds = client.get_dataset("runs")
        table = ds.filter_contents(["/signals/displacement/x1"]).reader(index="sim_time").to_arrow_table()
    cols = [c for c in table.column_names if c.startswith("/signals/displacement/x1")]
    assert cols, f"{rrd}: no x1 column in {table.column_names}"
    times = table.column("sim_time").to_pylist()
    values = table.column(cols[0]).to_pylist()
    compared = 0
    for t, v in zip(times, values):
        if v is None:
            continue
        ns = t.value if hasattr(t, "value") else int(t.total_seconds() * 1e9) if hasattr(t, "total_seconds") else int(t)
        row = rows.get(ns)
        if row is None and missing:
            continue  # a killed run's CSV behind its .rrd
        assert row is not None, f"{rrd}: no CSV row at t = {ns} ns"
        x = v[0] if isinstance(v, list) else v
        assert abs(x - float(row["x1"])) <= 1e-9 * max(1.0, abs(x)), f"{rrd}: x1 {x} != {row['x1']}"
        compared += 1
    assert len(rows) - missing <= compared <= len(rows), f"{rrd}: compared {compared} of {len(rows)} rows"
    assert compared > 0, f"{rrd}: no rows compared"
    return compared


def check_mcap(path, rows):
    counts = {}
    last_time = {}
    schemas = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert message.log_time >= last_time.get(channel.topic, 0), f"{path}: {channel.topic} goes back in time"
            last_time[channel.topic] = message.log_time
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
            if channel.topic == "/signals/displacement":
                m = json.loads(message.data)
                row = rows[round(m["t"] * 1e9)]
                assert abs(m["x1"] - float(row["x1"])) <= 1e-9 * max(1.0, abs(m["x1"])), f"{path}: x1 differs"
        summary = reader.get_summary()
        attachments = list(reader.iter_attachments())
        metadata = list(reader.iter_metadata())
    assert counts.get("/signals/displacement") == len(rows), f"{path}: {counts}"
    assert schemas["/signals/displacement"] == ("fours.displacement", "jsonschema", "json"), schemas
    assert schemas["/tf"][0] == "foxglove.FrameTransform", schemas
    assert schemas["/scene"][0] == "foxglove.SceneUpdate", schemas
    if "/events" in schemas:
        assert schemas["/events"][0] == "foxglove.Log", schemas
    assert summary is not None and len(summary.channels) == len(counts), f"{path}: channels"
    assert any(a.name.endswith(".toml") for a in attachments), f"{path}: no scene attachment"
    assert any(m.name == "fours" and "git_revision" in m.metadata for m in metadata), f"{path}: no metadata"
    return sum(counts.values())


def streamed_messages(path):
    """The messages the streaming reader gets to before a killed file's cut."""
    from mcap.reader import NonSeekingReader

    messages = 0
    with open(path, "rb") as f:
        try:
            for _schema, _channel, _message in NonSeekingReader(f).iter_messages(log_time_order=False):
                messages += 1
        except Exception:  # the cut-off chunk
            pass
    return messages


def check_repaired(folder):
    """A killed run finished by `fours repair`: the .rrd verifies, the MCAP has its summary
    and every message the killed file had, the CSV every whole line of the killed one, and
    the .rrd's x1 values equal the CSV's (which a kill can leave up to one flush behind)."""
    before = folder / "before"
    rrd = next(folder.glob("*.rrd"))
    mcap = rrd.with_suffix(".mcap")
    killed = streamed_messages(before / mcap.name)
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        attachments = list(reader.iter_attachments())
        metadata = list(reader.iter_metadata())
    assert summary is not None, f"{mcap}: no summary"
    assert summary.statistics.message_count == killed > 1000, (summary.statistics.message_count, killed)
    assert attachments and metadata, f"{mcap}: attachments or metadata lost"
    partial = (before / "run.csv.partial").read_bytes()
    whole = partial[: partial.rfind(b"\n") + 1]
    assert (folder / "run.csv").read_bytes() == whole, f"{folder}: the CSV is not the killed one's whole lines"
    assert not (folder / "run.csv.partial").exists()
    rows = read_csv(folder / "run.csv")
    # The CSV is written row by row, the .rrd every 4096 rows: a kill during a flush leaves
    # it up to two flushes behind.
    n = check_rrd(rrd, rows, missing=2 * 4096)
    return killed, len(rows), n


def check_sweep(parquet):
    import pyarrow.parquet as pq

    table = pq.read_table(parquet).to_pylist()
    with open(parquet.with_suffix(".csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(table) == len(rows) > 0, (len(table), len(rows))
    for got, want in zip(table, rows):
        assert list(got) == list(want), (list(got), list(want))
        for k, v in want.items():
            g = got[k]
            if isinstance(g, float):
                w = float(v)
                assert g == w or (math.isnan(g) and math.isnan(w)), (k, g, v)
            else:
                assert str(g) == v, (k, g, v)
    return len(rows)


def main(folder, killed=None, live=None):
    folder = pathlib.Path(folder)
    checked = 0
    if live:
        # Saved by a viewer's gRPC server that was stopped, so it has no footer to verify.
        live_rrd, live_csv = pathlib.Path(live), pathlib.Path(live).with_suffix(".csv")
        n = check_rrd(live_rrd, read_csv(live_csv), verify=False)
        print(f"ok live stream: {n} x1 values received by the viewer match the CSV")
        checked += 1
    if killed:
        for case in sorted(p for p in pathlib.Path(killed).iterdir() if p.is_dir()):
            messages, rows, values = check_repaired(case)
            print(f"ok killed and repaired {case.name}: {messages} MCAP messages, {rows} CSV rows, {values} .rrd x1 values match, rrd verified")
            checked += 1
    for rrd in sorted(p for p in folder.glob("*.rrd") if p.with_suffix(".csv").exists()):
        rows = read_csv(rrd.with_suffix(".csv"))
        n_rrd = check_rrd(rrd, rows)
        n_mcap = check_mcap(rrd.with_suffix(".mcap"), rows)
        print(f"ok {rrd.stem}: {n_rrd} x1 values match the CSV, {n_mcap} MCAP messages")
        checked += 1
    for parquet in sorted(folder.glob("*.parquet")):
        n = check_sweep(parquet)
        print(f"ok sweep {parquet.stem}: {n} Parquet rows match the CSV")
        checked += 1
    assert checked > 0, f"no recordings in {folder}"
    print(f"{checked} passed, 0 failed")


if __name__ == "__main__":
    main(*sys.argv[1:])
