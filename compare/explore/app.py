"""The explorer's web app (Starlette): its route table and the state its handlers share.

Routes
------
``GET /``              the page (``static/index.html``)
``GET /static/...``    its script and style sheet (Starlette's StaticFiles: nothing outside ``static/``)
``GET /api/scenes``    every scene's description (typed parameters) and every method's options
``POST /api/render``   a view (JSON) plus ``pane`` (a|b), ``seed`` → one frame; 4xx ``{"error"}`` on bad input
``POST /api/ladder``   a view plus optional ``max_depth``, ``ladder_spp`` → the bounce ladder's rows
``WS /ws``             the client sends views; the server streams frames of the latest one

The HTTP handlers are :mod:`.http`'s, the WebSocket's (one per message type) :mod:`.ws`'s, the
messages' parsing and limits :mod:`.messages`'. With a render store (``lightgap explore --cache DIR``,
default the user's cache) single renders, ladder rungs, final local frames and path accumulations are
read from it and written to it.
"""

from __future__ import annotations

from pathlib import Path

from local_shading.errors import InputError

from . import session

__all__ = ["create_app", "SAVE_ROOT"]

SAVE_ROOT = Path("reports") / "explore"


def _starlette():
    try:
        import starlette  # noqa: F401
    except ImportError:
        raise InputError("the explorer needs starlette and uvicorn: pip install 'lightgap[explore]'") from None


def create_app(save_root=None, default_scene: str | None = None, store=None):
    """The Starlette application; ``save_root`` is where "save this view" writes (default
    reports/explore); ``store`` a :class:`compare.engine.store.Store` live renders go through (None: none).

    Its ``state`` is what every handler reads: ``slots`` (one loaded scene per name), ``running`` (the
    views whose frames are being streamed now), ``store``, ``save_root`` and ``default_scene``.
    """
    _starlette()
    # optional (the 'explore' extra): starlette, and the handlers built on it, only when the explorer is served
    from starlette.applications import Starlette
    from starlette.routing import Mount, Route, WebSocketRoute
    from starlette.staticfiles import StaticFiles

    from . import http, ws

    routes = [Route("/", http.index),
              Route("/api/scenes", http.scenes),
              Route("/api/render", http.render, methods=["POST"]),
              Route("/api/ladder", http.ladder, methods=["POST"]),
              WebSocketRoute("/ws", ws.endpoint),
              Mount("/static", app=StaticFiles(directory=http.STATIC), name="static")]
    app = Starlette(routes=routes)
    app.state.slots = session.Slots()
    app.state.running = set()
    app.state.store = store
    app.state.save_root = Path(save_root) if save_root is not None else SAVE_ROOT
    app.state.default_scene = default_scene
    return app
