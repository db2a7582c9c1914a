"""lightgap explore: the web app's page, JSON API and WebSocket stream (issue 17), at 32 px."""

import base64
import io
import json
import time

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
from starlette.testclient import TestClient  # noqa: E402

from compare.engine.methods import MAX_RADIANCE  # noqa: E402

import mitsuba_scenes  # noqa: E402
from compare.image import display  # noqa: E402
from compare.explore import session  # noqa: E402
from compare.explore.app import create_app  # noqa: E402
from compare.image.io import PNG_LEVELS  # noqa: E402
from compare.engine.render import SceneSpec, render_loaded  # noqa: E402

RES = 32
VIEW = {"scene": "cornell-box", "params": {"resolution": RES}, "methods": ["local", "path"], "spp": 4,
        "max_spp": 12}


@pytest.fixture(scope="module")
def app(tmp_path_factory):
    return create_app(tmp_path_factory.mktemp("explore-saves"))


@pytest.fixture(scope="module")
def client(app):
    with TestClient(app) as c:
        yield c


def pixels(png_b64: str) -> np.ndarray:
    from PIL import Image
    return np.array(Image.open(io.BytesIO(base64.b64decode(png_b64))).convert("RGB"))


def expected_pixels(params: dict, method: str, spp: int, seed: int, shown=display.Display()) -> np.ndarray:
    """The oracle: a scene loaded afresh (not the app's, changed in place), rendered, encoded as PNGs are."""
    spec = SceneSpec.of("cornell-box", **params)
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", **dict(spec.params)))
    image = render_loaded(scene, spec, method, spp, seed).image
    return (display.encode(image, shown) * PNG_LEVELS + 0.5).astype(np.uint8)


def frames_until_done(ws, limit=200):
    out = []
    for _ in range(limit):
        message = ws.receive_json()
        out.append(message)
        if message["type"] == "frame" and message["done"] and message["pane"] == "diff":
            return out
    raise AssertionError(f"no final frame in {limit} messages: {[m.get('type') for m in out]}")


def test_the_page_and_its_static_files_are_served_and_nothing_else(client):
    page = client.get("/")
    assert page.status_code == 200 and "lightgap explore" in page.text and "/static/explore.js" in page.text
    for name, kind in (("explore.js", "javascript"), ("explore.css", "css")):
        r = client.get(f"/static/{name}")
        assert r.status_code == 200 and kind in r.headers["content-type"]
    for path in ("/static/../../etc/passwd", "/static/..%2f..%2f..%2fetc%2fpasswd", "/static/%2e%2e/app.py"):
        r = client.get(path)
        assert 400 <= r.status_code < 500 and "root:" not in r.text, path


def test_scenes_lists_the_cornell_box_with_its_typed_parameters_and_the_method_options(client):
    data = client.get("/api/scenes").json()
    cornell = next(s for s in data["scenes"] if s["name"] == "cornell-box")
    params = {p["name"]: p for p in cornell["parameters"]}
    assert params["wall_albedo"]["kind"] == "float" and params["wall_albedo"]["high"] == 1.12
    assert params["material"]["choices"] and params["resolution"]["kind"] == "resolution"
    assert data["methods"]["local"]["side"] == "local" and data["methods"]["path"]["side"] == "global"
    assert data["methods"]["local"]["options"]["ambient"] == {"kind": "float", "low": 0.0, "high": MAX_RADIANCE}


@pytest.mark.parametrize("pane,method,seed", [("a", "local", 0), ("b", "path", 3)])
def test_render_returns_the_pixels_of_an_independent_render(client, pane, method, seed):
    params = {"resolution": RES, "wall_albedo": 0.7}
    r = client.post("/api/render", json={**VIEW, "params": params, "pane": pane, "seed": seed})
    assert r.status_code == 200, r.text
    frame = r.json()
    assert frame["method"] == method and frame["spp"] == 4 and frame["seed"] == seed
    assert np.array_equal(pixels(frame["png"]), expected_pixels(params, method, 4, seed))


