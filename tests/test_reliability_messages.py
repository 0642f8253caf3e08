"""Faults that used to end in a traceback end in one line naming the cause (issue 26, items 8 and
11): a full disk under ``--out`` (a scene run or a streamed sweep), an ``--out`` that is a symlink
loop or too long a name, a ``--scheduler`` of another scheme, one that never answers or is not
Dask, a cluster lost mid-run, and a damaged index of the shipped traces. Exit status 2 from the
command line, nothing half-written, a streamed sweep's finished chunks kept."""

from __future__ import annotations

import errno
import http.server
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings

import pytest

from dynamics import cli
from dynamics.app import columns, sweep
from dynamics.app.failures import Stopped
from dynamics.app.output import OutputFolder
from dynamics.app.runner import run_scene
from dynamics.app.scene import parse_scene
from dynamics.engine import distributed, shipped
from dynamics.numerics.settings import Settings
from dynamics.physics.validation import InputError

from .test_output import OUTCOMES, contents, staging_left
from .test_sweep import SWEEP, _files, scene


def _full_disk(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_symlink_loop_as_out_is_refused_before_any_work(tmp_path):
    (tmp_path / "a").symlink_to(tmp_path / "b")
    (tmp_path / "b").symlink_to(tmp_path / "a")
    with pytest.raises(InputError, match=r"out = '.*a' cannot be used: it is a loop of symbolic"):
        OutputFolder(tmp_path / "a")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b"]


def test_a_name_too_long_for_the_file_system_is_refused_before_any_work(tmp_path):
    with pytest.raises(InputError, match="longer than the file system allows; give a shorter"):
        OutputFolder(tmp_path / ("x" * 300))
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_while_writing_a_scene_run_keeps_the_earlier_run(tmp_path, monkeypatch):
    """ENOSPC from the table writer: a Stopped (an InputError) naming the folder and the cause;
    the earlier run there byte for byte, no staging folder left."""
    out = tmp_path / "out"
    run_scene(parse_scene(OUTCOMES), out, progress=False)
    before = contents(out)
    monkeypatch.setattr(columns.Tables, "append", _full_disk)
    with pytest.raises(Stopped, match=r"could not be written: no space is left on its file system"):
        run_scene(parse_scene(OUTCOMES), out, progress=False)
    assert contents(out) == before and staging_left(out) == []


def test_a_full_disk_in_a_streamed_sweep_keeps_its_chunks_and_the_rerun_resumes(
    tmp_path, monkeypatch
):
    s = scene(num=5000, chunk=1000)
    reference = tmp_path / "reference"
    sweep.run_sweep(s, reference, progress=False)
    put = sweep.ChunkStore.put

    def fills_up(store, index, tables):
        if index == 3:
            _full_disk()
        put(store, index, tables)

    monkeypatch.setattr(sweep.ChunkStore, "put", fills_up)
    with pytest.raises(Stopped, match=r"no space is left .* 3 of 5 chunks kept") as stopped:
        sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert stopped.value.resumable and not (tmp_path / "out").exists()
    monkeypatch.setattr(sweep.ChunkStore, "put", put)
    run = sweep.run_sweep(s, tmp_path / "out", progress=False)
    assert run.computed == 2 and _files(tmp_path / "out") == _files(reference)


@pytest.mark.slow  # (the command line starts its painter processes)
def test_the_command_line_says_a_full_disk_in_one_line_and_names_the_resuming_command(
    tmp_path, monkeypatch, capsys
):
    (tmp_path / "s.toml").write_text(SWEEP.format(num=3000, chunk=1000, requests='["outcomes"]'))
    monkeypatch.setattr(sweep, "_assemble", _full_disk)
    argv = ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--quiet"]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "no space is left on its file system" in err and "3 of 3 chunks kept" in err
    assert err.strip().endswith(
        f"resume with: jkr-impact run {tmp_path}/s.toml --out {tmp_path}/o --quiet"
    )
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("address", ["tls://host:8786", "ws://host:8786", "inproc://x/1/2"])
def test_a_scheduler_of_another_scheme_is_refused_naming_the_accepted_ones(address):
    with pytest.raises(InputError, match=r"is not supported; accepted: tcp://HOST:PORT or HOST"):
        distributed.connect(address)


@pytest.mark.parametrize("address", ["tcp://host:port", "tcp://:8786", "tcp://host:99999"])
def test_a_malformed_scheduler_address_is_refused(address):
    with pytest.raises(InputError, match="is not a scheduler's address; accepted: tcp://"):
        distributed.connect(address)


def _silent_listener():
    """A local TCP listener that accepts and never speaks: its address and the socket."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    accepted = []
    threading.Thread(
        target=lambda: [accepted.append(listener.accept()) for _ in range(8)], daemon=True
    ).start()
    return f"tcp://127.0.0.1:{listener.getsockname()[1]}", listener


def test_a_listener_that_never_answers_fails_after_the_connect_timeout(monkeypatch):
    """It used to wait for ever (590 s and counting): now CONNECT_TIMEOUT, here 0.3 s."""
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 0.3)
    address, listener = _silent_listener()
    start = time.monotonic()
    with listener, pytest.raises(InputError, match=r"not a Dask scheduler \(it said nothing"):
        distributed.connect(address)
    assert time.monotonic() - start < 5


def test_an_http_server_is_not_taken_for_a_scheduler(monkeypatch):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 0.3)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    start = time.monotonic()
    try:
        with pytest.raises(InputError, match="what listens there is not a Dask scheduler"):
            distributed.connect(f"tcp://127.0.0.1:{server.server_address[1]}")
    finally:
        server.shutdown()
        server.server_close()
    assert time.monotonic() - start < 5


def test_what_answers_with_other_words_is_not_a_scheduler(monkeypatch):
    """A listener that speaks first, but not Dask's handshake (an SSH server's banner)."""
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 0.3)
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(1)

    def banner():
        conn, _ = listener.accept()
        conn.sendall(b"SSH-2.0-OpenSSH_9.6\r\n")
        time.sleep(2)
        conn.close()

    threading.Thread(target=banner, daemon=True).start()
    with listener, pytest.raises(InputError, match=r"it sent b'SSH-2.0-OpenSSH_9.6"):
        distributed.connect(f"tcp://127.0.0.1:{listener.getsockname()[1]}")


@pytest.fixture
def scheduler_and_worker(tmp_path):
    """A `dask scheduler` and one `dask worker` process, as a user starts them: the address and
    the two processes."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--port", str(port), "--no-dashboard"], **quiet
    )
    address = f"tcp://127.0.0.1:{port}"
    for _ in range(300):  # until it listens
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            break
        except OSError:
            time.sleep(0.1)
    worker = subprocess.Popen(
        [dask, "worker", address, "--nthreads", "1", "--no-dashboard"], **quiet
    )
    try:
        yield address, scheduler, worker
    finally:
        for p in (worker, scheduler):
            p.kill()
            p.wait()


