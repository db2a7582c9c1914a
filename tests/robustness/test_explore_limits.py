"""The explorer under hostile requests (issue 24): work over the budget, oversized and nested bodies,
values the CLI refuses, a full disk while saving. Each is refused with one line; the app serves on."""

import json
import socket
import threading
import time

import pytest

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
pytest.importorskip("uvicorn", reason="the explore extra (uvicorn) is not installed")
from starlette.testclient import TestClient  # noqa: E402

from compare.explore import session  # noqa: E402
from compare.explore.app import create_app  # noqa: E402

VIEW = {"scene": "cornell-box", "params": {"resolution": 16}, "methods": ["local", "path"], "spp": 1, "max_spp": 4}
# 8192² pixels x 1024 spp of local: ~3e11 rays, three orders over the frame budget
HUGE = {**VIEW, "params": {"resolution": 8192}, "spp": 1024}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(tmp_path_factory.mktemp("saves"))) as c:
        yield c


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app served by uvicorn on a free port of 127.0.0.1 (raw sockets need a real server)."""
    import uvicorn
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen(16)
    app = create_app(tmp_path_factory.mktemp("saves"))
    served = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    thread = threading.Thread(target=served.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    while not served.started:
        time.sleep(0.05)
    yield sock.getsockname()[1]
    served.should_exit = True
    thread.join(timeout=30)


def in_thread(function, seconds=60):
    """function() in a thread; its result, or a failure if it has not answered within ``seconds``
    (a request that waits for a held lock never answers)."""
    out = {}
    thread = threading.Thread(target=lambda: out.setdefault("value", function()), daemon=True)
    thread.start()
    thread.join(seconds)
    assert "value" in out, f"no answer within {seconds} s: the request waited (for the scene's lock?)"
    return out["value"]


def one_line_error(response, status=400, *parts):
    assert response.status_code == status, (response.status_code, response.text[:200])
    message = response.json()["error"]
    assert "\n" not in message and all(p in message for p in parts), message
    return message


def test_a_frame_over_the_work_budget_is_refused_without_the_lock(client):
    """POST /api/render (8192², 1024 spp) while another request holds cornell-box's render lock -> 400 at once naming the limit, the lock never taken"""
    slot = client.app.state.slots["cornell-box"]
    with slot.lock:                                  # another client's frame is rendering
        r = in_thread(lambda: client.post("/api/render", json=HUGE))
        ladder = in_thread(lambda: client.post("/api/ladder", json={**VIEW, "params": {"resolution": 4096},
                                                                    "ladder_spp": 1024}))
    one_line_error(r, 400, "too much work", f"{session.MAX_FRAME_WORK:.3g}")
    one_line_error(ladder, 400, "too much work")


def test_an_over_budget_websocket_view_is_an_error_while_another_view_renders(client):
    """WebSocket view over the work budget while a second client streams the same scene -> {"type": "error"} to the first, frames to the second, both sockets open"""
    with client.websocket_connect("/ws") as other, client.websocket_connect("/ws") as ws:
        other.send_text(json.dumps(VIEW))
        assert other.receive_json()["type"] == "view"
        ws.send_text(json.dumps(HUGE))
        reply = ws.receive_json()
        assert reply["type"] == "error" and "too much work" in reply["message"], reply
        frames = [other.receive_json() for _ in range(2)]
        assert all(m["type"] == "frame" for m in frames), frames
        ws.send_text(json.dumps(VIEW))               # the refused socket still serves
        assert ws.receive_json()["type"] == "view"


def test_bdpt_depth_over_its_range_is_refused_in_the_explorer(client):
    """POST /api/render with pane b bdpt:max_depth=1000 -> 400 naming max_depth and its range [-1, 32], nothing rendered"""
    r = client.post("/api/render", json={**VIEW, "methods": ["local", "bdpt:max_depth=1000"], "pane": "b"})
    one_line_error(r, 400, "max_depth", "[-1, 32]")


def raw_request(port, head: bytes, body_chunks=(), seconds=30) -> bytes:
    """Send ``head`` then ``body_chunks`` on a raw socket; the server's answer (what arrived before it closed)."""
    with socket.create_connection(("127.0.0.1", port), timeout=seconds) as s:
        s.sendall(head)
        for chunk in body_chunks:
            try:
                s.sendall(chunk)
            except OSError:                         # the server stopped reading and closed: as wanted
                break
        answer = b""
        try:
            while not complete(answer):
                got = s.recv(65536)
                if not got:
                    break
                answer += got
        except ConnectionResetError:
            pass
        return answer


def complete(answer: bytes) -> bool:
    """Whether ``answer`` holds a response's head and all of its Content-Length body."""
    head, sep, body = answer.partition(b"\r\n\r\n")
    if not sep:
        return False
    length = [line.split(b":")[1] for line in head.lower().split(b"\r\n") if line.startswith(b"content-length:")]
    return bool(length) and len(body) >= int(length[0])


