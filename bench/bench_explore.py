"""Benchmark: how live ``lightgap explore`` is (issue 17), on the Cornell box at 256×256 (64 with --quick).

- slider to local frame, **end to end through the browser** (the target's measure): headless Chromium
  (Selenium) opens the page served by uvicorn, the bench moves the ``wall_albedo`` slider (an ``input``
  event), and the page's own ``performance.now()`` marks give the time from that input to pane A's
  first new frame decoded and handed to the next paint (``window.lightgapTimings``); median over the
  moves, target ≤ 150 ms. The first local frame is the 1-spp preview; its 16-spp frame follows the
  path pane's first accumulated frame (reported too).
- first path frame, the same way (target ≤ 300 ms): the path pane's 1-spp preview (its own seed, not
  accumulated); the first accumulated 4-spp frame is reported beside it.
- the same two in process (Starlette's test client: no HTTP, no browser decode or paint), beside.
- path to relMSE ≤ 0.05 against its own long render (``path`` at ``LONG_SPP``, other seeds): the
  explorer's own loop (:class:`compare.explore.session.ViewRun`, frames of 4 spp, with the live
  numbers and PNG encoding it does for the page) until its running mean is that close (target ≤ 5 s).
- kernels compiled while moving a traversable slider (after the first move; target 0).

No render store (``--cache``) in any of these: every view is new, so every frame is rendered.

    .venv/bin/python bench/bench_explore.py [--quick]       # this topic alone, its markdown on stdout
"""

from __future__ import annotations

import socket
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "tests"))       # tests/chromium.py: the tests' headless Chromium

import local_shading  # noqa: E402,F401  (backend first)
import numpy as np  # noqa: E402,F401

import chromium  # noqa: E402
import mitsuba_scenes  # noqa: E402

LOCAL_TARGET, FIRST_PATH_TARGET, RELMSE_TARGET, SECONDS_TARGET = 0.150, 0.300, 0.05, 5.0
LONG_SPP, LONG_SEED = 1024, 1_000_003
ALBEDOS = (0.9, 0.7, 0.5, 0.8, 0.6, 0.4, 0.85, 0.65, 0.45, 0.75)
SLIDER = (800, 620, 450, 710, 540, 360, 760, 580, 400, 670, 490, 300)   # wall_albedo slider positions (0..1000)
WARM_MOVES = 2                 # the first view loads and compiles, the second is the first in-place change


def _latencies(res: int) -> dict:
    """In process: send a view over the app's WebSocket (test client), time each pane's first frame
    (the 1-spp previews) and its first full one (local at 16 spp, path's first 4-spp frame)."""
    from starlette.testclient import TestClient
    from compare.explore.app import create_app
    marks, kernels = [], []
    with TestClient(create_app(tempfile.mkdtemp(prefix="bench-explore-"))) as client, \
            client.websocket_connect("/ws") as ws:
        for albedo in ALBEDOS:
            start = time.perf_counter()
            ws.send_json({"scene": "cornell-box", "params": {"resolution": res, "wall_albedo": albedo},
                          "methods": ["local", "path"], "max_spp": 1024})
            seen, count = {}, 0
            while len(seen) < 4:
                m = ws.receive_json()
                if m.get("type") == "error":
                    raise RuntimeError(m["message"])
                if m.get("pane") in ("a", "b"):
                    count += m["kernels"]
                    for kind in ("first", "full"):
                        if (m["pane"], kind) not in seen and (kind == "first" or not m["preview"]):
                            seen[m["pane"], kind] = time.perf_counter() - start
            marks.append(seen)
            kernels.append(count)
    w = WARM_MOVES
    pick = lambda pane, kind: [m[pane, kind] for m in marks[w:]]                          # noqa: E731
    return {"local": pick("a", "first"), "local_final": pick("a", "full"), "first_path": pick("b", "first"),
            "path_full": pick("b", "full"), "kernels_moving": sum(kernels[w:]),
            "first_view_local": marks[0]["a", "first"], "first_view_path": marks[0]["b", "first"]}


