"""The Gymnasium environment passes Gymnasium's own checks."""

import pytest

gymnasium = pytest.importorskip("gymnasium")

from pure_pursuit import paper_scenario  # noqa: E402


def make_env():
    from truckbench.gym import TruckbenchEnv

    scenario = paper_scenario(end_station_m=700.0)
    scenario["disturbances"] = {"sensing": {"position_noise_m": 0.05}}
    return TruckbenchEnv(scenario)


def test_env_passes_the_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    check_env(make_env(), skip_render_check=True)


def test_reset_seed_gives_the_same_episode():
    env = make_env()
    first = [env.reset(seed=7)[0]]
    first += [env.step([0.01])[0] for _ in range(20)]
    again = [env.reset(seed=7)[0]]
    again += [env.step([0.01])[0] for _ in range(20)]
    other = [env.reset(seed=8)[0]]
    other += [env.step([0.01])[0] for _ in range(20)]
    assert all((a == b).all() for a, b in zip(first, again))
    assert any((a != b).any() for a, b in zip(first, other))


def test_reward_penalises_cross_track_error_and_steer_rate():
    env = make_env()
    env.reset(seed=0)
    _, calm, *_ = env.step([0.0])
    _, jerky, *_ = env.step([0.3])
    assert calm <= 0.0 and jerky < calm
