"""The explorer's web app (Starlette): the page, its static files, a JSON API and one WebSocket.

Routes
------
``GET /``              the page (``static/index.html``)
``GET /static/...``    its script and style sheet (Starlette's StaticFiles: nothing outside ``static/``)
``GET /api/scenes``    every scene's description (typed parameters) and every method's options
``POST /api/render``   a view (JSON) plus ``pane`` (a|b), ``seed`` → one frame; 4xx ``{"error"}`` on bad input
``POST /api/ladder``   a view plus optional ``max_depth``, ``ladder_spp`` → the bounce ladder's rows
``WS /ws``             the client sends views; the server streams frames of the latest one

On the WebSocket a new view cancels the previous view's jobs (asyncio tasks): a render already
running in its thread finishes, but its frame is never sent; ``{"type": "save"}`` writes the current
view into the save folder; ``{"type": "ladder"}`` streams the current view's bounce ladder, one
``{"type": "rung"}`` per rung, then ``{"type": "ladder", "rows": [...]}``. A bad message gets
``{"type": "error", "message": ...}`` and the connection stays open.

With a render store (``lightgap explore --cache DIR``, default the user's cache) single renders,
ladder rungs, final local frames and path accumulations are read from it and written to it.
"""

from __future__ import annotations

import asyncio
import base64
import json
from pathlib import Path

import mitsuba_scenes
from global_shading.lightpaths import classes as light_classes
from local_shading.errors import InputError

from ..engine import methods as methods_mod
from ..engine.render import check_seed, check_spp
from ..image.display import TONEMAPS
from . import session

__all__ = ["create_app", "ladder_row", "SAVE_ROOT", "scenes_payload", "STATIC", "TooLarge"]

STATIC = Path(__file__).resolve().parent / "static"
SAVE_ROOT = Path("reports") / "explore"


def _starlette():
    try:
        import starlette  # noqa: F401
    except ImportError:
        raise InputError("the explorer needs starlette and uvicorn: pip install 'lightgap[explore]'") from None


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


