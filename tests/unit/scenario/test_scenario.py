"""Scenario files: loading, refusals naming the file and key, round trip, helpers."""

import copy
import math
import shutil

import numpy as np
import pytest
import yaml

from mplib.errors import ConfigError
from mplib.planning.geometry import Road
from mplib.scenario.load import load_scenario
from mplib.scenario.schema import PrimitivesConfig
from tests.conftest import CONFIGS
from tests.paths import DATA

CORNER = DATA / "scenario_corner.yaml"


@pytest.fixture(scope="module")
def corner():
    return load_scenario(CORNER)


@pytest.fixture
def corner_data():
    return yaml.safe_load(CORNER.read_text(encoding="utf-8"))


def _write(tmp_path, data, name="scenario.yaml"):
    """Write a scenario two levels below tmp_path, with the vehicle where it expects it."""
    vehicles = tmp_path / "configs" / "vehicles"
    vehicles.mkdir(parents=True, exist_ok=True)
    shutil.copy(CONFIGS / "vehicles" / "paper_car.yaml", vehicles / "paper_car.yaml")
    path = tmp_path / "tests" / "data" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return path


def test_loads_the_fixture(corner):
    s = corner.scenario
    assert s.name == "corner_test" and s.mu == 0.55 and s.start.trim == "straight"
    assert s.vehicle == "../../configs/vehicles/paper_car.yaml"  # kept as written
    assert corner.vehicle_path == (CONFIGS / "vehicles" / "paper_car.yaml").resolve()
    assert corner.library_path is not None and corner.library_path.is_absolute()
    assert s.sim.driver == "attentive" and s.sim.plant.seed == 3
    assert s.sim.control_dt == 0.05 and s.sim.brake_to_trim == "straight_slow"  # defaults
    assert len(corner.hash) == 64


def test_round_trip_keeps_the_scenario_and_hash(tmp_path, corner):
    again = load_scenario(_write(tmp_path, corner.resolved_yaml))
    assert again.scenario == corner.scenario
    assert again.hash == corner.hash
    assert again.resolved_yaml == corner.resolved_yaml


def _set(data, dotted, value):
    *parents, last = dotted.split(".")
    node = data
    for key in parents:
        node = node[int(key)] if isinstance(node, list) else node[key]
    if value is _DELETE:
        del node[last]
    else:
        node[last] = value


_DELETE = object()

REFUSALS = [
    # (dotted key to change, new value, text the message must contain)
    ("colour", "red", "unknown key 'colour'"),
    ("road.curvy", True, "road: unknown key 'curvy'"),
    ("road.left", [[-50, 4], [30, 4]], "road: expected exactly one road form"),
    ("road.width", _DELETE, "road: width: missing required key"),
    ("road.lanes", 0, "road.lanes: expected a value >= 1"),
    ("road.lane_width", 5.0, "road: 2 lane(s) of 5 m do not fit"),
    ("road.centerline", [[0, 0], [0, 0], [1, 0]], "road: centerline: polyline: vertices 0 and 1"),
    ("road.centerline", [[0, 0], [1, 0, 2]], "road: centerline[1]: expected an [x, y] pair"),
    ("mu", 0.0, "mu: expected a value > 0.0"),
    ("mu", 2.5, "mu: expected a value <= 2.0"),
    ("mu", "icy", "mu: expected a number"),
    ("start.trim", _DELETE, "start.trim: missing required key"),
    ("start.pose", [0.0, 0.0], "start: pose: expected [X, Y, psi]"),
    ("start.pose", [0.0, 30.0, 0.0], "start.pose: the start position is off the road"),
    ("obstacles.0.kind", "square", "obstacles[0].kind: expected 'circle' or 'polygon'"),
    ("obstacles.0.radius", _DELETE, "obstacles[0]: radius: missing required key"),
    ("obstacles.0.vertices", [[0, 0], [1, 0], [1, 1]], "obstacles[0]: vertices: not a key"),
    ("obstacles.1.vertices", [[0, 0], [1, 0]], "obstacles[1]: vertices: expected at least 3"),
    ("obstacles.1.vertices", [[0, 0], [1, 1], [2, 2]], "obstacles[1]: vertices: polygon:"),
    ("obstacles.0.appear_time", -1.0, "obstacles[0].appear_time: expected a value >= 0.0"),
    ("target.x", [37.0, 32.0], "target: x: expected lo < hi"),
    ("target.y", [1.0, 1.0], "target: y: expected lo < hi"),
    ("target.psi", [0.0], "target: psi: expected an interval [lo, hi]"),
    ("grid.x", [45.0, -10.0, 1.0], "grid: x: expected lo < hi"),
    ("grid.y", [0.0, 10.0, 0.0], "grid: y: expected step > 0"),
    ("grid.psi_step_deg", 7.0, "grid: psi_step_deg: expected a divisor of 360"),
    ("grid.coast_times", [0.5, 0.25], "grid: coast_times: expected strictly increasing"),
    ("primitives.allow", [], "primitives: allow: expected at least one"),
    ("costs.tracking_weights", [1.0, 1.0, 1.0], "costs: tracking_weights: expected [w_vx"),
    ("costs.epsilon", 0.0, "costs.epsilon: expected a value > 0.0"),
    ("reference.lane", 2, "reference.lane: expected a lane of the road (0..1)"),
    ("reference.kind", "polyline", "reference: path: missing required key"),
    ("reference.path", [[0, 0], [1, 0]], "reference: path: only kind 'polyline'"),
    ("footprint.kind", "rectangle", "footprint.kind: expected 'circles'"),
    ("sim.control_dt", 0.0015, "sim: control_dt: expected a whole multiple of plant_dt"),
    ("sim.driver", "sleepy", "sim.driver: expected 'autonomous' or 'attentive' or 'distracted'"),
    ("sim.plant.noise_std", [0.1] * 5, "sim.plant: noise_std: expected 6 values"),
    ("vehicle", "missing.yaml", "vehicle: file not found"),
]


