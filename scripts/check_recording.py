#!/usr/bin/env python3
"""Acceptance check of truckbench recordings with the Python rerun-sdk of the same version.

Checks that each .rrd
  1. passes `rerun rrd verify` (the viewer's own loader interprets every chunk),
  2. holds one recording store with the road geometry, and per run the tractor transforms and
     the cross-track-error series on both timelines (sim_time, station_mm), with finite values,
  3. carries an activated blueprint whose two 3D views have eye controls (they look through the
     chase and top cameras logged with each run).

Usage (CI may run it optionally; it needs `pip install rerun-sdk==0.36.3`):
    cargo run --release --example record_synthetic -- /tmp/rrd
    python3 scripts/check_recording.py /tmp/rrd/synthetic_arc.rrd [--run clothoid ...]
Exit code 0 when every file passes; the failures are printed otherwise.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import shutil
import subprocess
import sys
from collections import defaultdict

REQUIRED_VERSION = "0.36.3"
ROAD = ["/road/centreline", "/road/lane_edges", "/road/mesh"]
TIMELINES = ["sim_time", "station_mm"]


def rerun_cli() -> str:
    """The `rerun` next to this interpreter (a venv), else the one on PATH."""
    local = pathlib.Path(sys.executable).with_name("rerun")
    return str(local) if local.exists() else (shutil.which("rerun") or "rerun")


def check(path: pathlib.Path, runs: list[str]) -> list[str]:
    import pyarrow.compute as pc
    import rerun as rr
    from rerun.experimental import RrdReader

    problems: list[str] = []
    if rr.__version__ != REQUIRED_VERSION:
        problems.append(f"rerun-sdk {rr.__version__} installed, recordings are written by {REQUIRED_VERSION}")

    verify = subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True)
    if verify.returncode != 0:
        problems.append(f"`rerun rrd verify` failed: {verify.stderr.strip()[-500:]}")

    reader = RrdReader(path)
    recordings, blueprints = reader.recordings(), reader.blueprints()
    if len(recordings) != 1:
        return problems + [f"expected 1 recording store, found {len(recordings)}"]

    static_rows: dict[str, int] = defaultdict(int)
    rows: dict[tuple[str, str], int] = defaultdict(int)
    cte_values: dict[str, list[float]] = defaultdict(list)
    for chunk in reader.stream(store=recordings[0]):
        entity = chunk.entity_path
        if chunk.is_static:
            static_rows[entity] += chunk.num_rows
            continue
        for timeline in chunk.timeline_names:
            rows[(entity, timeline)] += chunk.num_rows
        if entity.startswith("/plots/cte_m/"):
            batch = chunk.to_record_batch()
            column = next(
                (batch.column(i) for i, f in enumerate(batch.schema) if f.name.endswith("Scalars:scalars")), None
            )
            if column is None:
                problems.append(f"{entity}: no Scalars column")
                continue
            cte_values[entity].extend(v for v in pc.list_flatten(column).to_pylist())

    for entity in ROAD:
        if static_rows[entity] == 0:
            problems.append(f"{entity}: missing")

    logged_runs = sorted({e.split("/")[2] for (e, _) in rows if e.startswith("/runs/")})
    for run in runs:
        if run not in logged_runs:
            problems.append(f"run `{run}` not in the recording (runs: {logged_runs})")
    if not logged_runs:
        problems.append("no run logged under /runs")
    for run in logged_runs:
        tractor = f"/runs/{run}/tractor"
        cte = f"/plots/cte_m/{run}/steer_axle"
        for timeline in TIMELINES:
            if rows[(tractor, timeline)] == 0:
                problems.append(f"{tractor}: no transforms on {timeline}")
            if rows[(cte, timeline)] == 0:
                problems.append(f"{cte}: no rows on {timeline}")
        if rows[(cte, "sim_time")] < rows[(tractor, "sim_time")]:
            problems.append(f"{cte}: fewer samples than the decimated poses")
        bad = [v for v in cte_values[cte] if v is None or not math.isfinite(v)]
        if bad:
            problems.append(f"{cte}: {len(bad)} non-finite values")
        print(
            f"  run {run}: {rows[(cte, 'sim_time')]} CTE samples, {rows[(tractor, 'sim_time')]} poses, "
            f"max |CTE| {max((abs(v) for v in cte_values[cte] if v is not None), default=float('nan')):.3f} m"
        )

    if not blueprints:
        problems.append("no blueprint store")
    else:
        bp_entities = {chunk.entity_path for chunk in reader.stream(store=blueprints[0])}
        eyes = [e for e in bp_entities if e.endswith("/EyeControls3D")]
        if "/viewport" not in bp_entities:
            problems.append("blueprint has no /viewport")
        if len(eyes) != 2:
            problems.append(f"blueprint has {len(eyes)} EyeControls3D properties, expected 2")
    return problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("rrd", nargs="+", type=pathlib.Path)
    parser.add_argument("--run", action="append", default=[], help="a run prefix that must be present")
    args = parser.parse_args()
    failed = 0
    for path in args.rrd:
        print(f"{path}:")
        problems = check(path, args.run)
        for p in problems:
            print(f"  FAIL {p}")
        if problems:
            failed += 1
        else:
            print("  ok")
    print(f"{len(args.rrd) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
