"""The ``explore`` subcommand: start the explorer's web app and open it in the browser."""

from __future__ import annotations

import socket
import webbrowser

import mitsuba_scenes
from local_shading.errors import InputError

from ..engine.store import Store
from ..explore.app import SAVE_ROOT, create_app
from .arguments import add_cache_argument

__all__ = ["add_parser", "MAX_PORT", "PARSERS", "RUN", "run"]

MAX_PORT = 65535


def add_parser(sub, command) -> None:
    """The ``explore`` subcommand's arguments (``command`` is cli's helper that adds the common ones)."""
    p = command(sub, "explore", None,
                ["lightgap explore", "lightgap explore cornell-box --port 8000 --no-browser",
                 "lightgap explore --host 0.0.0.0 --port 8000     (share with a classroom)"],
                "Serves a page on 127.0.0.1 (use --host to share) that renders the scene with two methods "
                "side by side (default local | path, the path pane accumulating), with their difference and "
                "live numbers. Needs the 'explore' extra: pip install 'lightgap[explore]'.")
    p.add_argument("scene", nargs="?", default="cornell-box", help="scene shown first (default cornell-box)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", default="0", help=f"port, 0..{MAX_PORT} (default 0: a free one; the URL is printed)")
    p.add_argument("--no-browser", action="store_true", help="do not open a browser")
    p.add_argument("--out", metavar="DIR", help="where 'save this view' writes (default reports/explore)")
    add_cache_argument(p, "; a view seen before is shown from it, and finished renders are kept there")


def run(args, console) -> int:
    if args.scene not in mitsuba_scenes.names():
        raise InputError(f"unknown scene '{args.scene}' (valid: {', '.join(mitsuba_scenes.names())})")
    if not args.host.strip():              # '' binds every interface: an unset variable must not share the page
        raise InputError("--host: an empty address (an unset variable?) would serve on every interface; "
                         "give 127.0.0.1, or 0.0.0.0 to share on purpose")
    try:
        port = int(args.port)
    except ValueError:
        raise InputError(f"--port must be a whole number, got {args.port!r}") from None
    if not 0 <= port <= MAX_PORT:
        raise InputError(f"--port must lie in 0..{MAX_PORT}, got {port}")
    app = create_app(args.out or SAVE_ROOT, default_scene=args.scene, store=Store(args.cache))
    try:
        import uvicorn     # optional (the 'explore' extra): only when the explorer is served
    except ImportError:
        raise InputError("the explorer needs uvicorn: pip install 'lightgap[explore]'") from None
    sock = socket.socket(socket.AF_INET6 if ":" in args.host else socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((args.host, port))
    except OSError as exc:
        raise InputError(f"cannot listen on {args.host}:{port}: {exc.strerror or exc}") from None
    sock.listen(128)                       # before the URL is printed: early connections queue
    host, port = sock.getsockname()[:2]
    url = f"http://{f'[{host}]' if ':' in host else host}:{port}/"
    print(f"lightgap explore: serving {url}  (Ctrl-C stops)", flush=True)
    if not args.no_browser:
        webbrowser.open(url)
    from uvicorn.config import WS_PROTOCOLS     # optional (the 'explore' extra): only when the explorer is served
    ws = "websockets-sansio" if "websockets-sansio" in WS_PROTOCOLS else "websockets"   # uvicorn >= 0.35
    server = uvicorn.Server(uvicorn.Config(app, log_level="warning", ws=ws))
    server.run(sockets=[sock])
    return 0


PARSERS = {"explore": add_parser}
RUN = {"explore": run}
