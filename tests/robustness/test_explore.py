"""Bad input and faults of `lightgap explore` (issue 17): the API answers 4xx, the WebSocket an error, the app serves on."""

import json

import pytest

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
from starlette.testclient import TestClient  # noqa: E402

from conftest import error_lines  # noqa: E402
from compare.explore.app import create_app  # noqa: E402

VIEW = {"scene": "cornell-box", "params": {"resolution": 16}, "methods": ["local", "path"], "spp": 1, "max_spp": 4}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(tmp_path_factory.mktemp("saves"))) as c:
        yield c


def refused(client, body, *parts, status=400):
    r = client.post("/api/render", **({"content": body} if isinstance(body, (str, bytes)) else {"json": body}))
    assert r.status_code == status, r.text
    message = r.json()["error"]
    assert "\n" not in message and all(p in message for p in parts), message
    return message


def test_unknown_scene_is_a_400(client):
    """POST /api/render with an unknown scene -> 400, one line naming it and the valid scenes"""
    refused(client, {**VIEW, "scene": "kitchen"}, "unknown scene 'kitchen'", "cornell-box")


def test_unknown_parameter_is_a_400(client):
    """POST /api/render with a parameter the scene does not have -> 400, one line naming it"""
    refused(client, {**VIEW, "params": {"walls": 0.5}}, "walls")


def test_out_of_range_value_is_a_400(client):
    """POST /api/render with wall_albedo=5 (range [0, 1.12]) -> 400, one line with the range"""
    refused(client, {**VIEW, "params": {"wall_albedo": 5}}, "wall_albedo", "1.12")


def test_nan_value_is_a_400(client):
    """POST /api/render with a NaN parameter (JSON NaN) -> 400, one line, nothing rendered"""
    refused(client, '{"scene": "cornell-box", "params": {"wall_albedo": NaN}}', "wall_albedo")


def test_malformed_json_is_a_400(client):
    """POST /api/render with malformed JSON -> 400 'malformed JSON: ...' on one line"""
    refused(client, "{scene: cornell-box", "malformed JSON")


def test_a_view_that_is_not_an_object_is_a_400(client):
    """POST /api/render with a JSON list -> 400 'a message must be a JSON object'"""
    refused(client, "[1, 2, 3]", "JSON object")


def test_unknown_view_field_is_a_400(client):
    """POST /api/render with a misspelt field (exposre) -> 400 naming it and the valid fields"""
    refused(client, {**VIEW, "exposre": 1}, "exposre", "exposure")


def test_unknown_method_is_a_400(client):
    """POST /api/render with an unknown method in pane A -> 400 naming it"""
    refused(client, {**VIEW, "methods": ["phongg", "path"]}, "phongg")


def test_one_method_is_a_400(client):
    """POST /api/render with one method instead of two -> 400 'methods must be a list of two'"""
    refused(client, {**VIEW, "methods": ["local"]}, "two method")


def test_bad_exposure_and_tonemap_are_400(client):
    """POST /api/render with exposure 1e9 or tonemap 'sepia' -> 400, one line each"""
    refused(client, {**VIEW, "exposure": 1e9}, "exposure")
    refused(client, {**VIEW, "tonemap": "sepia"}, "sepia")


def test_too_many_samples_are_a_400(client):
    """POST /api/render with spp 100000 (the explorer's cap is 1024) -> 400, one line"""
    refused(client, {**VIEW, "spp": 100000}, "1024")


def test_huge_message_is_a_413(client):
    """POST /api/render with a 1 MB body -> 413 'message too long', never parsed"""
    refused(client, json.dumps({**VIEW, "pad": "x" * 1_000_000}), "too long", status=413)


def test_websocket_bad_messages_get_errors_and_the_socket_stays_open(client):
    """WebSocket: malformed JSON, a binary frame, an unknown scene, an unknown type -> {"type": "error"} each, socket still usable"""
    with client.websocket_connect("/ws") as ws:
        ws.send_text("{oops")
        assert ws.receive_json()["type"] == "error"
        ws.send_bytes(b"\xff\xfe")
        assert ws.receive_json()["type"] == "error"
        ws.send_text(json.dumps({**VIEW, "scene": "kitchen"}))
        assert "kitchen" in ws.receive_json()["message"]
        ws.send_text(json.dumps({"type": "reboot"}))
        assert "unknown message type" in ws.receive_json()["message"]
        ws.send_text(json.dumps(VIEW))
        assert ws.receive_json()["type"] == "view"
        assert ws.receive_json()["type"] == "frame"


def test_save_into_an_unwritable_folder_is_an_error_message(tmp_path):
    """WebSocket save when the save folder lies under a file -> {"type": "error"} 'cannot write to output folder', nothing written"""
    (tmp_path / "file").write_text("mine")
    with TestClient(create_app(tmp_path / "file" / "saves")) as c, c.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({**VIEW, "max_spp": 4}))
        while not (m := ws.receive_json()).get("done") or m.get("pane") != "diff":
            pass
        ws.send_text(json.dumps({"type": "save"}))
        reply = ws.receive_json()
    assert reply["type"] == "error" and "cannot write to output folder" in reply["message"], reply
    assert (tmp_path / "file").read_text() == "mine"


def test_cli_bad_port_and_scene_are_one_line(run_cli):
    """lightgap explore --port 70000, or an unknown scene -> exit 2, one 'lightgap: error:' line, no server started"""
    for args, part in ((["--port", "70000"], "--port"), (["kitchen"], "unknown scene 'kitchen'")):
        code, _, err = run_cli("explore", "--no-browser", *args, timeout=120)
        lines = error_lines(err)
        assert code == 2 and len(lines) == 1 and lines[0].startswith("lightgap: error:") and part in lines[0], err


def test_cli_empty_cache_folder_is_one_line(run_cli):
    """lightgap explore --cache '' (an unset variable) -> exit 2, one 'lightgap: error:' line naming the cache, no server"""
    code, out, err = run_cli("explore", "--no-browser", "--cache", "", timeout=120)
    lines = error_lines(err)
    assert code == 2 and len(lines) == 1 and lines[0].startswith("lightgap: error:") and "cache" in lines[0], err
    assert "serving" not in out


def test_websocket_ladder_before_a_view_is_an_error(client):
    """WebSocket {"type": "ladder"} before any view -> {"type": "error"} naming the missing view; the socket stays usable"""
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "ladder"}))
        reply = ws.receive_json()
        assert reply["type"] == "error" and "view" in reply["message"]
        ws.send_text(json.dumps(VIEW))
        assert ws.receive_json()["type"] == "view"


def test_bad_ladder_depth_is_a_400(client):
    """POST /api/ladder with max_depth 0 or 100 -> 400, one line naming max_depth and 1..32"""
    for depth in (0, 100):
        r = client.post("/api/ladder", json={**VIEW, "max_depth": depth})
        assert r.status_code == 400 and "max_depth" in r.json()["error"] and "1..32" in r.json()["error"], r.text
