"""mplib build --scheduler: the same tasks on a Dask cluster on loopback (mplib-agile[cluster])."""

import os
import signal

import numpy as np
import pytest
from typer.testing import CliRunner

from mplib.cli import app
from mplib.families.executor import SerialExecutor
from mplib.families.family import build_family
from mplib.library import read_library
from tests.helpers import MANEUVER_TOL, TRIM_TOL
from tests.unit.families.test_build import small_spec  # noqa: F401 (a fixture)

distributed = pytest.importorskip("distributed")


@pytest.fixture
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as c:
        yield c


def _assert_same(a, b):
    assert list(a.trims) == list(b.trims)
    for name, t in a.trims.items():
        np.testing.assert_allclose(b.trims[name].body_state, t.body_state, atol=TRIM_TOL)
        np.testing.assert_allclose(b.trims[name].input, t.input, atol=TRIM_TOL)
    assert sorted(a.maneuvers) == sorted(b.maneuvers)
    for name, m in a.maneuvers.items():
        r = b.maneuvers[name]
        assert r.duration == m.duration
        for field in ("t", "state", "input", "displacement"):
            np.testing.assert_allclose(getattr(r, field), getattr(m, field), atol=MANEUVER_TOL)


def test_build_through_a_scheduler_equals_the_local_build(small_spec, tmp_path,  # noqa: F811
                                                          cluster):
    local = build_family(small_spec, tmp_path / "local", executor=SerialExecutor())
    res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out",
                                   str(tmp_path / "dask"), "--scheduler",
                                   cluster.scheduler_address])
    assert res.exit_code == 0, res.stderr
    name = local.members[0].path.name
    _assert_same(read_library(local.members[0].path), read_library(tmp_path / "dask" / name))


def test_an_unreachable_scheduler_is_one_line_exit_2(small_spec, tmp_path):  # noqa: F811
    res = CliRunner().invoke(app, ["build", str(small_spec.path), "--out", str(tmp_path / "o"),
                                   "--scheduler", "tcp://127.0.0.1:9"])
    assert res.exit_code == 2
    assert res.stderr.count("\n") == 1 and "no Dask scheduler answers" in res.stderr


@pytest.mark.slow
def test_a_worker_killed_mid_build_does_not_stop_it(small_spec, tmp_path, cluster):  # noqa: F811
    from mplib.families.dask_cluster import DaskExecutor

    executor = DaskExecutor(distributed.Client(cluster.scheduler_address))
    killed = []

    def kill_one(step):
        # once a maneuver has landed, end one worker process abruptly (its nanny starts a
        # new one; the scheduler reruns the tasks it held)
        outcome = step.item
        if outcome is not None and outcome.kind == "maneuver" and not killed:
            worker, pid = next(iter(executor.client.run(os.getpid).items()))
            os.kill(pid, signal.SIGKILL)
            killed.append(worker)

    try:
        result = build_family(small_spec, tmp_path / "out", executor=executor,
                              progress=kill_one)
    finally:
        executor.close()
    assert killed
    assert result.failed == []
    assert result.counts()["done"] == 5
    assert len(read_library(result.members[0].path).maneuvers) == 4


def test_dp_tasks_through_a_scheduler_store_the_local_value_function(tmp_path, cluster):
    """A DP task on a Dask worker (on this machine: it sees the files) stores the value
    function the local build stores."""
    import h5py

    from tests.unit.families.test_build import _dp_spec

    loaded = _dp_spec(tmp_path, {"straight_run": 0.6})
    local = build_family(loaded, tmp_path / "local", executor=SerialExecutor())
    res = CliRunner().invoke(app, ["build", str(loaded.path), "--out", str(tmp_path / "dask"),
                                   "--scheduler", cluster.scheduler_address])
    assert res.exit_code == 0, res.stderr
    name = local.members[0].path.name
    from mplib.library.schema import value_function_file

    with h5py.File(value_function_file(local.members[0].path, "straight_run")) as a, \
            h5py.File(value_function_file(tmp_path / "dask" / name, "straight_run")) as b:
        np.testing.assert_allclose(b["value_functions/straight_run/J"][()],
                                   a["value_functions/straight_run/J"][()], rtol=1e-6)
