"""The entry stage (mplib.planning.entry): a start speed between trims enters a trim by a
stored straight speed change cut at that speed; the import accepts every start speed inside
the straight trims' range and names the range outside it."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

from mplib.library import read_library
from mplib.planning.entry import cut_at_speed, entry_actions, speed_range, start_trim
from mplib.planning.geometry import compose
from tests import paths
from tests.paths import ROOT

LIB = ROOT / "libraries" / "paper_car_mu090.h5"
DATA = paths.DATA / "commonroad"


@pytest.fixture(scope="module")
def lib():
    return read_library(LIB)


@pytest.mark.parametrize(("name", "speed"), [("brake_to_straight_slow", 9.65),
                                             ("straight_slow_to_straight", 9.65),
                                             ("brake_to_straight_slow", 7.3)])
def test_the_cut_starts_at_the_speed_and_is_the_maneuvers_tail(lib, name, speed):
    """Its first sample is at (0, 0, 0) at exactly the speed; placed at the stored maneuver's
    state at the cut instant, it ends where the stored maneuver ends, in its end trim."""
    act = cut_at_speed(lib, name, speed)
    m = lib.maneuvers[name]
    assert act.kind == "entry" and act.to_trim == m.to_trim
    assert math.hypot(*act.body[0, :2]) == pytest.approx(speed, abs=1e-9)
    np.testing.assert_array_equal(act.path[0], [0.0, 0.0, 0.0])
    t_cut = act.params["cut_time"]
    assert 0.0 < t_cut < m.duration
    assert act.duration == pytest.approx(m.duration - t_cut, abs=1e-12)
    at_cut = np.array([np.interp(t_cut, m.t, m.state[:, i]) for i in range(3)])
    np.testing.assert_allclose(compose(at_cut, act.path[-1]), m.state[-1, :3], atol=1e-9)
    np.testing.assert_allclose(act.body[-1], m.state[-1, 3:6], atol=1e-12)
    assert np.all(np.diff(act.times) > 0)


def test_entries_brake_and_accelerate_and_none_outside_the_range(lib):
    names = list(lib.maneuvers)
    ends = sorted(a.to_trim for a in entry_actions(lib, 9.65, names))
    assert ends == ["straight", "straight_slow"]  # 9.65 -> 11 and 9.65 -> 7 m/s
    assert entry_actions(lib, 12.0, names) == [] and entry_actions(lib, 6.0, names) == []
    assert cut_at_speed(lib, "straight_to_left_turn", 9.65) is None  # never that slow
    assert speed_range(lib, list(lib.trims)) == pytest.approx((7.0, 11.0))


def test_a_trim_speed_starts_in_that_trim(lib):
    trims = list(lib.trims)
    assert start_trim(lib, trims, 7.0) == "straight_slow"
    assert start_trim(lib, trims, 11.0 + 5e-7) == "straight"
    assert start_trim(lib, trims, 9.65) is None


def _import(tmp_path, xml, speed):
    from typer.testing import CliRunner

    from mplib.cli import app

    edited = tmp_path / "edited.xml"
    text = Path(xml).read_text()
    i = text.index("<initialState>", text.index("<planningProblem"))
    j = text.index("<velocity>", i)
    k = text.index("</velocity>", j)
    edited.write_text(text[:j] + f"<velocity><exact>{speed}</exact>" + text[k:])
    return CliRunner().invoke(app, ["commonroad", "import", str(edited), "--out",
                                    str(tmp_path / "s.yaml"), "--library", "paper_car_mu090",
                                    "--json"])


def test_every_start_speed_inside_the_range_imports_and_outside_it_is_refused(tmp_path):
    """US101's start edited to speeds across and beyond the library's 7-11 m/s."""
    pytest.importorskip("commonroad", reason="needs the extra mplib[commonroad]")
    import json

    from tests.helpers import one_line_error

    xml = DATA / "USA_US101-3_3_T-1.xml"
    for speed, trim in ((7.0, "straight_slow"), (8.2, "straight_slow"), (10.9, "straight")):
        res = _import(tmp_path, xml, speed)
        assert res.exit_code == 0, res.output
        start = json.loads(res.stdout)["start"]
        assert (start["trim"], start["speed"]) == (trim, speed)
    for speed in (6.5, 11.5):
        line = one_line_error(_import(tmp_path, xml, speed))
        assert f"initial state {speed:.2f} m/s" in line and "span 7.0-11.0 m/s" in line


def test_the_start_is_judged_by_the_declared_cars_true_footprint():
    """US101's start: the BMW 320i's 4.508 x 1.61 m rectangle is on the road and clear; put
    on obstacle 399's position it overlaps that obstacle, and 30 m to the side it leaves the
    road, each by how much."""
    pytest.importorskip("commonroad", reason="needs the extra mplib[commonroad]")
    pytest.importorskip("vehiclemodels", reason="needs commonroad-vehicle-models")
    from mplib.adapters.commonroad import declared_car, read_commonroad, start_footprint_text

    cr = read_commonroad(DATA / "USA_US101-3_3_T-1.xml")
    (problem,) = cr.planning_problems.planning_problem_dict.values()
    init = problem.initial_state
    size = declared_car()[:2]
    assert size == pytest.approx((4.508, 1.61))
    start = [*init.position, init.orientation]
    assert "is on the road and clear" in start_footprint_text(cr.scenario, start, 0, size)
    other = cr.scenario.obstacle_by_id(399).initial_state
    on_it = start_footprint_text(cr.scenario, [*other.position, other.orientation], 0, size)
    assert "overlaps obstacle 399 by" in on_it
    overlap = float(on_it.split("overlaps obstacle 399 by ")[1].split(" m²")[0])
    assert overlap > 0.5 * 4.508 * 1.61  # the cars' centres and headings coincide
    c, s = math.cos(init.orientation), math.sin(init.orientation)
    aside = [init.position[0] - 30 * s, init.position[1] + 30 * c, init.orientation]
    assert "leaves the road by" in start_footprint_text(cr.scenario, aside, 0, size)


def _family(speeds):
    """A stand-in for a general family's library: straight trims at ``speeds``, a left turn
    at each, speed changes between neighbours and straight <-> turn at each speed."""
    from types import SimpleNamespace as NS

    trims, maneuvers = {}, {}
    for v in speeds:
        trims[f"s{v:g}"] = NS(body_state=np.array([v, 0.0, 0.0]))
        trims[f"t{v:g}"] = NS(body_state=np.array([v, 0.1, 3.0 / max(v, 1.0)]))
        maneuvers[f"s{v:g}_to_t{v:g}"] = NS(from_trim=f"s{v:g}", to_trim=f"t{v:g}")
    for a, b in itertools.pairwise(speeds):
        maneuvers[f"s{a:g}_to_s{b:g}"] = NS(from_trim=f"s{a:g}", to_trim=f"s{b:g}")
        maneuvers[f"s{b:g}_to_s{a:g}"] = NS(from_trim=f"s{b:g}", to_trim=f"s{a:g}")
    return NS(trims=trims, maneuvers=maneuvers)


def test_a_general_familys_dp_keeps_the_speeds_needed_and_a_neighbour_each_side():
    """0-30 m/s every 2 m/s; a start at 13.3 m/s with a goal of 9-12 m/s keeps the straight
    trims 8-14 m/s (10, 12 in the band; 8 and 14 the neighbours), their turns, and only the
    maneuvers among them; a library whose every trim is needed is left alone."""
    from mplib.adapters.commonroad import planned_maneuvers

    lib = _family([float(v) for v in range(0, 31, 2)])
    notes = []
    allow = planned_maneuvers(lib, (9.0, 13.3), notes)
    kept = {"s8", "s10", "s12", "s14", "t8", "t10", "t12", "t14"}
    expected = {n for n, m in lib.maneuvers.items() if {m.from_trim, m.to_trim} <= kept}
    assert set(allow) == expected | {"clothoid_lane_change"}
    assert {"s12_to_s14", "s14_to_s12", "s14_to_t14"} <= set(allow)
    assert "s14_to_s16" not in allow and "s6_to_s8" not in allow
    assert "8 of the library's 32 trims" in notes[0]
    assert planned_maneuvers(_family([7.0, 11.0]), (9.65, 9.65), []) is None
    assert planned_maneuvers(lib, (0.0, 0.0), [])[:1] == ["s0_to_t0"]  # at rest: 0 and 2 m/s


@pytest.fixture(scope="module")
def lane_change(tmp_path_factory):
    """lane_change_120 (no time goal, no moving obstacle: the look-ahead and best-first
    path) solved into a copy of the shipped μ 0.55 library (straight trims 7 and 11 m/s)."""
    import shutil

    from mplib.pipeline import solve_dp
    from mplib.planning.planner import Planner

    root = ROOT
    path = tmp_path_factory.mktemp("entry") / "lib.h5"
    shutil.copy(root / "libraries" / "paper_car_mu055.h5", path)
    solve_dp(root / "configs" / "scenarios" / "lane_change_120.yaml", path)
    return Planner.load(path, "lane_change_120")


@pytest.mark.parametrize("speed", [9.0, 7.0, 11.0])
def test_the_look_ahead_plan_starts_at_the_speed_with_one_entry_stage(lane_change, speed):
    """Between the trims the first segment, and only the first, is an entry stage (the
    clothoid refinement searches again mid-plan: it must not enter again); at a trim's
    speed the plan starts in that trim. The reference starts at the pose and speed."""
    plan = lane_change.plan([120.0, 0.0, 0.0], "straight", speed=speed)
    assert plan.feasible, plan.reason
    kinds = [s.kind for s in plan.segments]
    assert kinds.count("entry") == (1 if speed == 9.0 else 0)
    assert kinds[0] == ("entry" if speed == 9.0 else kinds[0])
    ref = plan.reference(0.1)
    assert (ref["X"][0], ref["Y"][0], ref["psi"][0]) == (120.0, 0.0, 0.0)
    assert math.hypot(ref["vx"][0], ref["vy"][0]) == pytest.approx(speed, abs=1e-9)
    assert not lane_change.entering  # nothing of the query is left for the next one


# USA_US101-10_2 declares these (tests/data/commonroad/dev): 9.34 m/s, sliding and yawing
US101_10_2 = {"speed": 9.34, "yaw_rate": -0.01, "sideslip": -0.03}


def test_the_entry_stage_starts_at_the_whole_initial_state_and_ends_in_its_trim(lib):
    """Each offered stage's first sample is (v·cos β, v·sin β, ψ̇) at the pose (0, 0, 0), to the
    bit, and its last is its end trim's body state within END_TOLERANCE, in the trim's input:
    the next stage starts there. Both the braking and the accelerating stage converge."""
    from mplib.planning.entry import END_TOLERANCE

    v, r, beta = US101_10_2["speed"], US101_10_2["yaw_rate"], US101_10_2["sideslip"]
    stages = entry_actions(lib, v, list(lib.maneuvers), yaw_rate=r, sideslip=beta)
    assert sorted(a.to_trim for a in stages) == ["straight", "straight_slow"]
    for a in stages:
        assert a.params["exact_start"] and "entry_note" not in a.params
        np.testing.assert_array_equal(a.path[0], [0.0, 0.0, 0.0])
        assert math.hypot(*a.body[0, :2]) == pytest.approx(v, abs=1e-12)
        assert math.atan2(a.body[0, 1], a.body[0, 0]) == pytest.approx(beta, abs=1e-12)
        assert a.body[0, 2] == r
        end = lib.trims[a.to_trim]
        assert np.linalg.norm(a.body[-1] - end.body_state) <= END_TOLERANCE
        assert a.params["entry_end_error"] <= END_TOLERANCE
        np.testing.assert_allclose(a.inputs[-1], end.input, atol=1e-3)
        # the whole stored maneuver's duration: the cut, then its end trim
        assert a.duration == pytest.approx(lib.maneuvers[a.name].duration, abs=1e-12)


def test_from_the_cuts_own_state_the_integration_is_the_stored_maneuver(lib):
    """Straight ahead (no yaw rate, no sideslip) the stage integrated on the numpy model
    follows the stored cut, which IPOPT solved on the CasADi model: 1 cm, 1 cm/s apart at
    most over the cut (a wrong numpy form, a wrong time base or a feedback on the wrong
    reference would part them far more)."""
    for a in entry_actions(lib, 9.65, list(lib.maneuvers)):
        stored = cut_at_speed(lib, a.name, 9.65)
        n = stored.times.size
        t = a.times[a.times <= stored.times[-1] + 1e-12]
        for i in range(3):
            assert np.interp(t, a.times, a.path[:, i]) == pytest.approx(
                np.interp(t, stored.times, stored.path[:, i]), abs=1e-2)
            assert np.interp(t, a.times, a.body[:, i]) == pytest.approx(
                np.interp(t, stored.times, stored.body[:, i]), abs=1e-2)
        assert n > 2 and a.params["entry_iterations"] <= 1


def test_a_start_the_correction_cannot_bring_to_the_trim_keeps_the_stored_cut(lib):
    """Spinning against its slide (-2 rad/s, sliding at 0.5 rad) the stage cannot end in a
    straight trim within the inputs' bounds (after 8 Gauss-Newton steps its end is 6-17 m/s
    off): the stored cut is offered, straight ahead, and its params say why."""
    stages = entry_actions(lib, 9.34, list(lib.maneuvers), yaw_rate=-2.0, sideslip=0.5)
    assert stages and all(not a.params["exact_start"] for a in stages)
    for a in stages:
        assert "the stored cut" in a.params["entry_note"]
        stored = cut_at_speed(lib, a.name, 9.34)
        np.testing.assert_array_equal(a.body, stored.body)


def test_below_the_kinematic_blend_speed_the_entry_is_the_stored_cut(lib):
    """There ẏ and ψ̇ follow the steer (a kinematic single-track model): the stage is
    today's stored cut, whatever is declared, and says so."""
    import dataclasses

    slow = dataclasses.replace(lib, vehicle={**lib.vehicle,
                                             "low_speed.kinematic_below_mps": 9.5})
    for a in entry_actions(slow, 9.34, list(lib.maneuvers), yaw_rate=-0.01, sideslip=-0.03):
        assert not a.params["exact_start"] and "kinematic blend" in a.params["entry_note"]
        np.testing.assert_array_equal(a.body, cut_at_speed(lib, a.name, 9.34).body)


def test_where_no_plan_leaves_the_exact_stages_the_query_is_made_with_the_stored_cuts(
        lane_change, monkeypatch):
    """The exact stages made to leave the road (their paths 50 m aside): the look-ahead and
    the search find nothing from them, so the planner asks again with the stored cuts and
    returns that plan, whose first segment says it is the stored cut and why."""
    import dataclasses

    from mplib.planning import planner as planner_module

    real = planner_module.entry_actions

    def off_the_road(*args, exact=True, **kwargs):
        stages = real(*args, exact=exact, **kwargs)
        if not exact:
            return stages
        return [dataclasses.replace(a, path=a.path + np.array([0.0, 50.0, 0.0]))
                for a in stages]

    monkeypatch.setattr(planner_module, "entry_actions", off_the_road)
    plan = lane_change.plan([120.0, 0.0, 0.0], "straight", speed=9.0, yaw_rate=0.01,
                            sideslip=0.01)
    assert plan.feasible, plan.reason
    first = plan.segments[0]
    assert first.kind == "entry" and not first.params["exact_start"]
    assert "no plan from the stages that start at the exact state" in first.params["entry_note"]
    assert math.hypot(*first.action.body[0, :2]) == pytest.approx(9.0, abs=1e-9)
