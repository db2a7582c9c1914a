"""The explorer's WebSocket: the client sends views, the server streams the frames of the latest one.

One handler per message type (:data:`HANDLERS`): ``view`` (the default when ``type`` is absent)
cancels the previous view's jobs — a render already running in its thread finishes, but its frame
is never sent — and streams the new view's frames; ``save`` writes the current view into the save
folder; ``ladder`` streams the current view's bounce ladder, one ``{"type": "rung"}`` per rung, then
``{"type": "ladder", "rows": [...]}``. A bad message gets ``{"type": "error", "message": ...}`` and
the connection stays open.

The shared state is the app's (``websocket.app.state``: ``slots``, ``running``, ``store``,
``save_root``, set by :func:`compare.explore.app.create_app`); a :class:`Connection` holds one
socket's own: its current view, its jobs, its view count. Starlette (the 'explore' extra) is
imported at the top: this module is imported only when the app is made.
"""

from __future__ import annotations

import asyncio

from starlette.websockets import WebSocketDisconnect

from local_shading.errors import InputError

from . import session
from .messages import ladder_row, one_line, parse_json

__all__ = ["Connection", "endpoint", "HANDLERS"]


async def _send(websocket, message) -> None:
    """Send ``message`` if the client is still there."""
    try:
        await websocket.send_json(message)
    except Exception:
        pass                            # the client has gone


class Connection:
    """One WebSocket's state: the view it shows (:class:`~compare.explore.session.ViewRun`), the jobs
    streaming it (asyncio tasks) and its view number, which its frames carry."""

    def __init__(self, websocket):
        self.websocket = websocket
        self.state = websocket.app.state
        self.run: session.ViewRun | None = None
        self.job: asyncio.Task | None = None
        self.ladder_job: asyncio.Task | None = None
        self.views = 0

    def cancel(self) -> None:
        """Stop the current view's jobs (its frames and its ladder)."""
        if self.job is not None:
            self.job.cancel()
            self.run.cancelled.set()
        if self.ladder_job is not None:
            self.ladder_job.cancel()

    async def stream(self, run: session.ViewRun) -> None:
        """Send the frames of ``run`` until it is done; cancelled when the next view arrives."""
        running = self.state.running
        running.add(run)
        try:
            while True:
                messages = await asyncio.to_thread(run.step)
                if messages is None:
                    return
                for message in messages:
                    await self.websocket.send_json(message)
        except asyncio.CancelledError:
            run.cancelled.set()
            raise
        except InputError as exc:
            await _send(self.websocket, {"type": "error", "message": one_line(exc)})
        except Exception as exc:            # a closed socket, a failed render: this job ends, the app serves on
            run.cancelled.set()
            await _send(self.websocket, {"type": "error", "message": f"render failed: {one_line(exc)}"})
        finally:
            running.discard(run)

    async def stream_ladder(self, run: session.ViewRun) -> None:
        """Send the bounce ladder of ``run``'s view, rung by rung; cancelled with the view."""
        rows = []
        rungs = session.ladder(run.view, self.state.slots, self.state.store, cancelled=run.cancelled)
        try:
            while True:
                row = await asyncio.to_thread(next, rungs, None)
                if row is None or run.cancelled.is_set():
                    break
                row = ladder_row(row, run.view.display)
                rows.append({k: v for k, v in row.items() if not k.endswith("png")})
                await self.websocket.send_json({"type": "rung", "view": run.number, **row})
            if not run.cancelled.is_set():
                await self.websocket.send_json({"type": "ladder", "view": run.number, "rows": rows})
        except asyncio.CancelledError:
            raise
        except InputError as exc:
            await _send(self.websocket, {"type": "error", "message": one_line(exc)})
        except Exception as exc:
            await _send(self.websocket, {"type": "error", "message": f"ladder failed: {one_line(exc)}"})


async def on_view(connection: Connection, data: dict) -> None:
    """A new view: the previous one's jobs are cancelled, this one's frames streamed."""
    view = session.parse_view(data)
    connection.cancel()
    connection.views += 1
    run = connection.run = session.ViewRun(view, connection.state.slots, connection.views, connection.state.store)
    await connection.websocket.send_json({"type": "view", "view": connection.views, "scene": view.scene,
                                          "params": view.params, "methods": [m.label for m in view.methods]})
    connection.job = asyncio.create_task(connection.stream(run))


async def on_save(connection: Connection, data: dict) -> None:
    """Write the current view into the save folder; answer ``{"type": "saved", "folder": ...}``."""
    if connection.run is None:
        raise InputError("nothing to save yet: send a view first")
    try:
        folder = await asyncio.to_thread(connection.run.save, connection.state.save_root)
    except InputError:
        raise                           # already one line
    except (OSError, RuntimeError, ValueError) as exc:
        raise InputError(f"could not save the view: {one_line(exc)}") from None
    await connection.websocket.send_json({"type": "saved", "folder": str(folder)})


async def on_ladder(connection: Connection, data: dict) -> None:
    """Stream the current view's bounce ladder (a ladder already streaming is cancelled)."""
    if connection.run is None:
        raise InputError("no view yet: send a view before asking for its bounce ladder")
    if connection.ladder_job is not None:
        connection.ladder_job.cancel()
    connection.ladder_job = asyncio.create_task(connection.stream_ladder(connection.run))


HANDLERS = {"view": on_view, "save": on_save, "ladder": on_ladder}


def _handler(data: dict):
    kind = data.get("type", "view")
    handler = HANDLERS.get(kind) if isinstance(kind, str) else None
    if handler is None:
        raise InputError(f"unknown message type {kind!r} (valid: {', '.join(HANDLERS)})")
    return handler


async def endpoint(websocket) -> None:
    """``WS /ws``: each message goes to its type's handler; a refused one is answered with one line."""
    await websocket.accept()
    connection = Connection(websocket)
    try:
        while True:
            message = await websocket.receive()
            if message["type"] == "websocket.disconnect":
                break
            try:
                data = parse_json(message.get("text") if message.get("text") is not None
                                  else message.get("bytes") or b"")
                await _handler(data)(connection, data)
            except InputError as exc:
                await websocket.send_json({"type": "error", "message": one_line(exc)})
    except WebSocketDisconnect:
        pass
    finally:
        connection.cancel()
