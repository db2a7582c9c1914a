"""lightgap explore with a render store, the bounce ladder on request, two structures of one scene (issue 17)."""

import time

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
from starlette.testclient import TestClient  # noqa: E402

from compare.image.display import Display  # noqa: E402
from compare.explore import session  # noqa: E402
from compare.explore.app import create_app  # noqa: E402
from compare.engine.render import SceneSpec  # noqa: E402
from compare.engine.store import Store  # noqa: E402
from test_explore import expected_pixels, frames_until_done, pixels  # noqa: E402

RES = 24
VIEW = {"scene": "cornell-box", "params": {"resolution": RES, "wall_albedo": 0.55}, "methods": ["local", "path"],
        "spp": 4, "max_spp": 8}


def stream(app, view):
    """Every message of one view on a fresh connection, until its last frame; waits for its job to end
    (the store writes come after the last frame)."""
    with TestClient(app) as client, client.websocket_connect("/ws") as ws:
        ws.send_json(view)
        assert ws.receive_json()["type"] == "view"
        messages = frames_until_done(ws)
        deadline = time.monotonic() + 60
        while app.state.running and time.monotonic() < deadline:
            time.sleep(0.02)
    assert not app.state.running
    return [m for m in messages if m["type"] == "frame"]


def last(frames, pane):
    return [m for m in frames if m["pane"] == pane][-1]


def no_render(monkeypatch):
    import sys

    def refuse(*args, **kwargs):
        raise AssertionError("rendered although the store holds this view")
    monkeypatch.setattr(sys.modules["compare.engine.render"], "render_loaded", refuse)   # compare.render is also a function (the facade)