def test_the_display_controls_change_the_pixels_as_compare_display_does(client):
    params = {"resolution": RES}
    frame = client.post("/api/render", json={**VIEW, "params": params, "exposure": 1.5, "tonemap": "aces"}).json()
    assert np.array_equal(pixels(frame["png"]), expected_pixels(params, "local", 4, 0, display.Display(1.5, "aces")))


def test_a_traversable_change_gives_a_new_frame_and_compiles_no_kernel(client, app):
    def post(albedo):
        r = client.post("/api/render", json={**VIEW, "params": {"resolution": 24, "wall_albedo": albedo}})
        assert r.status_code == 200, r.text
        return r.json()
    first = post(0.9)            # a new structure (24 px): loaded, compiled
    assert first["rebuilt"] and first["kernels"] > 0
    post(0.6)                    # the first in-place change may compile the parameter update once
    loads = app.state.slots["cornell-box"].rebuilds
    frames = [post(a) for a in (0.3, 0.45, 0.2)]
    assert [f["kernels"] for f in frames] == [0, 0, 0] and not any(f["rebuilt"] for f in frames)
    assert app.state.slots["cornell-box"].rebuilds == loads
    images = [pixels(f["png"]) for f in frames]
    assert not np.array_equal(images[0], images[1]) and not np.array_equal(images[1], images[2])
    assert images[2].mean() < images[0].mean() < images[1].mean()     # darker walls, darker picture


@pytest.mark.parametrize("body,part", [
    ({**VIEW, "scene": "no-such-scene"}, "unknown scene 'no-such-scene'"),
    ({**VIEW, "params": {"resolution": RES, "no_such": 1}}, "no_such"),
    ({**VIEW, "params": {"resolution": RES, "wall_albedo": 5}}, "wall_albedo"),
    ({**VIEW, "methods": ["no-such-method", "path"]}, "no-such-method"),
    ({**VIEW, "exposure": "bright"}, "exposure"),
    ({**VIEW, "pane": "c"}, "pane"),
])
def test_bad_renders_are_a_400_with_one_line(client, body, part):
    r = client.post("/api/render", json=body)
    assert r.status_code == 400 and part in r.json()["error"] and "\n" not in r.json()["error"], r.text


def test_malformed_json_is_a_400_with_one_line(client):
    r = client.post("/api/render", content=b"{not json", headers={"content-type": "application/json"})
    assert r.status_code == 400 and r.json()["error"].startswith("malformed JSON") and "\n" not in r.json()["error"]


def accumulated(params: dict, frames: int) -> np.ndarray:
    """The oracle of a path pane: float32 sums of the even and the odd frames (4 spp, seeds 0, 1, …)
    of a scene loaded afresh, their sum divided by the number of frames."""
    spec = SceneSpec.of("cornell-box", **params)
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", **dict(spec.params)))
    even = odd = np.zeros((RES, RES, 3), np.float32)
    for seed in range(frames):
        image = render_loaded(scene, spec, "path", 4, seed).image
        if seed % 2 == 0:
            even = even + image
        else:
            odd = odd + image
    return (even + odd) / np.float32(frames)


