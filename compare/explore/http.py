"""The explorer's HTTP handlers: the page, the scene list, one frame, one bounce ladder.

Each reads the app's state (``request.app.state``: ``slots``, ``store``, ``default_scene``, set by
:func:`compare.explore.app.create_app`). A refused request answers ``{"error": one line}``: 413 for a
body too large, else 400. Starlette (the 'explore' extra) is imported at the top: this module is
imported only when the app is made.
"""

from __future__ import annotations

import asyncio
import base64
from pathlib import Path

from starlette.responses import FileResponse, JSONResponse

import mitsuba_scenes
from global_shading.lightpaths import classes as light_classes
from local_shading.errors import InputError

from ..engine import methods as methods_mod
from ..engine.render import check_seed, check_spp
from ..image.display import TONEMAPS
from . import session
from .messages import TooLarge, ladder_row, one_line, parse_json, too_long

__all__ = ["index", "ladder", "read_body", "render", "scenes", "scenes_payload", "STATIC"]

STATIC = Path(__file__).resolve().parent / "static"


def _refused(exc: InputError):
    """The JSON answer to a refused request: 413 for a body too large, else 400."""
    return JSONResponse({"error": one_line(exc)}, status_code=413 if isinstance(exc, TooLarge) else 400)


async def read_body(request) -> bytes:
    """The request's body, at most :data:`~compare.explore.session.MAX_MESSAGE` bytes: refused on its
    Content-Length before a byte is read, and a chunked body is read only up to the limit."""
    length = request.headers.get("content-length")
    if length is not None:
        if not length.strip().isdigit():
            raise InputError(f"bad Content-Length {length[:20]!r}")
        if int(length) > session.MAX_MESSAGE:
            raise too_long(int(length))
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > session.MAX_MESSAGE:
            raise too_long(size, exact=False)
        chunks.append(chunk)
    return b"".join(chunks)


def scenes_payload() -> dict:
    """What the page builds its controls from: scene descriptions and method options."""
    methods = {}
    for name, spec in methods_mod.SPECS.items():
        methods[name] = {"side": spec.side, "options": {k: {"kind": o.kind, "low": o.low, "high": o.high}
                                                        for k, o in spec.options.items()}}
    # the class picker of a lightpaths pane: one class, or all classes but one
    methods["lightpaths"]["options"]["show"]["choices"] = ["all"] + light_classes.names() + \
        [f"-{n}" for n in light_classes.names()]
    # radiosity's pane controls: the patch count is a number field; its display a choice
    display = methods_mod.SPECS["radiosity"].options["display"]
    methods["radiosity"]["options"]["display"]["choices"] = [v.strip() for v in display.values.split(",")]
    return {"scenes": [mitsuba_scenes.describe(n) for n in mitsuba_scenes.names()], "methods": methods,
            "tonemaps": list(TONEMAPS), "defaults": {"methods": list(session.DEFAULT_METHODS)},
            "frame_spp": session.FRAME_SPP, "max_spp": session.MAX_GLOBAL_SPP}


async def index(request):
    """``GET /``: the page."""
    return FileResponse(STATIC / "index.html", media_type="text/html")


async def scenes(request):
    """``GET /api/scenes``: :func:`scenes_payload`, with the scene the page opens on."""
    payload = await asyncio.to_thread(scenes_payload)
    payload["defaults"]["scene"] = request.app.state.default_scene or "cornell-box"
    return JSONResponse(payload)


def _one_frame(state, view, method, seed):
    """One frame of ``method`` for ``view``: from the store when it holds it, else rendered (and stored)."""
    store = state.store
    key = session.plain_key(view.spec, method, view.spp, seed) if store is not None else None
    found = store.get(key) if key else None
    if found is not None:
        return session.Frame(found.image, method.label, found.spp, 0.0, False, 0, cached=True)
    frame = state.slots[view.scene].render(view, method, view.spp, seed)
    if key:
        session.store_put(store, key, frame.result)
    return frame


async def render(request):
    """``POST /api/render``: a view plus ``pane`` (a|b) and ``seed`` → that pane's frame."""
    try:
        data = parse_json(await read_body(request))
        pane = data.pop("pane", "a")
        seed = data.pop("seed", 0)
        if pane not in ("a", "b"):
            raise InputError(f"pane must be 'a' or 'b', got {pane!r}")
        view = session.parse_view(data)
        seed = check_seed(session.cli_text(seed, "seed"))   # as --seed: 1.5 and true are refused
        method = view.methods["ab".index(pane)]
        frame = await asyncio.to_thread(_one_frame, request.app.state, view, method, seed)
    except InputError as exc:
        return _refused(exc)
    png = base64.b64encode(session.encode_png(frame.image, view.display)).decode()
    return JSONResponse({"type": "frame", "pane": pane, "png": png, "method": frame.method, "spp": frame.spp,
                           "seed": seed, "seconds": frame.seconds, "rebuilt": frame.rebuilt,
                           "kernels": frame.kernels, "cached": frame.cached})


def _ladder_options(data: dict) -> tuple[int, int]:
    max_depth = data.pop("max_depth", session.LADDER_MAX_DEPTH)
    spp = check_spp(data.pop("ladder_spp", session.LADDER_SPP))
    if spp > session.MAX_GLOBAL_SPP:
        raise InputError(f"ladder_spp must be at most {session.MAX_GLOBAL_SPP} in the explorer")
    return max_depth, spp


async def ladder(request):
    """``POST /api/ladder``: a view plus optional ``max_depth`` and ``ladder_spp`` → its bounce ladder's rows."""
    state = request.app.state
    try:
        data = parse_json(await read_body(request))
        max_depth, spp = _ladder_options(data)
        view = session.parse_view(data)
        rows = await asyncio.to_thread(lambda: [ladder_row(r, view.display) for r in
                                                session.ladder(view, state.slots, state.store, max_depth, spp)])
    except InputError as exc:
        return _refused(exc)
    return JSONResponse({"type": "ladder", "scene": view.scene, "params": view.params, "rows": rows})
