"""The Ray engine without a cluster: joining an address, and a cluster that goes away mid-sweep."""

from __future__ import annotations

import socket
import threading
import time
from contextlib import contextmanager
from types import SimpleNamespace

import pytest

from bootstrap.errors import BootstrapError
from bootstrap.sweep import ray_engine
from bootstrap.sweep.ray_engine import head_endpoint, not_grpc, run_ray, unreachable
from bootstrap.sweep.settings import SWEEP_BASE
from bootstrap.sweep.task import PointTask, run_point


def dead_port() -> int:
    """A local TCP port nothing listens on (bound, then closed)."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.parametrize(
    "address, endpoint",
    [
        ("10.0.0.5:6379", ("10.0.0.5", 6379)),
        ("head.cluster:6390", ("head.cluster", 6390)),
        ("ray://head:10001", ("head", 10001)),
        ("[fd00::2]:6379", ("fd00::2", 6379)),
        ("auto", None),
        ("head", None),
        ("head:port", None),
        ("head:0", None),
        (":6379", None),
    ],
)
def test_an_address_gives_the_head_to_probe_or_none_for_rays_other_forms(address, endpoint):
    """HOST:PORT (and ray://HOST:PORT) give the endpoint to probe; other forms are left to Ray."""
    assert head_endpoint(address) == endpoint


def test_a_dead_address_is_refused_at_once_in_one_line_and_nothing_is_written(tmp_path, run):
    """--address where nothing listens: exit 2 within seconds, one line naming it, no --out folder (Ray's own retries take minutes)."""
    pytest.importorskip("ray")
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    port = dead_port()
    started = time.monotonic()
    result = run(["sweep", "run", "good.toml", "--out", "out", "--engine", "ray", "--address", f"127.0.0.1:{port}"], tmp_path)
    assert time.monotonic() - started < 30
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"bootstrap: --address 127.0.0.1:{port}: no Ray cluster there"), result.stderr
    assert not (tmp_path / "out").exists()