def test_a_revisited_view_comes_from_the_store_bit_identical_without_a_render(tmp_path, monkeypatch):
    store = Store(tmp_path / "cache")
    first = stream(create_app(tmp_path / "saves", store=store), VIEW)
    assert len(store.keys()) == 3        # the final local frame, the 8-spp accumulation, the emitter mask (depth:1)
    no_render(monkeypatch)
    again = stream(create_app(tmp_path / "saves", store=Store(tmp_path / "cache")), VIEW)   # a new app: no memory
    panes = [(m["pane"], m["spp"], m.get("cached")) for m in again]
    assert panes == [("a", 4, True), ("b", 8, True), ("diff", 8, None)]   # no preview, nothing rendered
    for pane in ("a", "b", "diff"):
        assert last(again, pane)["png"] == last(first, pane)["png"]
    assert last(again, "diff")["metrics"] == pytest.approx(last(first, "diff")["metrics"], rel=1e-9)
    # the local frame is the store's entry of (scene, local, 4 spp, seed 0): what `lightgap render` keys
    from compare.engine.store import render_key
    local = store.get(render_key(SceneSpec.of("cornell-box", **VIEW["params"]), "local", 4, 0))
    assert local is not None and np.array_equal(pixels(last(again, "a")["png"]), session.to_uint8(local.image, Display()))
    # …and it holds what a render of a freshly loaded scene gives (the app's was changed in place), AOVs too
    import sys
    import mitsuba_scenes
    monkeypatch.undo()
    spec = SceneSpec.of("cornell-box", **VIEW["params"])
    fresh = sys.modules["compare.engine.render"].render_loaded(
        mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", **dict(spec.params))), spec, "local", 4, 0)
    assert np.array_equal(local.image, fresh.image) and sorted(local.aovs) == sorted(fresh.aovs)
    assert all(np.array_equal(local.aovs[k], fresh.aovs[k]) for k in fresh.aovs)


def test_an_accumulation_resumes_from_its_checkpoint_bit_for_bit(tmp_path, monkeypatch):
    monkeypatch.setattr(session, "CHECKPOINT_SPP", (8,))
    store = Store(tmp_path / "cache")
    stream(create_app(tmp_path / "saves", store=store), VIEW)                   # stored at 8 spp
    longer = {**VIEW, "max_spp": 16}
    resumed = stream(create_app(tmp_path / "saves", store=store), longer)
    path = [m for m in resumed if m["pane"] == "b"]
    assert path[0]["cached"] and [m["spp"] for m in path] == [8, 12, 16]   # frames 2, 3 rendered (seeds 2, 3)
    straight = stream(create_app(tmp_path / "saves"), longer)                  # no store: frames 0..3 at once
    assert last(resumed, "b")["png"] == last(straight, "b")["png"]


def test_the_bounce_ladder_of_the_furnace_matches_the_geometric_series(tmp_path):
    """Closed diffuse enclosure, albedo ρ, emission L_e: depth:K carries L_e (1 − ρ^K)/(1 − ρ), so bounce K
    adds ρ^(K−1) times what depth:1 shows. Emitter sampling with MIS makes each rung noisy (seen ±0.1 % at
    16² × 16 spp, seed 0): the tolerance is 0.5 %."""
    rho, le = 0.5, 1.0
    with TestClient(create_app(tmp_path / "saves")) as client:
        r = client.post("/api/ladder", json={"scene": "furnace", "params": {"resolution": 16, "albedo": rho, "material": "mitsuba"},
                                              "methods": ["local", "path"], "max_depth": 4, "ladder_spp": 16})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert [row["method"] for row in rows] == ["path", "depth:1", "depth:2", "depth:3", "depth:4"]
    pixels_n = 16 * 16
    for row in rows[1:]:
        k = row["depth"]
        assert row["energy"] / pixels_n == pytest.approx(le * (1 - rho ** k) / (1 - rho), rel=5e-3)
        assert row["share"] == pytest.approx(row["energy"] / rows[0]["energy"], rel=1e-12)
    for before, row in zip(rows[1:], rows[2:]):
        assert row["added"] == pytest.approx(row["share"] - before["share"], abs=1e-12)
        assert row["added"] / rows[1]["share"] == pytest.approx(rho ** (row["depth"] - 1), rel=5e-3)
    assert rows[0]["share"] == 1.0 and rows[0]["added"] is None and "added_png" not in rows[0]


def test_ladder_rungs_are_the_pixels_of_independent_renders_and_stop_when_the_light_is_in(tmp_path):
    store = Store(tmp_path / "cache")
    view = {"scene": "cornell-box", "params": {"resolution": 16}, "methods": ["local", "path"]}
    with TestClient(create_app(tmp_path / "saves", store=store)) as client:
        rows = client.post("/api/ladder", json={**view, "ladder_spp": 4}).json()["rows"]
        assert rows[0]["method"] == "path" and rows[1]["method"] == "depth:1"
        for row in rows:
            assert np.array_equal(pixels(row["png"]), expected_pixels({"resolution": 16}, row["method"], 4, 0))
        shares = [row["share"] for row in rows[1:]]
        assert shares == sorted(shares) and rows[1]["added"] == shares[0]   # one seed: deeper rungs only add
        assert shares[-1] >= session.LADDER_STOP_SHARE or len(shares) == session.LADDER_MAX_DEPTH
        assert all(s < session.LADDER_STOP_SHARE for s in shares[1:-1])
        assert len(store.keys()) == len(rows)                          # each rung kept under its plain key
        again = client.post("/api/ladder", json={**view, "ladder_spp": 4}).json()["rows"]
    assert all(row["cached"] for row in again) and [r["png"] for r in again] == [r["png"] for r in rows]


def test_the_ladder_over_the_websocket_streams_rungs_and_is_refused_before_a_view(tmp_path):
    with TestClient(create_app(tmp_path / "saves")) as client, client.websocket_connect("/ws") as ws:
        ws.send_json({"type": "ladder"})
        reply = ws.receive_json()
        assert reply["type"] == "error" and "view" in reply["message"]
        ws.send_json({**VIEW, "max_spp": 4})
        assert ws.receive_json()["type"] == "view"
        ws.send_json({"type": "ladder"})
        rungs, summary = [], None
        for _ in range(200):
            m = ws.receive_json()
            if m["type"] == "rung":
                rungs.append(m)
            elif m["type"] == "ladder":
                summary = m
                break
    assert summary is not None and [r["method"] for r in rungs] == [r["method"] for r in summary["rows"]]
    assert rungs[0]["method"] == "path" and rungs[1]["depth"] == 1 and "png" in rungs[1] and "added_png" in rungs[1]
    assert [r["share"] for r in rungs] == [r["share"] for r in summary["rows"]]


@pytest.mark.parametrize("body,part", [({"max_depth": 0}, "max_depth"), ({"max_depth": "3"}, "max_depth"),
                                       ({"ladder_spp": 0}, "spp"), ({"ladder_spp": 5000}, "ladder_spp")])
def test_bad_ladder_requests_are_a_400_with_one_line(tmp_path, body, part):
    with TestClient(create_app(tmp_path / "saves")) as client:
        r = client.post("/api/ladder", json={**VIEW, **body})
    assert r.status_code == 400 and part in r.json()["error"] and "\n" not in r.json()["error"], r.text


def test_two_resolutions_of_one_scene_keep_their_own_loaded_scene(tmp_path):
    """Two tabs, one at 24 px and one at 32 px: after each has loaded once, alternating between them
    neither rebuilds nor compiles, and each still gets its own pixels."""
    with TestClient(create_app(tmp_path / "saves")) as client:
        def post(res, albedo):
            r = client.post("/api/render", json={**VIEW, "params": {"resolution": res, "wall_albedo": albedo}})
            assert r.status_code == 200, r.text
            return r.json()
        # warm-up, one round trip: each scene's load, its first in-place change, its first return
        for res, albedo in ((24, 0.9), (24, 0.6), (32, 0.9), (32, 0.6), (24, 0.35), (32, 0.45)):
            post(res, albedo)
        slot = client.app.state.slots["cornell-box"]
        loads = slot.rebuilds
        moves = ((24, 0.3), (32, 0.4), (24, 0.5), (32, 0.3))
        frames = [post(res, albedo) for res, albedo in moves]
        assert slot.rebuilds == loads and not any(f["rebuilt"] for f in frames)
        assert [f["kernels"] for f in frames] == [0, 0, 0, 0]
    for f, (res, albedo) in zip(frames, moves):
        assert np.array_equal(pixels(f["png"]), expected_pixels({"resolution": res, "wall_albedo": albedo}, "local", 4, 0))
