"""Benchmark: how live ``lightgap explore`` is (issue 17), on the Cornell box at 256×256 (64 with --quick).

- slider to local frame: time from sending a view with a new ``wall_albedo`` over the app's WebSocket
  to receiving pane A's (``local``) frame (median over the moves; target ≤ 150 ms). Measured in
  process through Starlette's test client, not through a browser: the page's decode and paint are
  not included.
- first path frame: from sending the view to receiving pane B's first frame (target ≤ 300 ms).
- path to relMSE ≤ 0.05 against its own long render (``path`` at ``LONG_SPP``, other seeds): the
  explorer's own loop (:class:`compare.explore.session.ViewRun`, frames of 4 spp, with the live
  numbers and PNG encoding it does for the page) until its running mean is that close (target ≤ 5 s).
- kernels compiled while moving a traversable slider (after the first move; target 0).
"""

from __future__ import annotations

import statistics
import time

import mitsuba as mi
import numpy as np

import mitsuba_scenes

LOCAL_TARGET, FIRST_PATH_TARGET, RELMSE_TARGET, SECONDS_TARGET = 0.150, 0.300, 0.05, 5.0
LONG_SPP, LONG_SEED = 1024, 1_000_003
ALBEDOS = (0.9, 0.7, 0.5, 0.8, 0.6, 0.4, 0.85, 0.65, 0.45, 0.75)


def _latencies(res: int) -> dict:
    from starlette.testclient import TestClient
    from compare.explore.app import create_app
    local, first_path, kernels = [], [], []
    with TestClient(create_app()) as client, client.websocket_connect("/ws") as ws:
        for i, albedo in enumerate(ALBEDOS):
            start = time.perf_counter()
            ws.send_json({"scene": "cornell-box", "params": {"resolution": res, "wall_albedo": albedo},
                          "methods": ["local", "path"], "max_spp": 1024})
            while True:
                m = ws.receive_json()
                if m.get("type") == "error":
                    raise RuntimeError(m["message"])
                if m.get("pane") == "a":
                    local.append(time.perf_counter() - start)
                    kernels.append(m["kernels"])
                elif m.get("pane") == "b":
                    first_path.append(time.perf_counter() - start)
                    kernels[-1] += m["kernels"]
                    break
    # the first view loads and compiles, the second is the first in-place change: not a slider move
    return {"local": local[2:], "first_path": first_path[2:], "kernels_moving": sum(kernels[2:]),
            "first_view_local": local[0], "first_view_path": first_path[0]}


def _time_to_relmse(res: int, long_spp: int) -> dict:
    from compare import metrics
    from compare.explore import session
    from compare.render import SceneSpec, render_loaded
    spec = SceneSpec.of("cornell-box", resolution=res)
    scene = mi.load_dict(mitsuba_scenes.build("cornell-box", resolution=res))
    long = render_loaded(scene, spec, "path", long_spp, LONG_SEED).image
    view = session.parse_view({"scene": "cornell-box", "params": {"resolution": res}, "methods": ["local", "path"]})
    slots = session.Slots()
    session.ViewRun(view, slots).step()                       # load and compile, as a page's first view does
    run = session.ViewRun(view, slots)
    start, value, elapsed = time.perf_counter(), float("inf"), float("nan")
    while run.step() is not None:
        if "b" in run.images:
            value = metrics.compute(long, run.images["b"], ["relmse"], epsilon=session.EPSILON)["relmse"]
            if value <= RELMSE_TARGET:
                elapsed = time.perf_counter() - start
                break
    return {"seconds": elapsed, "spp": run.spp["b"], "relmse": value, "long_spp": long_spp}


def run(cfg) -> dict:
    res = 64 if cfg.get("quick") else 256
    return {"res": res, **_latencies(res), "relmse": _time_to_relmse(res, 256 if cfg.get("quick") else LONG_SPP)}


def markdown(result, cfg):
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    res = result["res"]
    local, first = statistics.median(result["local"]), statistics.median(result["first_path"])
    r = result["relmse"]
    rows = [
        f"| explore: slider to local frame (cornell-box {res}², in process) | ≤ 150 ms | {local * 1e3:.0f} ms | "
        f"{verdict(local <= LOCAL_TARGET)} |",
        f"| explore: slider to first path frame | ≤ 300 ms | {first * 1e3:.0f} ms | {verdict(first <= FIRST_PATH_TARGET)} |",
        f"| explore: path to relMSE ≤ 0.05 vs its own {r['long_spp']} spp | ≤ 5 s | {r['seconds']:.2f} s | "
        f"{verdict(r['seconds'] <= SECONDS_TARGET)} |",
        f"| explore: kernels compiled while moving a slider | 0 | {result['kernels_moving']} | "
        f"{verdict(result['kernels_moving'] == 0)} |",
    ]
    details = ["### Live explorer (`lightgap explore`)", "",
               f"- {len(result['local'])} wall_albedo moves over the WebSocket (Starlette test client, no browser "
               f"paint): local frame min/median/max {min(result['local']) * 1e3:.0f}/{local * 1e3:.0f}/"
               f"{max(result['local']) * 1e3:.0f} ms; first path frame {min(result['first_path']) * 1e3:.0f}/"
               f"{first * 1e3:.0f}/{max(result['first_path']) * 1e3:.0f} ms",
               f"- the first view (scene load + JIT): local {result['first_view_local']:.2f} s, "
               f"path {result['first_view_path']:.2f} s",
               f"- relMSE {r['relmse']:.4f} reached at {r['spp']} spp (frames of 4 spp, live numbers and PNGs included)"]
    return rows, details