def _wait(predicate, seconds=120.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise RuntimeError("the explorer page did not answer in time")


def _browser_latencies(res: int) -> dict:
    """Through uvicorn and headless Chromium: slider input → frame painted, from the page's own marks."""
    reason = chromium.missing()
    if reason:
        return {"skipped": reason}
    try:
        import uvicorn
    except ImportError as exc:
        return {"skipped": f"{exc.name} is not installed"}
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select
    from compare.explore.app import create_app
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen(16)
    server = uvicorn.Server(uvicorn.Config(create_app(tempfile.mkdtemp(prefix="bench-explore-")),
                                           log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    driver = chromium.start()
    try:
        driver.get(f"http://127.0.0.1:{sock.getsockname()[1]}/")
        timings = lambda: driver.execute_script("return window.lightgapTimings || []")   # noqa: E731
        _wait(lambda: [t for t in timings() if t["pane"] == "b"])
        Select(driver.find_element(By.ID, "param-resolution")).select_by_value(str(res))
        slider = driver.find_element(By.ID, "param-wall_albedo")
        views = []
        for position in SLIDER:
            before = max([t["view"] for t in timings()] or [0])
            driver.execute_script("arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input'))",
                                  slider, position)
            mine = lambda: [t for t in timings() if t["view"] > before]                  # noqa: E731
            _wait(lambda: {(t["pane"], t["kind"]) for t in mine()} >= {("a", "first"), ("a", "full"),
                                                                        ("b", "first"), ("b", "full")})
            got = mine()
            width = driver.execute_script("return document.getElementById('pane-a').naturalWidth")
            if width != res:
                raise RuntimeError(f"the page shows {width} px frames, not {res}")
            views.append({(t["pane"], t["kind"]): t for t in got})
            time.sleep(0.2)
        views = views[WARM_MOVES:]
        ms = lambda t: (t["painted"] - t["input"]) / 1e3                                # noqa: E731
        pick = lambda pane, kind: [ms(v[pane, kind]) for v in views]                    # noqa: E731
        return {"local": pick("a", "first"), "local_final": pick("a", "full"), "first_path": pick("b", "first"),
                "path_full": pick("b", "full"),
                "transfer": [(v["a", "first"]["painted"] - v["a", "first"]["received"]) / 1e3 for v in views],
                "browser": driver.capabilities.get("browserVersion", "?")}
    finally:
        driver.quit()
        server.should_exit = True
        thread.join(timeout=30)


def _time_to_relmse(res: int, long_spp: int) -> dict:
    from compare import metrics
    from compare.explore import session
    from compare.engine.render import SceneSpec, render_loaded
    spec = SceneSpec.of("cornell-box", resolution=res)
    scene = mitsuba_scenes.load_dict(mitsuba_scenes.build("cornell-box", resolution=res))
    long = render_loaded(scene, spec, "path", long_spp, LONG_SEED).image
    view = session.parse_view({"scene": "cornell-box", "params": {"resolution": res}, "methods": ["local", "path"]})
    slots = session.Slots()
    warm = session.ViewRun(view, slots)                         # load and compile, as a page's first view does
    for _ in range(3):
        warm.step()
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
    return {"res": res, **_latencies(res), "browser": _browser_latencies(res),
            "relmse": _time_to_relmse(res, 256 if cfg.get("quick") else LONG_SPP)}


def _mmm(values) -> str:
    return "/".join(f"{v * 1e3:.0f}" for v in (min(values), statistics.median(values), max(values)))


def markdown(result, cfg):
    verdict = lambda ok: "met" if ok else "**missed**"                                   # noqa: E731
    res = result["res"]
    local, first = statistics.median(result["local"]), statistics.median(result["first_path"])
    browser = result["browser"]
    r = result["relmse"]
    rows = []
    if "skipped" not in browser:
        b_local, b_first = statistics.median(browser["local"]), statistics.median(browser["first_path"])
        rows += [f"| explore: slider to local frame painted (cornell-box {res}², through Chromium) | ≤ 150 ms | "
                 f"{b_local * 1e3:.0f} ms | {verdict(b_local <= LOCAL_TARGET)} |",
                 f"| explore: slider to first path frame painted (1-spp preview, through Chromium) | ≤ 300 ms | {b_first * 1e3:.0f} ms | "
                 f"{verdict(b_first <= FIRST_PATH_TARGET)} |"]
    rows += [
        f"| explore: slider to local frame (cornell-box {res}², in process) | ≤ 150 ms | {local * 1e3:.0f} ms | "
        f"{verdict(local <= LOCAL_TARGET)} |",
        f"| explore: slider to first path frame (in process) | ≤ 300 ms | {first * 1e3:.0f} ms | "
        f"{verdict(first <= FIRST_PATH_TARGET)} |",
        f"| explore: path to relMSE ≤ 0.05 vs its own {r['long_spp']} spp | ≤ 5 s | {r['seconds']:.2f} s | "
        f"{verdict(r['seconds'] <= SECONDS_TARGET)} |",
        f"| explore: kernels compiled while moving a slider | 0 | {result['kernels_moving']} | "
        f"{verdict(result['kernels_moving'] == 0)} |",
    ]
    details = ["### Live explorer (`lightgap explore`)", ""]
    if "skipped" in browser:
        details.append(f"- through the browser: not measured ({browser['skipped']})")
    else:
        details += [f"- {len(browser['local'])} wall_albedo slider moves in headless Chromium {browser['browser']} "
                    f"(page marks: input event → frame decoded for the next paint), min/median/max ms: "
                    f"local preview (1 spp) {_mmm(browser['local'])}; local at 16 spp {_mmm(browser['local_final'])}; "
                    f"path preview (1 spp) {_mmm(browser['first_path'])}; first accumulated path frame (4 spp) "
                    f"{_mmm(browser['path_full'])}; local preview received → painted (PNG decode) "
                    f"{_mmm(browser['transfer'])}"]
    details += [f"- in process ({len(result['local'])} moves over the WebSocket, Starlette test client, no paint), "
                f"min/median/max ms: local preview {_mmm(result['local'])}; local at 16 spp "
                f"{_mmm(result['local_final'])}; path preview {_mmm(result['first_path'])}; first accumulated "
                f"path frame {_mmm(result['path_full'])}",
                f"- the first view (scene load + JIT): local {result['first_view_local']:.2f} s, "
                f"path {result['first_view_path']:.2f} s",
                f"- relMSE {r['relmse']:.4f} reached at {r['spp']} spp (frames of 4 spp, live numbers and PNGs included)"]
    return rows, details


if __name__ == "__main__":
    cfg = {"quick": "--quick" in sys.argv}
    result = run(cfg)
    rows, details = markdown(result, cfg)
    print("\n".join(rows + [""] + details))
