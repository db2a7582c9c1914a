r"""Classes of light: named light path expressions, the default partition, and the shares of a render.

The default classes cut all light into six kinds a student can name. Write a path light to
eye as ``L w E`` and ``N`` for a non-specular event (``[DG]``):

==========  ==============================================  ====================
name        what it is                                      expression
==========  ==============================================  ====================
emitters    emitters seen directly                          ``LE``
direct      direct diffuse and glossy: the Phong model      ``L[DG]E``
indirect    indirect diffuse and glossy: colour bleeding    ``L[DG][DG]+E``
caustics    light through glass or off a mirror onto a      ``L.*S[DG]E``
            diffuse or glossy surface
mirrors     everything seen in mirrors and through glass,   ``L.*SE``
            the lamps' reflections included
rest        the rest: light that met a specular surface     ``L.*S.*[DG][DG]E``
            and then bounced twice more (caustics' light
            bounced on)
==========  ==============================================  ====================

They partition every path ``L w E``: ``w`` empty is ``emitters``; ``w`` ending in ``S`` is
``mirrors``; ``w = uN``: ``u`` empty is ``direct``, ``u`` ending in ``S`` is ``caustics``,
``u`` ending in ``N`` is ``indirect`` when ``w`` has no ``S`` and ``rest`` when it has one.
:func:`partition_failures` proves it on the automata for paths of every length.

(The issue's ``L.*[DG].*S+E`` for the mirrors would leave a lamp seen in a mirror, ``LS+E``,
to the rest; here it is seen in the mirror.)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from local_shading.errors import InputError

from .expressions import DFA, SCATTERING, SYMBOL, SYMBOLS, compile_expression

__all__ = ["class_images", "DEFAULT", "expressions", "format_classes", "LightClass", "MAX_CLASSES", "names",
           "parse_classes", "partition_failures", "shares"]


class LightClass(NamedTuple):
    """A named expression; ``name`` names its AOV (``name.R``, ``name.G``, ``name.B``)."""
    name: str
    title: str
    expression: str


DEFAULT = (
    LightClass("emitters", "emitters seen", "LE"),
    LightClass("direct", "direct diffuse and glossy (the Phong model)", "L[DG]E"),
    LightClass("indirect", "indirect diffuse and glossy (colour bleeding)", "L[DG][DG]+E"),
    LightClass("caustics", "caustics (light through glass or off a mirror onto a surface)", "L.*S[DG]E"),
    LightClass("mirrors", "seen in mirrors and glass", "L.*SE"),
    LightClass("rest", "the rest (caustics' light bounced on)", "L.*S.*[DG][DG]E"),
)
# a kernel keeps 4 values per class and lane (a state and RGB); beyond this many it grows for little use
MAX_CLASSES = 32


def names(classes=DEFAULT) -> list[str]:
    return [c.name for c in classes]


def expressions(classes=DEFAULT) -> list[str]:
    return [c.expression for c in classes]


def _valid_name(name: str) -> bool:
    return bool(name) and name[0].isalpha() and all(ch.isalnum() or ch in "_-" for ch in name)


def parse_classes(text) -> tuple[LightClass, ...]:
    """Classes from ``"LE; L[DG]E"`` or ``"seen=LE; phong=L[DG]E"`` (``;`` separates them, since
    expressions hold ``|``; an unnamed expression is named ``lpe1``, ``lpe2``, … by its place), or
    from a sequence of such items; the item ``default`` stands for the six of :data:`DEFAULT` (so
    ``"default; whitted=L[DG]S*E"`` adds one), and no item at all is :data:`DEFAULT`. Each expression
    is compiled here, so a malformed one is refused before any render."""
    items = [t.strip() for t in text.split(";")] if isinstance(text, str) else [str(t).strip() for t in text]
    items = [t for t in items if t]
    if not items or items == ["default"]:
        return DEFAULT
    out = []
    for i, item in enumerate(items, start=1):
        if item == "default":
            out.extend(DEFAULT)
            continue
        name, eq, expression = item.partition("=")
        if not eq:
            name, expression = f"lpe{i}", item
        name = name.strip()
        if not _valid_name(name):
            raise InputError(f"lightpaths: class name '{name}' must start with a letter and hold only "
                             f"letters, digits, '_' and '-'")
        compile_expression(expression)
        out.append(LightClass(name, expression.strip(), expression.strip()))
    if len(out) > MAX_CLASSES:
        raise InputError(f"lightpaths: {len(out)} classes; at most {MAX_CLASSES}")
    repeated = sorted({n for n in names(out) if names(out).count(n) > 1})
    if repeated:
        raise InputError(f"lightpaths: class name {', '.join(repeated)} given twice")
    return tuple(out)


def format_classes(classes) -> str:
    """The text :func:`parse_classes` reads back."""
    return "; ".join(f"{c.name}={c.expression}" for c in classes)


def partition_failures(dfas: list[DFA], limit: int = 5) -> list[tuple[str, int]]:
    """Paths ``L w E`` (w of any length) that not exactly one DFA accepts, with how many do:
    empty when the expressions partition all light.

    Runs all DFAs together (the product automaton) from their states after ``E`` over the
    scattering events, breadth first; each product state is visited once, so every length is
    covered and the shortest witnesses are found first."""
    eye, light = SYMBOL["E"], SYMBOL["L"]
    start = tuple(d.table[0][eye] for d in dfas)
    seen = {start: ""}
    frontier = [start]
    failures = []
    while frontier and len(failures) < limit:
        following = []
        for state in frontier:
            count = sum(d.table[s][light] in d.accepting for d, s in zip(dfas, state))
            if count != 1:
                # seen[] holds the events eye first: the path light first is its reverse
                failures.append(("L" + "".join(reversed(seen[state].split())) + "E", count))
            for k in sorted(SCATTERING):
                nxt = tuple(d.table[s][k] for d, s in zip(dfas, state))
                if nxt not in seen:
                    seen[nxt] = seen[state] + " " + SYMBOLS[k]
                    following.append(nxt)
        frontier = following
    return failures[:limit]


def shares(aovs: dict, classes=DEFAULT, image=None) -> dict:
    """Each class's share of the light of a render: {name: Σ class / Σ image} over all pixels and
    channels (``aovs`` maps ``name.R`` … to H×W arrays, as :class:`compare.render.Render` holds them;
    ``image`` H×W×3 is the beauty image, else the classes' sum)."""
    totals = {c.name: float(sum(np.asarray(aovs[f"{c.name}.{ch}"], np.float64).sum() for ch in "RGB"))
              for c in classes}
    whole = float(np.asarray(image, np.float64).sum()) if image is not None else sum(totals.values())
    return {name: (value / whole if whole > 0 else float("nan")) for name, value in totals.items()}


def class_images(aovs: dict, classes=DEFAULT) -> dict:
    """{name: H×W×3 float32 image} of each class from a render's AOVs."""
    return {c.name: np.stack([np.asarray(aovs[f"{c.name}.{ch}"], np.float32) for ch in "RGB"], axis=-1)
            for c in classes}
