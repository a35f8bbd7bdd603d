"""``RAY_ADDRESS`` is checked with a real handshake: a port that does not answer as a
gRPC server (Ray's GCS and client server speak gRPC) is refused at once, in one line,
before an experiment folder is made."""

from __future__ import annotations

import http.server
import socket
import threading

import pytest

from muacp.experiments.running.jobs import check_backend, speaks_grpc


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass


@pytest.fixture
def web_server():
    """``python -m http.server`` on a free port."""
    server = http.server.HTTPServer(("127.0.0.1", 0), _Quiet)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield server.server_address[1]
    server.shutdown()
    server.server_close()


def test_a_web_server_is_not_ray(web_server, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{web_server}")
    with pytest.raises(ValueError, match=r"^RAY_ADDRESS: cannot reach .*not a Ray \(gRPC\)"):
        check_backend("ray")


def test_a_silent_listener_is_refused_within_the_timeout():
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()  # accepts the connection, never answers
        reason = speaks_grpc("127.0.0.1", listener.getsockname()[1], timeout=0.2)
    assert reason == "no gRPC reply within 0.2 s"


def test_an_http2_server_answers_the_handshake():
    """RFC 7540 section 3.5: the server's preface is a SETTINGS frame (9-byte header,
    type 4, stream 0), sent whatever the client says."""
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen()

        def serve():
            conn, _ = listener.accept()
            with conn:
                conn.sendall(bytes((0, 0, 6, 4, 0, 0, 0, 0, 0)) + bytes((0, 3, 0, 0, 0, 100)))
                conn.recv(64)

        thread = threading.Thread(target=serve, daemon=True)
        thread.start()
        assert speaks_grpc("127.0.0.1", listener.getsockname()[1], timeout=3.0) is None
        thread.join(5)


def test_a_grpc_server_answers_the_handshake():
    grpc = pytest.importorskip("grpc")
    from concurrent import futures

    server = grpc.server(futures.ThreadPoolExecutor(max_workers=1))
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    try:
        assert speaks_grpc("127.0.0.1", port, timeout=3.0) is None
    finally:
        server.stop(None)


def test_the_experiment_leaves_no_folder_for_a_non_ray_port(
    web_server, tmp_path, capsys, monkeypatch
):
    pytest.importorskip("ray")
    from muacp.cli import main

    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{web_server}")
    out = tmp_path / "exp"
    args = ["experiment", "table1", "--runs", "1", "--steps", "2", "--backend", "ray"]
    assert main([*args, "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("muacp: error: RAY_ADDRESS: cannot reach") and "\n" not in err
    assert not out.exists()
