"""What goes over the explorer's wire, for HTTP and the WebSocket alike: a JSON message parsed within
its limits (:data:`~compare.explore.session.MAX_MESSAGE` bytes, :data:`~compare.explore.session.MAX_NESTING`
levels), a refusal's one line, and a bounce-ladder rung as JSON."""

from __future__ import annotations

import base64
import json

from local_shading.errors import InputError

from . import session

__all__ = ["ladder_row", "nesting", "one_line", "parse_json", "too_long", "TooLarge"]


class TooLarge(InputError):
    """A message over :data:`compare.explore.session.MAX_MESSAGE` (HTTP 413)."""


def too_long(size, exact: bool = True) -> TooLarge:
    """The refusal of a message of ``size`` bytes (``exact=False``: at least that many)."""
    return TooLarge(f"message too long ({size}{'' if exact else '+'} bytes; at most {session.MAX_MESSAGE})")


def one_line(exc: BaseException) -> str:
    """An exception as the one line a client is shown."""
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def nesting(data) -> int:
    """How deep arrays and objects nest in parsed JSON (iteratively: no recursion to overflow).

    >>> nesting({"a": [1, {"b": 2}]}), nesting(3)
    (3, 0)
    """
    deepest, todo = 0, [(data, 1)]
    while todo:
        item, depth = todo.pop()
        if isinstance(item, (dict, list)):
            deepest = max(deepest, depth)
            if depth <= session.MAX_NESTING:
                todo.extend((v, depth + 1) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def parse_json(text) -> dict:
    """One message (text or bytes) as a JSON object; anything else is refused with one line."""
    if isinstance(text, (bytes, bytearray)):
        text = text.decode("utf-8", errors="replace")
    if len(text) > session.MAX_MESSAGE:
        raise too_long(len(text))
    try:
        data = json.loads(text)
    except RecursionError:                  # '[' * 50000: the parser's own stack, before any value
        raise InputError(f"malformed JSON: nested more than {session.MAX_NESTING} levels deep") from None
    except ValueError as exc:
        raise InputError(f"malformed JSON: {exc}") from None
    if nesting(data) > session.MAX_NESTING:
        raise InputError(f"malformed JSON: nested more than {session.MAX_NESTING} levels deep")
    if not isinstance(data, dict):
        raise InputError(f"a message must be a JSON object, got {type(data).__name__}")
    return data


def ladder_row(row: dict, shown) -> dict:
    """One rung as JSON: its numbers and its pictures (PNG, base64) under the view's display."""
    out = {k: v for k, v in row.items() if k not in ("image", "added_image")}
    out["png"] = base64.b64encode(session.encode_png(row["image"], shown)).decode()
    if row["added_image"] is not None:   # the light of this bounce alone (noise can dip below 0: shown as 0)
        out["added_png"] = base64.b64encode(session.encode_png(row["added_image"], shown)).decode()
    return out
