"""The fixed-lookahead pure pursuit of truckbench (src/control/baselines.rs), in Python.

Same algorithm and the same inputs as the Rust controller: localise the tracking point (the
rear axle, the scenario's ``pure_pursuit`` tracking point) in a 20 m window around the previous
station, aim at the path point ``lookahead_m`` further on, command atan(L·2·sin α / l_d), then
limit the angle and then the rate. Run it with

    python examples/python/pure_pursuit.py

which prints its metrics next to the Rust controller's on a shortened paper road.
"""

from __future__ import annotations

import math

import truckbench


class PurePursuit:
    name = "pure_pursuit (python)"

    def __init__(self, road, wheelbase_m, lookahead_m=12.0, max_steer_rad=0.55,
                 max_steer_rate_radps=0.35, dt_s=truckbench.CONTROL_DT_S):
        self.road = road
        self.wheelbase_m = wheelbase_m
        self.lookahead_m = lookahead_m
        self.max_steer_rad = max_steer_rad
        self.max_step_rad = max_steer_rate_radps * dt_s
        self.reset()

    def reset(self):
        self.s_prev_m = None  # the first localisation is global
        self.prev_steer_rad = None  # the first command is rate-limited from the measured angle

    def step(self, obs):
        x, y, heading = obs.x_m, obs.y_m, obs.heading_rad
        if not all(math.isfinite(v) for v in (x, y, heading, obs.speed_mps)):
            raise ValueError(f"non-finite pose or speed at t = {obs.time_s} s")
        s, lateral, _ = self.road.project(x, y, heading, self.s_prev_m)
        self.s_prev_m = s
        tx, ty, _ = self.road.pose_at(s + self.lookahead_m)
        dx, dy = tx - x, ty - y
        sin_h, cos_h = math.sin(heading), math.cos(heading)
        local_x = cos_h * dx + sin_h * dy
        local_y = -sin_h * dx + cos_h * dy
        dist = max(math.sqrt(local_x * local_x + local_y * local_y), 1e-3)
        curvature = 2.0 * (local_y / dist) / dist
        demand = math.atan(self.wheelbase_m * curvature)
        # Angle, then rate (SteerSaturation).
        angle = min(max(demand, -self.max_steer_rad), self.max_steer_rad)
        prev = obs.steer_measured_rad if self.prev_steer_rad is None else self.prev_steer_rad
        out = min(max(angle, prev - self.max_step_rad), prev + self.max_step_rad)
        self.prev_steer_rad = out
        return out, {
            "lookahead_m": self.lookahead_m,
            "lookahead_point": (tx, ty),
            "curvature_cmd_1pm": curvature,
            "cte_m": -lateral,
            "steer_saturated": angle != demand,
            "rate_saturated": out != angle,
        }


def paper_scenario(end_station_m: float = 1400.0) -> dict:
    """The paper's I-5 tractor run (suites/paper.json, i5_shasta_A) with pure pursuit, ended
    early to keep it short, at 60 km/h: the fixed 12 m pure pursuit oscillates off the road at
    the paper's 89 km/h on this plant (Rust and Python alike)."""
    vehicles = truckbench.data_dir() + "/vehicles"
    return {
        "name": "i5_shasta_A_pure_pursuit",
        "road": "i5_shasta_lake",
        "vehicle": f"{vehicles}/tractor_4x2.json",
        # lookahead_time_s 0: the fixed lookahead this example implements (the Rust default
        # schedules the lookahead with speed).
        "controller": {"type": "pure_pursuit", "lookahead_m": 12.0, "lookahead_time_s": 0.0},
        "start_station_m": 600.0,
        "end_station_m": end_station_m,
        "speed": {"type": "constant", "kmh": 60, "curvature_cap": {"lat_accel_max_mps2": 1.5}},
    }


def main():
    sim = truckbench.Simulation(paper_scenario())
    rust = sim.run()
    python = sim.run(PurePursuit(sim.road, sim.geometry["wheelbase_m"]))
    a = rust.trace["cte_steer_axle_m"]
    b = python.trace["cte_steer_axle_m"]
    rms_diff = math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a))
    for label, r in (("rust", rust), ("python", python)):
        rms = r.metrics["cte_m"]["steer_axle"]["rms"] if r.metrics else None
        print(f"{label:7s} steer-axle CTE rms {rms} m, "
              f"{len(r.events)} events, {'passed' if r.passed else 'failed'}")
    print(f"RMS difference of the steer-axle CTE: {rms_diff:.3e} m over {len(a)} samples")


if __name__ == "__main__":
    main()
