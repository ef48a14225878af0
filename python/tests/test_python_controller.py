"""A controller written in Python runs the same closed loop as a Rust one."""

import math

import pytest

import truckbench
from pure_pursuit import PurePursuit, paper_scenario


@pytest.fixture(scope="module")
def runs():
    sim = truckbench.Simulation(paper_scenario(end_station_m=1100.0))
    rust = sim.run()
    python = sim.run(PurePursuit(sim.road, sim.geometry["wheelbase_m"]))
    return sim, rust, python


def test_python_pure_pursuit_reproduces_the_rust_one(runs):
    _, rust, python = runs
    a = rust.trace["cte_steer_axle_m"]
    b = python.trace["cte_steer_axle_m"]
    assert len(a) == len(b) > 1000
    rms_diff = math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a))
    assert rms_diff <= 1e-9
    assert python.events == rust.events
    assert python.metrics is not None and python.metrics == rust.metrics


def test_metrics_are_the_results_json_record(runs):
    _, rust, _ = runs
    assert rust.row["controller"] == "pure_pursuit"
    assert rust.row["metrics"] is rust.metrics
    assert {"name", "config_hash", "config", "status", "events"} <= set(rust.row)


def test_trace_has_one_column_per_field(runs):
    _, rust, _ = runs
    t = rust.trace
    n = len(t["time_s"])
    assert n == len(rust.trace_samples)
    for name in ("steer_axle.x", "tractor.rotation_xyzw.w", "controller.lookahead_m",
                 "body_corners.0.3.lateral_m", "cte_hitch_m"):
        assert len(t[name]) == n, name


def test_step_by_step_equals_run(runs):
    sim, rust, _ = runs
    obs = sim.reset()
    pp = PurePursuit(sim.road, sim.geometry["wheelbase_m"])
    done = False
    while not done:
        steer, internals = pp.step(obs)
        obs, done, info = sim.step(steer, internals=internals)
    stepped = sim.result()
    assert stepped.trace["cte_steer_axle_m"].tolist() == list(rust.trace["cte_steer_axle_m"])
    assert stepped.events == rust.events


def test_plain_function_controller_runs(runs):
    sim, _, _ = runs
    result = sim.run(lambda obs: 0.0)
    assert len(result.trace["time_s"]) > 0


def test_drive_commands_are_refused_with_a_message(runs):
    sim, _, _ = runs
    sim.reset()
    with pytest.raises(ValueError, match="drive commands are not supported"):
        sim.step(0.0, drive=1.0)
