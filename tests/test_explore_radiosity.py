"""Radiosity as an explorer pane: `patches` and `display` as controls, and one render (seed 0), not an
accumulation whose every frame (a new seed) would solve again."""

import pytest

pytest.importorskip("starlette")
from starlette.testclient import TestClient  # noqa: E402

import numpy as np  # noqa: E402

from compare.explore import session  # noqa: E402
from compare.explore.app import create_app  # noqa: E402
from compare.engine.methods import parse  # noqa: E402
from test_explore import RES, expected_pixels, frames_until_done, pixels  # noqa: E402

METHOD = "radiosity:patches=60,adaptive=0"


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    with TestClient(create_app(tmp_path_factory.mktemp("explore-saves"))) as c:
        yield c


def test_radiosity_offers_patches_as_a_number_and_display_as_a_choice(client):
    options = client.get("/api/scenes").json()["methods"]["radiosity"]["options"]
    assert options["patches"]["kind"] == "int" and options["patches"]["low"] == 1
    assert options["display"]["choices"] == ["gouraud", "flat"]


def test_a_radiosity_pane_renders_once_at_seed_0_and_is_not_accumulated(client):
    """Pane A radiosity: a 1-spp preview and its 4-spp frame, both seed 0 (one solve), equal to an
    independent render; pane B path accumulates as before."""
    assert not session.accumulates(parse(METHOD)) and session.accumulates(parse("path"))
    with client.websocket_connect("/ws") as ws:
        ws.send_json({"type": "view", "scene": "cornell-box", "params": {"resolution": RES},
                      "methods": [METHOD, "path"], "spp": 4, "max_spp": 8})
        assert ws.receive_json()["type"] == "view"
        frames = [m for m in frames_until_done(ws) if m["type"] == "frame"]
    a = [m for m in frames if m["pane"] == "a"]
    assert [(m["spp"], m["preview"]) for m in a] == [(1, True), (4, False)]
    assert np.array_equal(pixels(a[-1]["png"]), expected_pixels({"resolution": RES}, METHOD, 4, 0))
    assert [m["spp"] for m in frames if m["pane"] == "b"][-1] == 8