@pytest.mark.slow  # (starts a scheduler and a worker)
@pytest.mark.parametrize("killed", ["scheduler", "worker"])
def test_a_cluster_killed_mid_run_keeps_the_finished_chunks_and_names_the_resuming_command(
    tmp_path, monkeypatch, capsys, scheduler_and_worker, killed
):
    """SIGKILL of the scheduler, or of the only worker, after 3 chunks: exit status 2 and one line
    that names the kept chunks and the command that resumes; the output absent; the rerun, here,
    computes only the rest and writes the files of an uninterrupted run."""
    address, scheduler, worker = scheduler_and_worker
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 30)  # (the worker's start, then the watch)
    text = SWEEP.format(num=12000, chunk=1000, requests='["outcomes"]')
    (tmp_path / "s.toml").write_text(text)
    reference = tmp_path / "reference"
    sweep.run_sweep(parse_scene(text), reference, progress=False)
    put = sweep.ChunkStore.put
    victim = scheduler if killed == "scheduler" else worker

    def kills(store, index, tables):
        put(store, index, tables)
        if len(list(store.folder.glob("chunk-*"))) == 3:
            victim.send_signal(signal.SIGKILL)

    monkeypatch.setattr(sweep.ChunkStore, "put", kills)
    argv = ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--scheduler", address]
    assert cli.main([*argv, "--quiet"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "jkr-impact" in line]
    assert len(err) == 1 and "lost this run's tasks" in err[0], err
    assert " of 12 chunks kept in " in err[0] and not (tmp_path / "o").exists()
    assert err[0].endswith(f"resume with: jkr-impact {' '.join(argv)} --quiet")
    monkeypatch.setattr(sweep.ChunkStore, "put", put)
    run = sweep.run_sweep(parse_scene(text), tmp_path / "o", progress=False)
    assert 0 < run.computed < 12 and _files(tmp_path / "o") == _files(reference)


@pytest.mark.slow  # (a Dask cluster)
def test_tasks_on_a_cluster_left_without_workers_do_not_wait_for_ever(monkeypatch):
    """Every worker gone while tasks wait: after CONNECT_TIMEOUT without one, ClusterLost."""
    from distributed import Client, LocalCluster

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 0.3)
    with (
        LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster,
        Client(cluster) as c,
    ):
        futures = {c.submit(sum, [1, 2]): 0}
        start = time.monotonic()
        with pytest.raises(distributed.ClusterLost, match="has had no worker for 0.3 s"):
            distributed._finished(c, futures)
        assert time.monotonic() - start < 10


@pytest.mark.parametrize(
    "index",
    [
        b"{",
        b"\xff\xfe not text",
        b"[" * 100_000,
        b"[]",
        b'{"programs": []}',
        b'{"programs": {}, "jax_defaults": {}, "libraries": []}',
        b'{"programs": {}, "jax_defaults": "x", "libraries": {}}',
        b'{"programs": {}, "jax_defaults": {"a": 1}, "libraries": {}}',
        b'{"programs": {"k": {"file": "impact.mlir.z"}}, "jax_defaults": {}, "libraries": {}}',
        b'{"programs": {"k": {"file": "../x", "sha256": "%s"}}, "jax_defaults": {}, '
        b'"libraries": {}}' % (b"0" * 64),
        None,  # no index at all
    ],
)
def test_a_damaged_index_of_the_shipped_traces_means_none_with_one_warning(
    tmp_path, monkeypatch, index
):
    """Not JSON, not UTF-8, nested too deep, the wrong types, an entry without its SHA-256 or
    naming a file outside the folder, or missing: no shipped trace (every program is traced), and
    one ShippedTraceWarning for the process, never an exception."""
    path = tmp_path / "index.json"
    if index is not None:
        path.write_bytes(index)
    monkeypatch.setattr(shipped, "INDEX", path)
    shipped._read_index.cache_clear()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            from dynamics.engine import executor

            described = executor.describe(1, Settings(), executor.jax_settings())
            assert shipped.find(described) is None
            assert shipped.find(described) is None
            assert shipped.default_trace_context() is None
        said = [w for w in caught if issubclass(w.category, shipped.ShippedTraceWarning)]
        assert len(said) == 1 and "is damaged" in str(said[0].message)
    finally:
        shipped._read_index.cache_clear()


def test_the_shipped_index_is_well_formed():
    """The index that ships passes the same check (no warning where nothing is damaged)."""
    assert shipped._malformed(json.loads(shipped.INDEX.read_text())) is None