def _one_line(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


class TooLarge(InputError):
    """A request body over :data:`compare.explore.session.MAX_MESSAGE` (HTTP 413)."""


def _too_long(size, exact: bool = True) -> TooLarge:
    return TooLarge(f"message too long ({size}{'' if exact else '+'} bytes; at most {session.MAX_MESSAGE})")


def _nesting(data) -> int:
    """How deep arrays and objects nest in parsed JSON (iteratively: no recursion to overflow)."""
    deepest, todo = 0, [(data, 1)]
    while todo:
        item, depth = todo.pop()
        if isinstance(item, (dict, list)):
            deepest = max(deepest, depth)
            if depth <= session.MAX_NESTING:
                todo.extend((v, depth + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def _parse_json(text) -> dict:
    if isinstance(text, (bytes, bytearray)):
        text = text.decode("utf-8", errors="replace")
    if len(text) > session.MAX_MESSAGE:
        raise _too_long(len(text))
    try:
        data = json.loads(text)
    except RecursionError:                  # '[' * 50000: the parser's own stack, before any value
        raise InputError(f"malformed JSON: nested more than {session.MAX_NESTING} levels deep") from None
    except ValueError as exc:
        raise InputError(f"malformed JSON: {exc}") from None
    if _nesting(data) > session.MAX_NESTING:
        raise InputError(f"malformed JSON: nested more than {session.MAX_NESTING} levels deep")
    if not isinstance(data, dict):
        raise InputError(f"a message must be a JSON object, got {type(data).__name__}")
    return data


async def _body(request) -> bytes:
    """The request's body, at most :data:`~compare.explore.session.MAX_MESSAGE` bytes: refused on its
    Content-Length before a byte is read, and a chunked body is read only up to the limit."""
    length = request.headers.get("content-length")
    if length is not None:
        if not length.strip().isdigit():
            raise InputError(f"bad Content-Length {length[:20]!r}")
        if int(length) > session.MAX_MESSAGE:
            raise _too_long(int(length))
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > session.MAX_MESSAGE:
            raise _too_long(size, exact=False)
        chunks.append(chunk)
    return b"".join(chunks)


def _refused(exc: InputError, response):
    """The JSON answer to a refused request: 413 for a body too large, else 400."""
    return response({"error": _one_line(exc)}, status_code=413 if isinstance(exc, TooLarge) else 400)


def ladder_row(row: dict, shown) -> dict:
    """One rung as JSON: its numbers and its pictures (PNG, base64) under the view's display."""
    out = {k: v for k, v in row.items() if k not in ("image", "added_image")}
    out["png"] = base64.b64encode(session.encode_png(row["image"], shown)).decode()
    if row["added_image"] is not None:   # the light of this bounce alone (noise can dip below 0: shown as 0)
        out["added_png"] = base64.b64encode(session.encode_png(row["added_image"], shown)).decode()
    return out


def _ladder_options(data: dict) -> tuple[int, int]:
    max_depth = data.pop("max_depth", session.LADDER_MAX_DEPTH)
    spp = check_spp(data.pop("ladder_spp", session.LADDER_SPP))
    if spp > session.MAX_GLOBAL_SPP:
        raise InputError(f"ladder_spp must be at most {session.MAX_GLOBAL_SPP} in the explorer")
    return max_depth, spp


def create_app(save_root=None, default_scene: str | None = None, store=None):
    """The Starlette application; ``save_root`` is where "save this view" writes (default
    reports/explore); ``store`` a :class:`compare.engine.store.Store` live renders go through (None: none)."""
    _starlette()
    from starlette.applications import Starlette     # optional (the 'explore' extra): only when the explorer is served
    from starlette.responses import FileResponse, JSONResponse
    from starlette.routing import Mount, Route, WebSocketRoute
    from starlette.staticfiles import StaticFiles
    from starlette.websockets import WebSocketDisconnect

    slots = session.Slots()
    running: set = set()                    # the views whose frames are being streamed now
    root = Path(save_root) if save_root is not None else SAVE_ROOT

    async def index(request):
        return FileResponse(STATIC / "index.html", media_type="text/html")

    async def scenes(request):
        payload = await asyncio.to_thread(scenes_payload)
        payload["defaults"]["scene"] = default_scene or "cornell-box"
        return JSONResponse(payload)

    async def render(request):
        try:
            data = _parse_json(await _body(request))
            pane = data.pop("pane", "a")
            seed = data.pop("seed", 0)
            if pane not in ("a", "b"):
                raise InputError(f"pane must be 'a' or 'b', got {pane!r}")
            view = session.parse_view(data)
            seed = check_seed(session.cli_text(seed, "seed"))   # as --seed: 1.5 and true are refused
            method = view.methods["ab".index(pane)]
            frame = await asyncio.to_thread(one_frame, view, method, seed)
        except InputError as exc:
            return _refused(exc, JSONResponse)
        png = base64.b64encode(session.encode_png(frame.image, view.display)).decode()
        return JSONResponse({"type": "frame", "pane": pane, "png": png, "method": frame.method, "spp": frame.spp,
                             "seed": seed, "seconds": frame.seconds, "rebuilt": frame.rebuilt,
                             "kernels": frame.kernels, "cached": frame.cached})

    def one_frame(view, method, seed):
        key = session.plain_key(view.spec, method, view.spp, seed) if store is not None else None
        found = store.get(key) if key else None
        if found is not None:
            return session.Frame(found.image, method.label, found.spp, 0.0, False, 0, cached=True)
        frame = slots[view.scene].render(view, method, view.spp, seed)
        if key:
            session.store_put(store, key, frame.result)
        return frame

    async def ladder(request):
        try:
            data = _parse_json(await _body(request))
            max_depth, spp = _ladder_options(data)
            view = session.parse_view(data)
            rows = await asyncio.to_thread(lambda: [ladder_row(r, view.display) for r in
                                                    session.ladder(view, slots, store, max_depth, spp)])
        except InputError as exc:
            return _refused(exc, JSONResponse)
        return JSONResponse({"type": "ladder", "scene": view.scene, "params": view.params, "rows": rows})

    async def stream_ladder(websocket, run: session.ViewRun):
        """Send the bounce ladder of ``run``'s view, rung by rung; cancelled with the view."""
        rows = []
        rungs = session.ladder(run.view, slots, store, cancelled=run.cancelled)
        try:
            while True:
                row = await asyncio.to_thread(next, rungs, None)
                if row is None or run.cancelled.is_set():
                    break
                row = ladder_row(row, run.view.display)
                rows.append({k: v for k, v in row.items() if not k.endswith("png")})
                await websocket.send_json({"type": "rung", "view": run.number, **row})
            if not run.cancelled.is_set():
                await websocket.send_json({"type": "ladder", "view": run.number, "rows": rows})
        except asyncio.CancelledError:
            raise
        except InputError as exc:
            await _send(websocket, {"type": "error", "message": _one_line(exc)})
        except Exception as exc:
            await _send(websocket, {"type": "error", "message": f"ladder failed: {_one_line(exc)}"})

    async def stream(websocket, run: session.ViewRun):
        """Send the frames of ``run`` until it is done; cancelled when the next view arrives."""
        running.add(run)
        try:
            while True:
                messages = await asyncio.to_thread(run.step)
                if messages is None:
                    return
                for message in messages:
                    await websocket.send_json(message)
        except asyncio.CancelledError:
            run.cancelled.set()
            raise
        except InputError as exc:
            await _send(websocket, {"type": "error", "message": _one_line(exc)})
        except Exception as exc:            # a closed socket, a failed render: this job ends, the app serves on
            run.cancelled.set()
            await _send(websocket, {"type": "error", "message": f"render failed: {_one_line(exc)}"})
        finally:
            running.discard(run)

    async def _send(websocket, message):
        try:
            await websocket.send_json(message)
        except Exception:
            pass                            # the client has gone

    async def ws(websocket):
        await websocket.accept()
        job: asyncio.Task | None = None
        ladder_job: asyncio.Task | None = None
        run: session.ViewRun | None = None
        views = 0                           # this connection's view number: frames carry it
        try:
            while True:
                message = await websocket.receive()
                if message["type"] == "websocket.disconnect":
                    break
                try:
                    data = _parse_json(message.get("text") if message.get("text") is not None
                                       else message.get("bytes") or b"")
                    if data.get("type") == "save":
                        if run is None:
                            raise InputError("nothing to save yet: send a view first")
                        try:
                            folder = await asyncio.to_thread(run.save, root)
                        except (OSError, RuntimeError, ValueError) as exc:   # InputError passes: already one line
                            if isinstance(exc, InputError):
                                raise
                            raise InputError(f"could not save the view: {_one_line(exc)}") from None
                        await websocket.send_json({"type": "saved", "folder": str(folder)})
                        continue
                    if data.get("type") == "ladder":
                        if run is None:
                            raise InputError("no view yet: send a view before asking for its bounce ladder")
                        if ladder_job is not None:
                            ladder_job.cancel()
                        ladder_job = asyncio.create_task(stream_ladder(websocket, run))
                        continue
                    if data.get("type", "view") != "view":
                        raise InputError(f"unknown message type {data.get('type')!r} (valid: view, save, ladder)")
                    view = session.parse_view(data)
                except InputError as exc:
                    await websocket.send_json({"type": "error", "message": _one_line(exc)})
                    continue
                if job is not None:
                    job.cancel()
                    run.cancelled.set()
                if ladder_job is not None:
                    ladder_job.cancel()
                views += 1
                run = session.ViewRun(view, slots, views, store)
                await websocket.send_json({"type": "view", "view": views, "scene": view.scene,
                                           "params": view.params, "methods": [m.label for m in view.methods]})
                job = asyncio.create_task(stream(websocket, run))
        except WebSocketDisconnect:
            pass
        finally:
            if job is not None:
                job.cancel()
                run.cancelled.set()
            if ladder_job is not None:
                ladder_job.cancel()

    routes = [Route("/", index), Route("/api/scenes", scenes), Route("/api/render", render, methods=["POST"]),
              Route("/api/ladder", ladder, methods=["POST"]),
              WebSocketRoute("/ws", ws), Mount("/static", app=StaticFiles(directory=STATIC), name="static")]
    app = Starlette(routes=routes)
    app.state.slots, app.state.running, app.state.store = slots, running, store
    return app