def test_a_huge_content_length_is_refused_before_the_body_is_read(server):
    """POST /api/render announcing Content-Length 200 MB and sending none of it -> 413 at once, one line"""
    for path in ("/api/render", "/api/ladder"):
        head = (f"POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                f"Content-Length: {200 * 2 ** 20}\r\n\r\n").encode()
        answer = in_thread(lambda: raw_request(server, head))
        assert answer.startswith(b"HTTP/1.1 413"), answer[:200]
        assert b"message too long" in answer, answer


def test_a_chunked_body_is_read_only_up_to_the_limit(server):
    """POST /api/render with a chunked body of 64 x 64 KiB chunks -> 413 once past the limit, the rest never read"""
    head = (b"POST /api/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Transfer-Encoding: chunked\r\n\r\n")
    chunk = b"%x\r\n" % 65536 + b" " * 65536 + b"\r\n"
    answer = in_thread(lambda: raw_request(server, head, [chunk] * 64))
    assert answer.startswith(b"HTTP/1.1 413"), answer[:200]


def test_a_body_just_over_the_limit_is_a_413_with_one_line(client):
    """POST /api/render with a body of MAX_MESSAGE + 1 bytes (Content-Length) -> 413 'message too long', one line"""
    r = client.post("/api/render", content=b" " * (session.MAX_MESSAGE + 1))
    one_line_error(r, 413, "message too long", str(session.MAX_MESSAGE))


@pytest.mark.parametrize("path", ["/api/render", "/api/ladder"])
def test_deeply_nested_json_is_a_400(client, path):
    """POST '[' * 50000 (and 50 nested objects in params) to /api/render and /api/ladder -> 400 'nested', one line, no 500"""
    one_line_error(client.post(path, content="[" * 50000), 400, "nested")
    deep = '{"scene": "cornell-box", "params": ' + '{"a": ' * 50 + "1" + "}" * 51
    one_line_error(client.post(path, content=deep), 400, "nested")


def test_deeply_nested_json_on_the_websocket_is_an_error_and_the_socket_stays(client):
    """WebSocket message '[' * 50000 -> {"type": "error"} 'nested', then a view on the same socket renders"""
    with client.websocket_connect("/ws") as ws:
        ws.send_text("[" * 50000)
        reply = ws.receive_json()
        assert reply["type"] == "error" and "nested" in reply["message"], reply
        ws.send_text(json.dumps(VIEW))
        assert ws.receive_json()["type"] == "view"


@pytest.mark.parametrize("params, part", [({"albedo": True}, "albedo"), ({"albedo": [0.5]}, "albedo"),
                                          ({"resolution": True}, "resolution"), ({"resolution": 16.5}, "resolution"),
                                          ({"intensity": "1e999"}, "intensity")])
def test_scene_values_the_cli_refuses_are_refused_by_the_api(client, params, part):
    """POST /api/render with albedo: true, albedo: [0.5], resolution: true or 16.5 (lit-plane) -> 400 naming the parameter, as --set refuses them"""
    view = {**VIEW, "scene": "lit-plane", "methods": ["local", "local"]}
    one_line_error(client.post("/api/render", json={**view, "params": {**params}}), 400, part)


@pytest.mark.parametrize("seed", [1.5, True, "1.5", [1], -1, 2 ** 40])
def test_seeds_the_cli_refuses_are_refused_by_the_api(client, seed):
    """POST /api/render with seed 1.5, true, "1.5", [1], -1 or 2^40 -> 400 naming the seed (--seed refuses each), never seed 1"""
    view = {**VIEW, "scene": "lit-plane", "methods": ["local", "local"]}
    one_line_error(client.post("/api/render", json={**view, "seed": seed}), 400, "seed")


def test_values_the_cli_accepts_are_accepted_by_the_api(client):
    """POST /api/render with resolution [16, 12], an rgb list, seed "3" -> 200 with the frame, as the CLI renders them"""
    view = {**VIEW, "scene": "lit-plane", "methods": ["local", "local"], "params": {"resolution": [16, 12]},
            "seed": "3"}
    r = client.post("/api/render", json=view)
    assert r.status_code == 200 and r.json()["seed"] == 3, r.text[:300]


def test_saving_onto_a_full_disk_is_an_error_and_leaves_no_folder(tmp_path, monkeypatch):
    """WebSocket save when the EXR writer raises RuntimeError 'Failed to write pixel data' (a full disk) -> {"type": "error"}, no folder left, the socket serves on"""
    def full_disk(*args, **kwargs):
        raise RuntimeError("Failed to write pixel data")
    monkeypatch.setattr(session, "write_exr", full_disk)
    saves = tmp_path / "saves"
    with TestClient(create_app(saves)) as c, c.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps(VIEW))
        while not (m := ws.receive_json()).get("done") or m.get("pane") != "diff":
            pass
        ws.send_text(json.dumps({"type": "save"}))
        reply = ws.receive_json()
        assert reply["type"] == "error" and "Failed to write pixel data" in reply["message"], reply
        assert not saves.exists() or list(saves.iterdir()) == [], list(saves.iterdir())
        ws.send_text(json.dumps(VIEW))
        assert ws.receive_json()["type"] == "view"


def test_an_empty_host_is_refused(run_cli):
    """lightgap explore --host '' (an unset variable: it would serve on every interface) -> exit 2, one line naming --host, no server"""
    from conftest import error_lines
    code, out, err = run_cli("explore", "--no-browser", "--host", "", timeout=120)
    lines = error_lines(err)
    assert code == 2 and len(lines) == 1 and "--host" in lines[0], err
    assert "serving" not in out
