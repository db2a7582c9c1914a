"""Captions the numbers prove: a sentence and the predicate over measured values that makes it true.

A :class:`Claim` is built from the values measured on the very render it talks about
(region means, ratios). ``holds`` is the predicate evaluated on them; the page shows
``text`` when it holds and ``otherwise`` when it does not, never a sentence its numbers
contradict, and lists the rule with the numbers beside it.

Examples
--------
>>> c = claim("The ceiling is black under local.", "local ceiling < 2 % of path's",
...           {"local": 0.001, "path": 0.2}, lambda v: v["local"] < 0.02 * v["path"],
...           otherwise="The ceiling is lit under local too.")
>>> c.sentence
'The ceiling is black under local.'
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from ..engine import numbers

__all__ = ["Claim", "claim", "fmt"]


@dataclasses.dataclass
class Claim:
    text: str                      # the sentence when the predicate holds
    rule: str                      # the predicate in words
    values: dict                   # name -> measured float
    predicate: Callable = dataclasses.field(repr=False)
    otherwise: str | None = None   # the sentence when it does not

    @property
    def holds(self) -> bool:
        return bool(self.predicate(self.values))

    @property
    def sentence(self) -> str:
        if self.holds:
            return self.text
        return self.otherwise or f"Not seen at this quality: {self.text[0].lower()}{self.text[1:]}"

    def as_dict(self) -> dict:
        return {"text": self.text, "otherwise": self.otherwise, "rule": self.rule,
                "values": {k: float(v) for k, v in self.values.items()}, "holds": self.holds,
                "sentence": self.sentence}


def claim(text: str, rule: str, values: dict, predicate: Callable, otherwise: str | None = None) -> Claim:
    """A :class:`Claim`; ``values`` are turned into floats so the page and JSON show what was tested."""
    return Claim(text, rule, {k: float(v) for k, v in values.items()}, predicate, otherwise)


fmt = numbers.text       # a number in a claim's sentence: the page-text rule of compare.engine.numbers