@contextmanager
def server(reply: bytes | None):
    """A local TCP server that answers each connection's first bytes with ``reply`` (None: stays silent); yields its port."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    stop = threading.Event()

    def serve() -> None:
        listener.settimeout(0.2)
        while not stop.is_set():
            try:
                connection, _ = listener.accept()
            except OSError:
                continue
            with connection:
                try:
                    connection.recv(64)
                    if reply is not None:
                        connection.sendall(reply)
                except OSError:  # a client that only connected and left (the TCP probe)
                    continue
                stop.wait(0.2 if reply is not None else 30.0)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield listener.getsockname()[1]
    finally:
        stop.set()
        thread.join()
        listener.close()


SETTINGS_FRAME = bytes((0, 0, 6, 4, 0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 100))
"""What a gRPC server (a Ray head's GCS) sends first: an HTTP/2 SETTINGS frame."""


@pytest.mark.parametrize("reply, reason", [
    (SETTINGS_FRAME, None),
    (b"HTTP/1.1 400 Bad Request\r\n\r\n", "a web server answers, not a Ray head"),
    (b"<!DOCTYPE HTML>", "a web server answers, not a Ray head"),
    (b"-ERR unknown command\r\n", "what answers does not speak gRPC"),
    (None, "it accepts connections but gave no gRPC answer within 0.5 s"),
])
def test_only_a_grpc_server_passes_for_a_ray_head(reply, reason):
    """The join probe tells a gRPC server (HTTP/2 SETTINGS first) from a web server, another service and a silent one."""
    with server(reply) as port:
        found = not_grpc(("127.0.0.1", port), 0.5)
    assert found == reason if reason is None else found.startswith(reason), found


def test_a_settings_frame_that_arrives_in_pieces_is_a_grpc_answer():
    """TCP may deliver the SETTINGS frame's 9-byte header in more than one segment (a slow or distant head): still gRPC."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()

    def serve() -> None:
        connection, _ = listener.accept()
        with connection:
            connection.recv(64)
            connection.sendall(SETTINGS_FRAME[:4])
            time.sleep(0.2)
            connection.sendall(SETTINGS_FRAME[4:])
            time.sleep(0.5)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        assert not_grpc(("127.0.0.1", listener.getsockname()[1]), 2.0) is None
    finally:
        thread.join()
        listener.close()


def test_with_rays_tls_the_protocol_is_not_probed(monkeypatch):
    """RAY_USE_TLS: the cleartext preface cannot be answered by a TLS head, so the probe passes whatever answers."""
    monkeypatch.setenv("RAY_USE_TLS", "1")
    with server(b"\x16\x03\x01") as port:
        assert not_grpc(("127.0.0.1", port), 0.5) is None


def test_an_address_that_is_not_a_ray_head_is_refused_in_one_line_and_nothing_is_written(tmp_path, run):
    """--address of a web server (the dashboard's port, say): exit 2 within seconds, one line saying what answers, no --out folder."""
    pytest.importorskip("ray")
    (tmp_path / "good.toml").write_text('[grid]\nseed = [0]\n')
    with server(b"HTTP/1.0 200 OK\r\n\r\n<!DOCTYPE HTML>") as port:
        started = time.monotonic()
        result = run(["sweep", "run", "good.toml", "--out", "out", "--engine", "ray", "--address", f"127.0.0.1:{port}"], tmp_path)
    assert time.monotonic() - started < 30
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        f"bootstrap: --address 127.0.0.1:{port}: no Ray cluster there (a web server answers, not a Ray head"), result.stderr
    assert lines[0].endswith("; give the head's HOST:PORT") and "ray start" not in lines[0]  # the port is taken
    assert not (tmp_path / "out").exists()


class _ClusterThatVanished:
    """The part of the ``ray`` module `run_ray` uses, for a cluster whose head no longer answers and whose tasks never end."""

    exceptions = SimpleNamespace(TaskCancelledError=type("TaskCancelledError", (Exception,), {}),
                                 RayError=type("RayError", (Exception,), {}))

    def __init__(self, head: str):
        self.head = head

    def get_runtime_context(self):
        return SimpleNamespace(gcs_address=self.head)

    def remote(self, **options):
        return lambda function: SimpleNamespace(remote=lambda task: object())

    def wait(self, pending, num_returns, timeout):
        time.sleep(0.01)
        return [], pending


def test_a_cluster_whose_head_stops_answering_ends_the_sweep_in_one_line(tmp_path, monkeypatch):
    """Tasks that never return while the head refuses connections: `BootstrapError` saying so and how to resume, not a hang."""
    head = f"127.0.0.1:{dead_port()}"
    assert unreachable(head_endpoint(head), 1.0) is not None
    monkeypatch.setattr(ray_engine, "_import_ray", lambda: _ClusterThatVanished(head))
    monkeypatch.setattr(ray_engine, "HEAD_PROBE_S", 0.05)
    monkeypatch.setattr(ray_engine, "CLUSTER_LOST_S", 0.3)
    task = PointTask(str(tmp_path), "abc", "seed-0", str(tmp_path / "runs/seed-0"), str(tmp_path), ("sponge_s",), 0, SWEEP_BASE)
    outcomes = []
    started = time.monotonic()
    with pytest.raises(BootstrapError, match=r"the Ray cluster is gone .*run `sweep run` again to resume"):
        run_ray([task], outcomes.append)
    assert time.monotonic() - started < 10 and outcomes == []


def test_a_point_on_the_shipped_catalog_reads_the_workers_own_installation(tmp_path, monkeypatch):
    """The driver's path to the shipped catalog is not every node's: such a task reads the worker's own copy; a spec's catalog is read where it says."""
    import json

    import bootstrap
    from bootstrap.sweep import local

    submitted = []
    monkeypatch.setattr(local, "run_local", lambda tasks, *args: submitted.extend(tasks))
    (tmp_path / "own").mkdir()
    (tmp_path / "shipped.toml").write_text('[grid]\nseed = [0]\n[fixed]\nobjects = "one"\n[lists]\none = ["sponge_s"]\n')
    bootstrap.run_sweep(tmp_path / "shipped.toml", tmp_path / "out", workers=1)
    assert [task.shipped_catalog for task in submitted] == [True]

    (tmp_path / "sweep" / "runs").mkdir(parents=True)
    (tmp_path / "sweep" / "sweep.json").write_text(json.dumps({"sweep_id": "abc"}))
    def outcome(catalog: str, shipped: bool):
        task = PointTask(str(tmp_path / "sweep"), "abc", "seed-0", str(tmp_path / "sweep/runs/seed-0"), catalog,
                         ("no_such_object",), 0, SWEEP_BASE, shipped)
        return run_point(task)

    driver_path = "/home/elsewhere/wipe-bootstrap/objects"  # the shipped catalog where the driver installed it
    assert "no_such_object" in outcome(driver_path, True).reason  # the catalog was read; only the object is unknown
    assert "no such directory" in outcome(driver_path, False).reason


def test_what_ray_prints_while_the_sweep_holds_it_goes_to_stderr(monkeypatch, capsys):
    """Ray prints a dead worker's or node's message on stdout; inside `ray_cluster` it reaches stderr, leaving stdout to the result."""
    calls = []
    fake = SimpleNamespace(is_initialized=lambda: False, init=lambda **options: calls.append("init"),
                           shutdown=lambda: calls.append("shutdown"))
    monkeypatch.setattr(ray_engine, "_import_ray", lambda: fake)
    with ray_engine.ray_cluster(1):
        print("(raylet) A worker died or was killed while executing a task")
    print("the status")
    out, err = capsys.readouterr()
    assert out == "the status\n" and "(raylet) A worker died" in err
    assert calls == ["init", "shutdown"]


def test_without_an_address_a_new_local_instance_is_started_even_beside_a_running_cluster(monkeypatch):
    """No --address: a fresh instance of --workers CPUs (address "local"); Ray's default would join a cluster
    already running on this machine and refuse num_cpus ("internal error: ValueError")."""
    options = {}
    fake = SimpleNamespace(is_initialized=lambda: False, init=lambda **given: options.update(given), shutdown=lambda: None)
    monkeypatch.setattr(ray_engine, "_import_ray", lambda: fake)
    with ray_engine.ray_cluster(2):
        pass
    assert options["address"] == "local" and options["num_cpus"] == 2
