"""What the pictures show (issue 18 §14): the moving obstacles at labelled times in a plan
picture, at equal aspect; grouped legends; a straight braking maneuver's speed trace and no
rounding noise blown up. Each figure is caught at ``savefig`` and its artists read."""

import shutil

import numpy as np
import pytest
from matplotlib.figure import Figure

from mplib.library import read_library
from mplib.pipeline import solve_dp
from mplib.planning.planner import Planner
from mplib.plots.maneuvers import plot_maneuver
from mplib.plots.moving import snapshot_times
from mplib.plots.planning import plot_plan
from mplib.plots.sim import GROUP_PLANS, _draw_followed
from mplib.resources import shipped
from mplib.scenario.load import load_scenario
from mplib.vehicle.params import load_vehicle
from tests.paths import DATA

CROSSING = DATA / "moving_crossing.yaml"


@pytest.fixture
def saved(monkeypatch):
    """The figures the code under test saves (nothing is written)."""
    figures = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: figures.append(self))
    return figures


def test_a_straight_braking_shows_its_speed_and_no_rounding_noise(saved, tmp_path):
    lib = read_library(shipped("library")["paper_car_mu055"])
    m = lib.maneuvers["brake_to_straight_slow"]
    assert np.abs(m.input[:, 0]).max() < 1e-12  # the steer is rounding noise
    plot_maneuver(m, np.full((m.t.size, 4), 1e-17), tmp_path / "m.png")
    (fig,) = saved
    _path, speeds, inputs, slips = fig.axes
    vx = next(line for line in speeds.lines if line.get_label() == "ẋ [m/s]")
    np.testing.assert_array_equal(vx.get_ydata(), m.state[:, 3])
    assert m.state[0, 3] - m.state[-1, 3] > 3.0  # it brakes: 11 -> 7 m/s
    lo, hi = inputs.get_ylim()
    assert hi - lo >= 0.02  # not the 1e-16 span of δ_f alone
    lo, hi = slips.get_ylim()
    assert hi - lo >= 1.0  # [deg]


def test_many_plans_followed_are_one_legend_entry():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = np.c_[np.arange(5.0), np.zeros(5)]
    for n, entries in ((GROUP_PLANS, GROUP_PLANS), (35, 1)):
        fig, ax = plt.subplots()
        _draw_followed(ax, plt, [(0.1 * i, path + i) for i in range(n)])
        labels = [line.get_label() for line in ax.lines if not line.get_label().startswith("_")]
        assert len(labels) == entries, labels
        plt.close(fig)
    assert labels == ["35 plans followed, from t = 0.00 s to 3.40 s"]


def test_a_plan_picture_draws_the_moving_car_and_the_planned_car_at_labelled_times(
        saved, tmp_path):
    lib = tmp_path / "lib.h5"
    shutil.copy(shipped("library")["paper_car_mu090"], lib)
    solve_dp(CROSSING, lib)
    loaded = load_scenario(CROSSING)
    scen = loaded.scenario
    planner = Planner.load(lib, scen.name, scenario_hash=loaded.planning_hash, mu=scen.mu,
                           vehicle_hash=load_vehicle(loaded.vehicle_path).hash)
    plan = planner.plan(list(scen.start.pose), scen.start.trim, t0=0.0,
                        moving=scen.world.moving)
    assert plan.feasible
    plot_plan(planner, plan, tmp_path / "plan.png", scen)
    ax = saved[0].axes[0]
    assert ax.get_aspect() == 1.0
    ref = plan.reference(0.05)
    times = snapshot_times(float(ref["t"][-1]))
    labels = {t.get_text(): np.asarray(t.xy) for t in ax.texts}
    (car,) = scen.world.moving.items
    outlines = [p.get_xy()[:4].mean(axis=0) for p in ax.patches
                if not p.get_fill() and p.get_linewidth() == 2.0]
    for when in times:
        if car.at(float(when)) is None:
            continue
        np.testing.assert_allclose(labels[f"{when:g} s"], car.poses_at(np.array([when]))[0, :2])
        k = int(np.searchsorted(ref["t"], when - 1e-9))
        planned = np.array([ref["X"][k], ref["Y"][k]])
        assert min(np.linalg.norm(o - planned) for o in outlines) < 1e-9, when