def test_a_view_streams_a_local_preview_then_path_frames_that_accumulate(client):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"type": "view", **VIEW})
        assert ws.receive_json()["type"] == "view"
        messages = frames_until_done(ws)
    frames = [m for m in messages if m["type"] == "frame"]
    local = [m for m in frames if m["pane"] == "a"]
    path = [m for m in frames if m["pane"] == "b"]
    # each pane a 1-spp preview at once (the path's of its own seed, never accumulated); the local
    # pane's 4-spp frame after the path pane's first accumulated frame and its numbers
    assert [(m["spp"], m["preview"]) for m in local] == [(1, True), (4, False)]
    assert [(m["spp"], m["preview"]) for m in path] == [(1, True), (4, False), (8, False), (12, False)]
    assert [m["pane"] for m in frames[:4]] == ["a", "b", "b", "diff"] and frames.index(local[1]) > frames.index(path[1])
    assert np.array_equal(pixels(local[0]["png"]), expected_pixels({"resolution": RES}, "local", 1, 0))
    assert np.array_equal(pixels(local[1]["png"]), expected_pixels({"resolution": RES}, "local", 4, 0))
    assert np.array_equal(pixels(path[0]["png"]), expected_pixels({"resolution": RES}, "path", 1, session.PREVIEW_SEED))
    assert all(m["method"] == "path" for m in path)
    # numbers come with the difference pane, after the frame they measure, never before a picture
    diff = [m for m in frames if m["pane"] == "diff"]
    assert diff[0]["metrics_spp"] == 4 and diff[0]["plus_minus"] == {} and diff[0]["metrics"]["flip"] is None
    for m in diff:
        assert set(m["metrics"]) == {"missing_reflected", "missing_energy", "relmse", "flip"} and m["metrics_spp"] == m["spp"]
    # FLIP (a second per measure at 256²) is measured when the accumulation stops, with its ±
    last = diff[-1]
    assert last["done"] and last["spp"] == 12 and last["flip_spp"] == 12 and last["metrics"]["flip"] > 0
    assert set(last["plus_minus"]) == {"missing_reflected", "missing_energy", "relmse", "flip"}
    assert last["metrics"]["missing_energy"] > 0           # local misses the indirect light
    assert last["metrics"]["missing_reflected"] > last["metrics"]["missing_energy"]   # the lamp's pixels left out
    assert last["method"] == "what local misses"
    assert not any(m["done"] for m in frames[:-1])
    # the last path frame is the mean of frames of 4 spp with seeds 0, 1, 2
    shown = (display.encode(accumulated({"resolution": RES}, 3)) * PNG_LEVELS + 0.5).astype(np.uint8)
    assert np.array_equal(pixels(path[-1]["png"]), shown)


def test_a_bad_message_gets_an_error_and_the_connection_still_works(client):
    with client.websocket_connect("/ws") as ws:
        for bad, part in (("{not json", "malformed JSON"), (json.dumps([1, 2]), "JSON object"),
                          (json.dumps({**VIEW, "scene": "nope"}), "unknown scene"),
                          (json.dumps({**VIEW, "params": {"wall_albedo": -1}}), "wall_albedo"),
                          (json.dumps({"type": "dance"}), "unknown message type")):
            ws.send_text(bad)
            reply = ws.receive_json()
            assert reply["type"] == "error" and part in reply["message"] and "\n" not in reply["message"]
        ws.send_json({**VIEW, "max_spp": 4})
        assert ws.receive_json()["type"] == "view"
        assert any(m["pane"] == "b" for m in frames_until_done(ws) if m["type"] == "frame")


def test_a_new_view_cancels_the_old_one(client):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({**VIEW, "max_spp": 1024})
        first = ws.receive_json()["view"]
        while ws.receive_json().get("pane") != "b":      # the old view is accumulating
            pass
        ws.send_json({**VIEW, "params": {"resolution": RES, "wall_albedo": 0.5}, "max_spp": 8})
        messages = frames_until_done(ws)
    views = [m["view"] for m in messages if m["type"] in ("frame", "view")]
    second = first + 1
    assert second in views
    after = views[views.index(second):]
    assert set(after) == {second}, views
    assert messages[-1]["view"] == second and messages[-1]["spp"] == 8


