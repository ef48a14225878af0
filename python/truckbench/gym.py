"""A Gymnasium environment over one scenario (``pip install "truckbench[gym]"``).

Observation (float32): the tracking point localised on the path as the Rust controllers do it,
from the sensed observation, plus the vehicle state the controllers get:

    [lateral_m (+ left of the path), heading_error_rad, speed_mps, yaw_rate_radps,
     steer_measured_rad, articulation_rad, curvature_1pm (of the path at the point's station)]

Action: the road-wheel steer command, rad, in [-max_steer_rad, max_steer_rad].

Default reward, per 10 ms step: ``-(lateral_m**2 + steer_rate_weight * steer_rate_radps**2)``
with ``lateral_m`` from the next observation and ``steer_rate_radps`` the change of the command
over the step. Pass ``reward=f(obs_vector, steer_rad, previous_steer_rad, info)`` to use your
own. An episode ends (``terminated``) when the run does: end station, duration, no progress,
divergence.
"""

from __future__ import annotations

import gymnasium
import numpy as np

from . import CONTROL_DT_S, Scenario, Simulation, load_scenario

OBSERVATION_FIELDS = (
    "lateral_m",
    "heading_error_rad",
    "speed_mps",
    "yaw_rate_radps",
    "steer_measured_rad",
    "articulation_rad",
    "curvature_1pm",
)


class TruckbenchEnv(gymnasium.Env):
    """One scenario as an episode. ``reset(seed=n)`` runs the scenario with seed n (the seed
    of its sensing noise); ``reset()`` keeps the last seed."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario,
        steer_rate_weight: float = 0.1,
        max_steer_rad: float = 0.55,
        reward=None,
    ):
        self._base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        self._scenario = self._base
        self.steer_rate_weight = steer_rate_weight
        self._reward = reward
        self.action_space = gymnasium.spaces.Box(
            -max_steer_rad, max_steer_rad, shape=(1,), dtype=np.float32
        )
        self.observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, shape=(len(OBSERVATION_FIELDS),), dtype=np.float32
        )
        self._sim: Simulation | None = None
        self._s_prev: float | None = None
        self._steer_prev = 0.0

    def _features(self, obs) -> np.ndarray:
        assert self._sim is not None
        road = self._sim.road
        s, lateral, heading_error = road.project(
            obs.x_m, obs.y_m, obs.heading_rad, self._s_prev
        )
        self._s_prev = s
        return np.array(
            [
                lateral,
                heading_error,
                obs.speed_mps,
                obs.yaw_rate_radps,
                obs.steer_measured_rad,
                obs.articulation_rad,
                road.curvature_at(s),
            ],
            dtype=np.float32,
        )

    def reset(self, *, seed: int | None = None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._scenario = self._base.with_seed(seed)
        self._sim = Simulation(self._scenario)
        obs = self._sim.reset()
        self._s_prev = None
        self._steer_prev = obs.steer_measured_rad
        return self._features(obs), {}

    def step(self, action):
        if self._sim is None:
            raise RuntimeError("call reset() before step()")
        low, high = float(self.action_space.low[0]), float(self.action_space.high[0])
        steer = float(np.clip(np.asarray(action, dtype=float).reshape(-1)[0], low, high))
        obs, done, info = self._sim.step(steer)
        features = self._features(obs)
        if self._reward is not None:
            reward = float(self._reward(features, steer, self._steer_prev, info))
        else:
            rate = (steer - self._steer_prev) / CONTROL_DT_S
            reward = -(float(features[0]) ** 2 + self.steer_rate_weight * rate**2)
        self._steer_prev = steer
        return features, reward, bool(done), False, info

    def result(self):
        """The episode so far as a :class:`truckbench.RunResult`."""
        if self._sim is None:
            raise RuntimeError("call reset() first")
        return self._sim.result()
