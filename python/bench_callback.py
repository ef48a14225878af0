"""Per-step overhead of a Python controller: the time from the closed loop handing over an
observation to getting the steer command back, for a controller that does nothing (the cost of
the callback itself) and for the Python pure pursuit. Prints p50/p99; asserts nothing (target:
callback p99 < 50 µs).

    python python/bench_callback.py
"""

import statistics
import sys
import time
from pathlib import Path

import truckbench

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples" / "python"))
from pure_pursuit import PurePursuit, paper_scenario  # noqa: E402


def percentiles_us(values_s):
    us = sorted(v * 1e6 for v in values_s)
    return us[len(us) // 2], us[min(len(us) - 1, int(0.99 * len(us)))]


def main():
    sim = truckbench.Simulation(paper_scenario(end_station_m=1400.0))
    rows = []
    for label, controller in (
        ("rust pure pursuit (in process)", None),
        ("python callback, no work", lambda obs: 0.0),
        ("python pure pursuit", PurePursuit(sim.road, sim.geometry["wheelbase_m"])),
    ):
        t0 = time.perf_counter()
        result = sim.run(controller)
        wall_s = time.perf_counter() - t0
        compute = result.trace["controller_compute_s"]
        p50, p99 = percentiles_us(compute)
        rows.append((label, len(compute), p50, p99, wall_s / len(compute) * 1e6))
    # Stepping from Python: sim.step's own cost per 10 ms tick, physics included.
    obs = sim.reset()
    done, n, t0 = False, 0, time.perf_counter()
    while not done:
        obs, done, _ = sim.step(0.0)
        n += 1
    step_us = (time.perf_counter() - t0) / n * 1e6
    print(f"{'controller':34s} {'steps':>6s} {'p50 µs':>8s} {'p99 µs':>8s} {'wall/step µs':>13s}")
    for label, steps, p50, p99, per_step in rows:
        print(f"{label:34s} {steps:6d} {p50:8.1f} {p99:8.1f} {per_step:13.1f}")
    print(f"{'sim.step() from Python':34s} {n:6d} {'':8s} {'':8s} {step_us:13.1f}")
    overhead = rows[1][3]
    print(f"python callback p99 {overhead:.1f} µs (target < 50 µs): "
          f"{'met' if overhead < 50 else 'NOT met'}")
    print(f"median of per-step wall time: {statistics.median(r[4] for r in rows):.1f} µs")


if __name__ == "__main__":
    main()