@pytest.mark.parametrize(("key", "value", "message"), REFUSALS, ids=[r[0] for r in REFUSALS])
def test_refusals_name_the_file_and_the_key(tmp_path, corner_data, key, value, message):
    data = copy.deepcopy(corner_data)
    _set(data, key, value)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_scenario(path)
    text = str(info.value)
    assert text.startswith(f"{path}:"), text
    assert message in text, text
    assert "\n" not in text


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_scenario(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_scenario(_write(tmp_path, "name: [unclosed\n"))


def test_boundary_road_form(tmp_path, corner_data):
    data = copy.deepcopy(corner_data)
    data["road"] = {
        "left": [[-50.0, 4.0], [30.5, 4.0], [30.5, 60.0]],
        "right": [[-50.0, -4.0], [38.5, -4.0], [38.5, 60.0]],
        "lanes": 2,
    }
    road = load_scenario(_write(tmp_path, data)).scenario.world.road
    assert road.polygon is not None and road.inside([(0.0, 0.0), (38.0, -3.5)]).all()


def test_primitives_allowed_with_globs():
    default = PrimitivesConfig()
    assert default.allowed("anything")
    no_drift = PrimitivesConfig(exclude=["drift*"])
    assert no_drift.allowed("straight") and no_drift.allowed("straight_to_drift_left")
    assert not no_drift.allowed("drift_left") and not no_drift.allowed("drift_left_to_straight")
    some = PrimitivesConfig(allow=["p[1-4]", "straight*"], exclude=["straight_slow"])
    assert some.allowed("p3") and some.allowed("straight")
    assert not some.allowed("p5") and not some.allowed("straight_slow")
    assert not some.allowed("P3")  # case-sensitive on every platform


def test_fixture_primitives(corner):
    allowed = corner.scenario.primitives.allowed
    assert allowed("p1") and not allowed("p6") and not allowed("drift_right")


def test_build_helpers(corner):
    s = corner.scenario
    road = s.world.road
    assert isinstance(road, Road) and road.lanes == 2
    assert np.allclose(s.world.reference_path.vertices, [(-50, -2), (36.5, -2), (36.5, 60)])
    obstacles = s.world.obstacles
    assert len(obstacles) == 2
    assert obstacles.active(t=0.0, ego_xy=(0.0, -2.0)).tolist() == [False, False]
    assert obstacles.active(t=2.0, ego_xy=(30.0, 0.0)).tolist() == [True, True]
    fp = s.build_footprint(4.8, 1.9)
    assert fp.n == 4 and fp.length == 4.8
    assert s.reference_speed(7.3) == 11.0


def test_the_world_is_built_once(monkeypatch):
    """Loading a scenario and querying its world (road, obstacles, reference path, target)
    again and again builds the road once (at validation) and the world once."""
    built = []
    corridor = Road.corridor.__func__
    monkeypatch.setattr(Road, "corridor",
                        classmethod(lambda cls, *a: built.append(a) or corridor(cls, *a)))
    s = load_scenario(CORNER).scenario
    worlds = {id(s.world) for _ in range(3)}
    assert len(worlds) == 1 and s.world.road is s.road.geometry
    assert s.world.reference_path is s.world.reference_path
    assert s.world.target_contains([[34.0, 40.0, 1.5]]).tolist() == [True]
    assert len(built) == 1


def test_target_contains(corner, tmp_path, corner_data):
    s = corner.scenario
    poses = np.array([[34.0, 40.0, 1.5], [31.0, 40.0, 1.5], [34.0, 43.0, 0.0], [32.0, 38.0, -3]])
    assert s.world.target_contains(poses).tolist() == [True, False, False, True]
    assert s.world.target_contains(poses[None].repeat(2, 0)).shape == (2, 4)
    # A heading interval across ±π.
    data = copy.deepcopy(corner_data)
    data["target"]["psi"] = [3.0, 3.3]
    wrapped = load_scenario(_write(tmp_path, data)).scenario
    inside = wrapped.world.target_contains(
        [[34.0, 40.0, 3.1], [34.0, 40.0, 3.3 - 2 * math.pi], [34.0, 40.0, 0.0], [34, 40, 2.9]]
    )
    assert inside.tolist() == [True, True, False, False]


def test_defaults_and_grid_axes(tmp_path, corner_data):
    data = {k: corner_data[k] for k in ("name", "vehicle", "mu", "road", "start", "target")}
    data["grid"] = {"x": [0.0, 10.0, 2.5], "y": [-1.0, 1.0, 0.5]}
    data["start"]["pose"], data["target"] = [0.0, 0.0, 0.0], {"x": [8.0, 10.0], "y": [-1.0, 1.0]}
    s = load_scenario(_write(tmp_path, data)).scenario
    assert s.description == "" and s.library is None and s.obstacles == []
    assert s.reference.kind == "lane_center" and s.reference.speed is None
    assert s.reference_speed(7.3) == 7.3
    assert s.costs.tracking_weights == [1.0, 10.0, 1.0, 1.0]
    assert s.sim.duration == 10.0 and s.sim.plant.noise_std is None
    assert s.build_footprint(4.8, 1.9).n == 3
    xs, ys, psis = s.grid.axes()
    assert np.allclose(xs, [0.0, 2.5, 5.0, 7.5, 10.0]) and len(ys) == 5
    assert len(psis) == 36 and psis[-1] == pytest.approx(math.pi) and psis[0] > -math.pi


def test_plant_shorthand_names_the_model(tmp_path):
    """`sim: {plant: ideal}` is `sim: {plant: {model: ideal}}`; a bad name is still refused."""
    import yaml

    from mplib.errors import ConfigError
    from mplib.scenario.load import load_scenario

    data = yaml.safe_load((CONFIGS / "scenarios" / "corner_drift.yaml").read_text())
    for plant, model in (("ideal", "ideal"), ("high_fidelity", "high_fidelity")):
        data["sim"]["plant"] = plant
        path = tmp_path / "s.yaml"
        path.write_text(yaml.safe_dump(data))
        assert load_scenario(path).scenario.sim.plant.model == model
    data["sim"]["plant"] = "perfect"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"sim\.plant\.model"):
        load_scenario(path)


def test_heading_offset_puts_a_grid_node_on_the_given_heading():
    from mplib.scenario.schema import GridConfig

    plain = GridConfig(x=[0.0, 10.0, 1.0], y=[0.0, 10.0, 1.0])
    shifted = GridConfig(x=[0.0, 10.0, 1.0], y=[0.0, 10.0, 1.0], psi_offset_deg=63.47)
    psi0, psi1 = plain.axes()[2], shifted.axes()[2]
    assert psi1.size == psi0.size == 36
    np.testing.assert_allclose(np.diff(psi1), np.diff(psi0))  # uniform, the same step
    assert np.min(np.abs(np.remainder(psi1 - np.radians(63.47) + np.pi, 2 * np.pi) - np.pi)
                  ) < 1e-12
    assert np.all(psi1 > -np.pi) and np.all(psi1 <= np.pi + np.radians(10.0))
    # an offset of a whole step is no offset
    same = GridConfig(x=[0.0, 10.0, 1.0], y=[0.0, 10.0, 1.0], psi_offset_deg=-170.0)
    np.testing.assert_allclose(same.axes()[2], psi0)