def test_save_writes_the_images_the_numbers_and_a_command(client, app, tmp_path):
    with client.websocket_connect("/ws") as ws:
        ws.send_text(json.dumps({"type": "save"}))
        assert ws.receive_json()["type"] == "error"                       # nothing to save yet
        ws.send_json({**VIEW, "max_spp": 8, "params": {"resolution": RES, "wall_albedo": 0.8}})
        frames_until_done(ws)
        ws.send_json({"type": "save"})
        reply = ws.receive_json()
    assert reply["type"] == "saved", reply
    from pathlib import Path
    from compare.image.io import read_exr
    folder = Path(reply["folder"])
    record = json.loads((folder / "view.json").read_text())
    assert record["params"]["wall_albedo"] == 0.8 and record["spp"] == {"a": 4, "b": 8}
    assert set(record["metrics"]) == set(record["plus_minus"]) == {"missing_reflected", "missing_energy", "relmse", "flip"}
    assert record["command"] == ("lightgap compare cornell-box --res 32 --set wall_albedo=0.8 --methods local,path "
                                 "--spp 4 --ref-spp 8 --exposure 0 --tonemap clip")
    for name in ("a", "b", "diff"):
        assert (folder / f"{name}.png").stat().st_size > 0
    a, b, diff = (read_exr(folder / f"{n}.exr") for n in ("a", "b", "diff"))
    assert np.array_equal(diff, np.abs(b - a))
    from compare import metrics
    again = metrics.compute(b, a, ["missing_energy", "relmse", "flip"], epsilon=0.01)
    assert {k: record["metrics"][k] for k in again} == pytest.approx(again, rel=1e-6)


def test_a_client_that_leaves_mid_stream_leaves_the_app_serving(client, app):
    with client.websocket_connect("/ws") as ws:
        ws.send_json({**VIEW, "max_spp": 1024})
        while ws.receive_json().get("pane") != "b":
            pass
    deadline = time.monotonic() + 60
    while app.state.running and time.monotonic() < deadline:      # its job ends, it does not render on
        time.sleep(0.05)
    assert not app.state.running
    slot = app.state.slots["cornell-box"]
    assert slot.lock.acquire(timeout=60)
    slot.lock.release()
    assert client.get("/api/scenes").status_code == 200
    with client.websocket_connect("/ws") as ws:
        ws.send_json({**VIEW, "max_spp": 4})
        assert ws.receive_json()["type"] == "view"
        frames_until_done(ws)


def test_lightgap_explore_serves_on_a_free_port_over_real_http_and_websocket(tmp_path):
    """End to end: the CLI starts uvicorn on port 0, prints its URL; the page, the API and /ws answer."""
    import os
    import signal
    import subprocess
    import sys
    import urllib.request
    from conftest import ROOT
    from websockets.sync.client import connect
    from compare.engine.store import Store
    server = subprocess.Popen([sys.executable, "-m", "compare", "explore", "--no-browser", "--port", "0",
                               "--out", str(tmp_path), "--cache", str(tmp_path / "cache")], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env={**os.environ})
    try:
        line = server.stdout.readline()
        assert "serving http://127.0.0.1:" in line, (line, server.poll())
        url = line.split("serving ")[1].split()[0]
        assert "lightgap explore" in urllib.request.urlopen(url, timeout=30).read().decode()
        with connect(url.replace("http://", "ws://") + "ws", open_timeout=30) as ws:
            ws.send(json.dumps({**VIEW, "max_spp": 8}))
            messages = [json.loads(ws.recv(timeout=120))]
            while not (messages[-1].get("done") and messages[-1].get("pane") == "diff"):
                messages.append(json.loads(ws.recv(timeout=120)))
        assert messages[0]["type"] == "view" and [m.get("pane") for m in messages[1:3]] == ["a", "b"]
        assert [m["spp"] for m in messages if m.get("pane") == "b"] == [1, 4, 8]
        assert [m["spp"] for m in messages if m.get("pane") == "a"] == [1, 4]
        deadline = time.monotonic() + 60         # --cache: the final local frame and the accumulation are kept
        while len(Store(tmp_path / "cache").keys()) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert len(Store(tmp_path / "cache").keys()) == 3      # local, the accumulation, the emitter mask
    finally:
        server.send_signal(signal.SIGINT)
        try:
            server.wait(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    assert server.returncode in (0, 130), server.stderr.read()
