"""Impacts on a Dask cluster (dynamics.engine.distributed): a LocalCluster of two worker processes
gives the same numbers and files as this process, and each worker builds its program once."""

import json
from dataclasses import fields

import numpy as np
import pytest

from dynamics import cli
from dynamics.app import sweep
from dynamics.engine import distributed, provenance
from dynamics.physics.results import BATCH_LEVEL, ImpactResult
from dynamics.physics.validation import InputError
from dynamics.simulation.impact import simulate_impacts

from .test_sweep import SWEEP, _files, scene


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _builds(timing: dict) -> int:
    """Programs compiled or loaded from disk (one taken from a worker's memory is not listed)."""
    return len(timing.get("programs", []))


@pytest.mark.slow
def test_a_streamed_sweep_on_two_workers_writes_the_same_files(tmp_path, client):
    s = scene(num=6000, chunk=1024, requests='["verification"]')
    sweep.run_sweep(s, tmp_path / "local", progress=False)
    remote = sweep.run_sweep(s, tmp_path / "remote", progress=False, client=client)
    assert remote.computed == 6 and _files(tmp_path / "remote") == _files(tmp_path / "local")
    assert 1 <= _builds(remote.timing) <= 2  # once a worker, then from its memory


@pytest.mark.slow
def test_simulate_impacts_on_two_workers_gives_the_same_numbers(silica_pair, client):
    v = np.geomspace(0.005, 3.0, 3000)
    options = dict(solver="Tsit5", rtol=1e-9, atol=1e-9)  # not the settings of the test before
    local = simulate_impacts(silica_pair, v, **options)
    remote = simulate_impacts(silica_pair, v, client=client, **options)
    for f in fields(ImpactResult):
        if f.name not in BATCH_LEVEL:
            np.testing.assert_array_equal(
                getattr(remote, f.name), getattr(local, f.name), err_msg=f.name
            )
    assert 1 <= _builds(remote.timing) <= 2
    for _ in range(3):
        simulate_impacts(silica_pair, v[:1000], client=client, **options)
    # per worker, at most one build of each program: this test's and the test before's
    builds = client.run(
        lambda: (lambda s: s["compiled"] + s["loaded"])(
            __import__("dynamics.engine.cache").engine.cache.stats
        )
    )
    assert len(builds) == 2 and max(builds.values()) <= 2, builds


@pytest.mark.slow
def test_trajectories_on_two_workers_are_the_local_ones(silica_pair, client):
    v = np.array([0.01, 0.05, 0.3, 1.0, 2.0])
    local = simulate_impacts(silica_pair, v, trajectory=True, samples=30)
    remote = simulate_impacts(silica_pair, v, trajectory=True, samples=30, client=client)
    np.testing.assert_array_equal(remote.e_n, local.e_n)
    for mine, theirs in zip(remote.trajectory, local.trajectory):
        for name in ("t", "alpha", "Fn", "kinetic"):
            np.testing.assert_array_equal(getattr(mine, name), getattr(theirs, name), err_msg=name)


@pytest.mark.slow
def test_the_command_line_runs_a_scene_on_a_scheduler(tmp_path, client):
    (tmp_path / "s.toml").write_text(
        SWEEP.format(num=3000, chunk=1024, requests='["outcomes", "verification"]')
    )
    assert cli.main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "local"), "-q"]) == 0
    assert (
        cli.main(
            [
                "run",
                str(tmp_path / "s.toml"),
                "--out",
                str(tmp_path / "remote"),
                "-q",
                "--scheduler",
                client.scheduler.address,
            ]
        )
        == 0
    )
    assert _files(tmp_path / "remote") == _files(tmp_path / "local")
    # a short scene (not streamed): its batch runs on the cluster, the same numbers
    short = SWEEP.format(num=40, chunk=1, requests='["verification"]').replace("chunk = 1\n", "")
    (tmp_path / "short.toml").write_text(short)
    for where in ("local", "remote"):
        extra = ["--scheduler", client.scheduler.address] if where == "remote" else []
        assert (
            cli.main(
                [
                    "run",
                    str(tmp_path / "short.toml"),
                    "--out",
                    str(tmp_path / f"short-{where}"),
                    "-q",
                    *extra,
                ]
            )
            == 0
        )
    local, remote = (
        json.loads((tmp_path / f"short-{w}" / "results.json").read_text())["simulation"]
        for w in ("local", "remote")
    )
    assert len(local["e_n"]) == 40 and all(
        local[k] == remote[k] for k in ("e_n", "contact_time", "steps")
    )


