"""Bad scenarios and bad controllers are Python exceptions with the command line's messages."""

import pytest

import truckbench
from pure_pursuit import paper_scenario


def test_unknown_scenario_field_is_named():
    scn = dict(paper_scenario(), speed_kmh=80)
    with pytest.raises(truckbench.TruckbenchError, match="unknown field `speed_kmh`"):
        truckbench.load_scenario(scn)


def test_missing_road_file_is_named_with_its_base():
    scn = dict(paper_scenario(), road="roads/no_such_road.csv")
    with pytest.raises(truckbench.TruckbenchError, match="no_such_road.csv not found"):
        truckbench.load_scenario(scn)


def test_unknown_shipped_road_name_is_an_error():
    scn = dict(paper_scenario(), road="no_such_road")
    with pytest.raises(truckbench.TruckbenchError, match="no_such_road"):
        truckbench.load_scenario(scn)


def test_missing_scenario_file_is_an_error(tmp_path):
    with pytest.raises(truckbench.TruckbenchError, match="missing.json"):
        truckbench.load_scenario(tmp_path / "missing.json")


def test_scenario_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"name": "x"}')
    with pytest.raises(truckbench.TruckbenchError, match="bad.json: invalid scenario JSON"):
        truckbench.load_scenario(path)


def test_non_json_dict_is_a_value_error():
    with pytest.raises(ValueError, match="JSON-equivalent"):
        truckbench.load_scenario(dict(paper_scenario(), start_station_m=float("nan")))


@pytest.fixture(scope="module")
def sim():
    return truckbench.Simulation(paper_scenario(end_station_m=700.0))


def test_controller_that_is_no_controller_is_a_type_error(sim):
    with pytest.raises(TypeError, match="a controller is a function"):
        sim.run(42)


def test_controller_reply_that_is_no_steer_command_is_a_type_error(sim):
    with pytest.raises(TypeError, match="must return the steer command"):
        sim.run(lambda obs: "left")


def test_controller_exception_propagates(sim):
    def broken(obs):
        raise RuntimeError("sensor fusion exploded")

    with pytest.raises(RuntimeError, match="sensor fusion exploded"):
        sim.run(broken)


def test_non_finite_steer_command_is_a_value_error(sim):
    with pytest.raises(ValueError, match="steer command NaN"):
        sim.run(lambda obs: float("nan"))


def test_unknown_internals_key_is_named(sim):
    with pytest.raises(ValueError, match="unknown key 'lookahead'"):
        sim.run(lambda obs: (0.0, {"lookahead": 3.0}))


def test_step_after_the_end_is_an_error(sim):
    obs = sim.reset()
    done = False
    while not done:
        obs, done, _ = sim.step(0.0)
    with pytest.raises(truckbench.TruckbenchError, match="the run has ended"):
        sim.step(0.0)
