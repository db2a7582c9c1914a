"""The DFAs of a set of expressions as one table of UInt32 words, for look-ups in a kernel.

Per lane and expression the kernel keeps one *state word*: the index of its DFA state's row in
:attr:`Tables.words` (8 entries, one per symbol of :data:`.expressions.SYMBOLS`), with
:data:`ACCEPT_BIT` set when the path read so far, closed by ``L``, is accepted. An event is one
look-up, ``word = words[(word & ROW_MASK) + symbol]``, and the answer "does light arriving here
belong to this expression?" is the bit of the current word (an emitter hit) or of the word one
event ahead (light sampled at the vertex: the look-up of that event's symbol). The start word
is the state after ``E``: the path begins at the eye.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .expressions import DFA, SYMBOL, SYMBOLS

__all__ = ["ACCEPT_BIT", "pack", "ROW_MASK", "Tables", "tells_apart"]

ACCEPT_BIT = 1 << 31
ROW_MASK = ACCEPT_BIT - 1


class Tables(NamedTuple):
    words: np.ndarray           # uint32: row-major, 8 words per state, all DFAs one after another
    starts: tuple               # each expression's state word after E
    split_dg: bool              # some expression tells D from G (else a D stands for both)
    split_rt: bool              # some expression tells R from T (else an R stands for both)


def _word(offset: int, dfa: DFA, state: int) -> int:
    accepted = dfa.table[state][SYMBOL["L"]] in dfa.accepting
    return offset + len(SYMBOLS) * state | (ACCEPT_BIT if accepted else 0)


def tells_apart(dfas: list[DFA], a: str, b: str) -> bool:
    """Whether some DFA, in some state, moves differently on symbols ``a`` and ``b``."""
    return any(row[SYMBOL[a]] != row[SYMBOL[b]] for dfa in dfas for row in dfa.table)


def pack(dfas: list[DFA]) -> Tables:
    """One table for all ``dfas`` (their states numbered from each one's offset)."""
    words, starts, offset = [], [], 0
    for dfa in dfas:
        for row in dfa.table:
            words.extend(_word(offset, dfa, target) for target in row)
        starts.append(_word(offset, dfa, dfa.table[0][SYMBOL["E"]]))
        offset += len(SYMBOLS) * dfa.states
    if offset >= ACCEPT_BIT:
        raise ValueError("light path tables: too many states")
    split_dg = tells_apart(dfas, "DR", "GR") or tells_apart(dfas, "DT", "GT")
    split_rt = any(tells_apart(dfas, k + "R", k + "T") for k in "DGS")
    return Tables(np.array(words, dtype=np.uint32), tuple(starts), split_dg, split_rt)
