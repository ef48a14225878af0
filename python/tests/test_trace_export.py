"""`truckbench run --trace parquet`: the trace file read back with pyarrow has the documented
columns, one row per sample, and the steer-axle CTE RMS of results.json.

The binary is $TRUCKBENCH_BIN, else target/release/truckbench of this checkout; the test is
skipped when pyarrow is not installed or the binary is not built.
"""

import json
import math
import os
import pathlib
import re
import subprocess

import pytest

pq = pytest.importorskip("pyarrow.parquet")

REPO = pathlib.Path(__file__).resolve().parents[2]
WHEELS = ["steer_left", "steer_right", "drive_left", "drive_right", "trailer_left", "trailer_right"]


def truckbench_bin():
    path = pathlib.Path(os.environ.get("TRUCKBENCH_BIN", REPO / "target" / "release" / "truckbench"))
    if not path.is_file():
        pytest.skip(f"no truckbench binary at {path} (build it or set TRUCKBENCH_BIN)")
    return path


def documented_columns():
    """Column names of docs/trace-columns.md, the <wheel> group expanded for each wheel."""
    doc = (REPO / "docs" / "trace-columns.md").read_text(encoding="utf-8")
    names = re.findall(r"^\| `([^`]+)` \|", doc, flags=re.MULTILINE)
    out = []
    for n in names:
        if "<wheel>" in n:
            continue
        out.append(n)
    # Wheel columns sit together in the doc, after the crosswind columns.
    wheel = [n for n in names if "<wheel>" in n]
    at = out.index("crosswind_side_force_trailer_n") + 1
    expanded = [n.replace("<wheel>", w) for w in WHEELS for n in wheel]
    return out[:at] + expanded + out[at:]


def test_parquet_trace_has_documented_columns_rows_and_results_rms(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            str(truckbench_bin()),
            "run",
            "--road", "iso3888_1",
            "--vehicle", "vehicles/tractor_semitrailer.json",
            "--controller", "pure_pursuit",
            "--speed", "60",
            "--rerun", "off",
            "--no-progress",
            "--trace", "parquet",
            "--out", str(out),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    # 0 = passed, 2 = ran but a scenario failed its criteria: both write results and traces.
    assert proc.returncode in (0, 2), proc.stderr
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    run = results["runs"][0]
    table = pq.read_table(out / run["trace_file"])

    assert table.column_names == documented_columns()
    time_s = table.column("time_s").to_pylist()
    # One row per 10 ms controller sample, in time order.
    assert len(time_s) == table.num_rows > 100
    assert all(b > a for a, b in zip(time_s, time_s[1:]))

    settle_s = run["config"]["metrics"]["settle_s"]
    cte = [c for t, c in zip(time_s, table.column("cte_steer_axle_m").to_pylist()) if t >= settle_s]
    rms = math.sqrt(sum(c * c for c in cte) / len(cte))
    want = run["metrics"]["cte_m"]["steer_axle"]["rms"]
    assert rms == pytest.approx(want, rel=1e-12)