@pytest.mark.slow
def test_an_address_with_no_scheduler_is_an_input_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 1)
    with pytest.raises(InputError, match="no Dask scheduler answered there"):
        distributed.connect("tcp://127.0.0.1:9")
    (tmp_path / "s.toml").write_text(SWEEP.format(num=3000, chunk=1024, requests='["outcomes"]'))
    assert (
        cli.main(
            [
                "run",
                str(tmp_path / "s.toml"),
                "--out",
                str(tmp_path / "o"),
                "--scheduler",
                "tcp://127.0.0.1:9",
            ]
        )
        == 2
    )
    assert "tcp://127.0.0.1:9" in capsys.readouterr().err and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_a_workers_error_reaches_the_caller_and_leaves_nothing_running(client):
    """A chunk that fails on a worker raises its exception here, with its message, and the
    futures still queued or running are cancelled."""

    def fails(shared, index, size):
        if index == 0:
            raise ValueError("chunk 0 failed on the worker")
        import time

        time.sleep(5)
        return index

    with pytest.raises(ValueError, match="chunk 0 failed on the worker"):
        for _ in distributed.map_chunks(client, fails, "scene", 1, list(range(8))):
            pass
    import time

    def running(dask_scheduler) -> int:  # (the failed task and the scattered scene may stay)
        return sum(
            t.state in ("waiting", "queued", "no-worker", "processing")
            for t in dask_scheduler.tasks.values()
        )

    for _ in range(50):  # the scheduler forgets cancelled tasks within a moment
        left = client.run_on_scheduler(running)
        if left == 0:
            break
        time.sleep(0.1)
    assert left == 0


@pytest.mark.slow
def test_workers_on_other_code_are_refused_before_any_work(client, monkeypatch):
    # this process's alone: the workers are processes of their own
    monkeypatch.setattr(provenance, "code_version", lambda: "another version")
    with pytest.raises(InputError, match="other code or library versions"):
        distributed.check_workers(client)


@pytest.mark.slow
def test_a_cluster_without_workers_is_refused(monkeypatch):
    from distributed import Client, LocalCluster

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 1)
    with (
        LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as c,
    ):
        with pytest.raises(InputError, match="has no worker"):
            distributed.check_workers(c)


_EDITED = """
import dataclasses, os
from dynamics.app import sweep
from dynamics.engine import provenance

def halved(*args, **kwargs):  # the issue's edit: e_n halved
    result = simulate_impacts(*args, **kwargs)
    return dataclasses.replace(result, e_n=result.e_n * 0.5)

try:  # the first worker to start runs other code; the others run this package as it is
    os.close(os.open({claim!r}, os.O_CREAT | os.O_EXCL))
except FileExistsError:
    pass
else:
    provenance.code_version = lambda: "an edited module"
    simulate_impacts, sweep.simulate_impacts = sweep.simulate_impacts, halved
"""


@pytest.mark.slow
def test_a_worker_on_other_code_gets_its_chunks_refused_and_recomputed(tmp_path, monkeypatch):
    """A worker that runs other code and was not there for the start check (as one that joins
    mid-run): each result it computes is refused and recomputed in this process, it is retired
    with one warning, and the sweep's files are those of a run on this process alone."""
    from distributed import Client, LocalCluster

    preload = tmp_path / "edited.py"
    preload.write_text(_EDITED.format(claim=str(tmp_path / "claimed")))
    s = scene(num=6000, chunk=1024, requests='["verification"]')
    sweep.run_sweep(s, tmp_path / "local", progress=False)
    monkeypatch.setattr(distributed, "check_workers", lambda client: None)  # (joined after it)
    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            preload=[str(preload)],
        ) as cluster,
        Client(cluster) as c,
    ):
        c.wait_for_workers(2)
        versions = set(c.run(distributed._worker_code_version).values())
        assert len(versions) == 2 and "an edited module" in versions
        with pytest.warns(distributed.OtherCodeWarning, match="runs other code"):
            remote = sweep.run_sweep(s, tmp_path / "remote", progress=False, client=c)
        assert len(c.scheduler_info()["workers"]) == 1  # the edited one retired
    assert remote.computed == 6 and _files(tmp_path / "remote") == _files(tmp_path / "local")
