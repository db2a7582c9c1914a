r"""Light path expressions: a small regular language over a path's events, compiled to a DFA.

A light path is written from the light to the eye, as Heckbert does (SIGGRAPH 1990): ``L``
(an emitter), one event per scattering vertex, ``E`` (the eye). A scattering event has a
kind, ``D`` (diffuse), ``G`` (glossy) or ``S`` (specular, a Dirac delta lobe), and a
direction, ``R`` (reflection) or ``T`` (transmission). So the alphabet has eight symbols:
``E``, ``L`` and the six scattering events ``DR DT GR GT SR ST`` (:data:`SYMBOLS`).

Expressions
-----------
========  ===========================================================================
``L E``   the emitter and the eye; ``D G S`` any event of that kind (reflected or
          transmitted); ``R T`` any scattering event in that direction
``.``     any scattering event (not ``L`` or ``E``)
``[..]``  any of the set's letters (``[DG]``); ``[^..]``: any scattering event but those
``<..>``  the events that are all of its letters: ``<DT>`` diffuse transmission, ``<SR>``
          a mirror reflection
``|``     either side; ``*`` ``+`` ``?`` zero or more, one or more, at most one
``( )``   grouping; spaces are ignored
========  ===========================================================================

An expression matches a whole path: ``LD+E`` is light that reached the eye through diffuse
bounces only. A path tracer walks from the eye, so :func:`compile_expression` compiles the
*reversed* expression (Thompson's construction of an NFA, then the subset construction,
then Moore's minimisation): its DFA reads a path's events eye first, ``E`` … ``L``.

Examples
--------
>>> dfa = compile_expression("L[DG]E")
>>> dfa.matches("LDE"), dfa.matches("LGTE"), dfa.matches("LDDE"), dfa.matches("LSE")
(True, True, False, False)

References
----------
P. Heckbert, "Adaptive radiosity textures for bidirectional ray tracing", SIGGRAPH 1990.
K. Thompson, "Regular expression search algorithm", CACM 11(6), 1968.
"""

from __future__ import annotations

import dataclasses
import re

from local_shading.errors import InputError

__all__ = ["Alternation", "Atom", "compile_expression", "Concat", "DFA", "events", "LETTERS",
           "matches_some_path", "MAX_LENGTH", "MAX_STATES", "parse", "Repeat", "reverse", "SCATTERING",
           "SYMBOL", "SYMBOLS"]

SYMBOLS = ("E", "L", "DR", "DT", "GR", "GT", "SR", "ST")
SYMBOL = {name: i for i, name in enumerate(SYMBOLS)}
SCATTERING = frozenset(range(2, 8))
# the events each letter of an expression stands for
LETTERS = {
    "E": frozenset({0}), "L": frozenset({1}),
    "D": frozenset({2, 3}), "G": frozenset({4, 5}), "S": frozenset({6, 7}),
    "R": frozenset({2, 4, 6}), "T": frozenset({3, 5, 7}),
    ".": SCATTERING,
}
# the expression's size is bounded, and so is its DFA's: the subset construction may need up to
# 2^(NFA states) states ("the 20th event before L is D" needs 2^20 reading eye first)
MAX_LENGTH = 200
MAX_STATES = 4096


# -- the syntax tree -----------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Atom:
    symbols: frozenset          # one event from this set


@dataclasses.dataclass(frozen=True)
class Concat:
    parts: tuple


@dataclasses.dataclass(frozen=True)
class Alternation:
    choices: tuple


@dataclasses.dataclass(frozen=True)
class Repeat:
    body: object
    low: int                    # 0 (``*``, ``?``) or 1 (``+``)
    unbounded: bool             # ``*``, ``+``


class _Parser:
    """Recursive descent over the expression without its spaces (positions count the original text)."""

    def __init__(self, text: str):
        self.text = text
        self.chars = [(i, c) for i, c in enumerate(text) if not c.isspace()]
        self.at = 0

    def error(self, message: str, index: int | None = None, hint: str = ""):
        k = self.at if index is None else index
        position = self.chars[k][0] + 1 if k < len(self.chars) else len(self.text) + 1
        raise InputError(f"light path expression '{self.text}': {message} at position {position}{hint}")

    def peek(self) -> str | None:
        return self.chars[self.at][1] if self.at < len(self.chars) else None

    def take(self) -> str:
        c = self.chars[self.at][1]
        self.at += 1
        return c

    def parse(self):
        if not self.chars:
            self.error("the expression is empty")
        tree = self.alternation()
        if self.peek() is not None:
            self.error(f"unexpected '{self.peek()}'" if self.peek() != ")" else "')' without '('")
        return tree

    def alternation(self):
        choices = [self.concat()]
        while self.peek() == "|":
            self.take()
            choices.append(self.concat())
        return choices[0] if len(choices) == 1 else Alternation(tuple(choices))

    def concat(self):
        parts = []
        while self.peek() not in (None, "|", ")"):
            parts.append(self.repeat())
        if not parts:
            self.error("an empty alternative")
        return parts[0] if len(parts) == 1 else Concat(tuple(parts))

    def repeat(self):
        node = self.atom()
        while self.peek() in ("*", "+", "?"):
            op = self.take()
            node = Repeat(node, 1 if op == "+" else 0, op != "?")
        return node

    def atom(self):
        c = self.peek()
        if c in LETTERS:
            self.take()
            return Atom(LETTERS[c])
        if c == "(":
            start = self.at
            self.take()
            inner = self.alternation()
            if self.peek() != ")":
                self.error("'(' is never closed", start)
            self.take()
            return inner
        if c == "[":
            return self.bracket("[", "]")
        if c == "<":
            return self.bracket("<", ">")
        if c in ("*", "+", "?"):
            self.error(f"'{c}' repeats nothing")
        self.error(f"unknown event '{c}'", hint=" (events: E L D G S R T; . [ ] [^ ] < > ( ) | * + ?)")

    def bracket(self, opening: str, closing: str) -> Atom:
        """``[..]`` (the union of its letters, ``[^..]`` the scattering events outside it) or
        ``<..>`` (the intersection of its letters)."""
        start = self.at
        self.take()
        negate = opening == "[" and self.peek() == "^"
        if negate:
            self.take()
        sets = []
        while self.peek() != closing:
            c = self.peek()
            if c is None:
                self.error(f"'{opening}' is never closed", start)
            if c not in LETTERS:
                self.error(f"'{c}' is no event inside {opening}{closing}")
            sets.append(LETTERS[self.take()])
        self.take()
        if not sets:
            self.error(f"an empty {opening}{closing}", start)
        if opening == "<":
            symbols = frozenset.intersection(*sets)
        else:
            symbols = frozenset.union(*sets)
            if negate:
                symbols = SCATTERING - symbols
        if not symbols:
            self.error(f"{opening}{closing} matches no event", start)
        return Atom(symbols)


def parse(text: str):
    """The syntax tree of an expression; :class:`InputError` naming the position if malformed."""
    if not isinstance(text, str):
        raise InputError(f"light path expression must be text, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise InputError(f"light path expression '{text[:40]}...' is longer than {MAX_LENGTH} characters")
    return _Parser(text).parse()


def reverse(node):
    """The expression that matches the reversed strings (eye to light)."""
    if isinstance(node, Concat):
        return Concat(tuple(reverse(p) for p in reversed(node.parts)))
    if isinstance(node, Alternation):
        return Alternation(tuple(reverse(c) for c in node.choices))
    if isinstance(node, Repeat):
        return Repeat(reverse(node.body), node.low, node.unbounded)
    return node


# -- Thompson's NFA ------------------------------------------------------------------

class _NFA:
    """States are numbers; ``moves[s]`` lists (symbol set or None for ε, target)."""

    def __init__(self):
        self.moves: list[list] = []

    def state(self) -> int:
        self.moves.append([])
        return len(self.moves) - 1

    def build(self, node) -> tuple[int, int]:
        """(entry, exit) of the fragment for ``node``."""
        if isinstance(node, Atom):
            a, b = self.state(), self.state()
            self.moves[a].append((node.symbols, b))
            return a, b
        if isinstance(node, Concat):
            first, last = self.build(node.parts[0])
            for part in node.parts[1:]:
                entry, exit_ = self.build(part)
                self.moves[last].append((None, entry))
                last = exit_
            return first, last
        if isinstance(node, Alternation):
            a, b = self.state(), self.state()
            for choice in node.choices:
                entry, exit_ = self.build(choice)
                self.moves[a].append((None, entry))
                self.moves[exit_].append((None, b))
            return a, b
        a, b = self.state(), self.state()                 # Repeat
        entry, exit_ = self.build(node.body)
        self.moves[a].append((None, entry))
        self.moves[exit_].append((None, b))
        if node.low == 0:
            self.moves[a].append((None, b))
        if node.unbounded:
            self.moves[exit_].append((None, entry))
        return a, b

    def closure(self, states) -> frozenset:
        seen, stack = set(states), list(states)
        while stack:
            for label, target in self.moves[stack.pop()]:
                if label is None and target not in seen:
                    seen.add(target)
                    stack.append(target)
        return frozenset(seen)


# -- the DFA -------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class DFA:
    """A complete DFA over :data:`SYMBOLS` that reads a path eye first.

    ``table[s][k]`` is the state after symbol ``k`` in state ``s``; state 0 is the start;
    a dead state (never accepting) is among them when the language needs one."""
    expression: str
    table: tuple                # tuple of tuples of ints, one row per state
    accepting: frozenset

    @property
    def states(self) -> int:
        return len(self.table)

    def run(self, symbols) -> int:
        """The state after ``symbols`` (ints of :data:`SYMBOL`, eye first)."""
        s = 0
        for k in symbols:
            s = self.table[s][k]
        return s

    def matches(self, path: str) -> bool:
        """Whether the expression accepts ``path``, written light to eye (``"LDSTE"``: see :func:`events`)."""
        return self.run(reversed(events(path))) in self.accepting


def events(path: str) -> list[int]:
    """The symbols of a path written light to eye: ``L``, ``E`` and ``D``/``G``/``S`` each optionally
    followed by ``R`` or ``T`` (``R`` when omitted); ``"LDSTE"`` is L, DR, ST, E."""
    tokens = re.findall(r"[DGS][RT]?|[LE]|\S", path.replace(" ", ""))
    out = []
    for token in tokens:
        if token in ("L", "E"):
            out.append(SYMBOL[token])
        elif token[0] in "DGS":
            out.append(SYMBOL[token if len(token) == 2 else token + "R"])
        else:
            raise InputError(f"path '{path}': '{token}' is no event (L, E, D, G, S, each of D/G/S with R or T)")
    return out


def _subsets(nfa: _NFA, start: int, final: int, text: str) -> tuple[list, set]:
    """The subset construction: rows of target indices per symbol, and the accepting indices."""
    first = nfa.closure([start])
    index, order, rows = {first: 0}, [first], []
    while len(rows) < len(order):
        if len(order) > MAX_STATES:
            raise InputError(f"light path expression '{text[:60]}': its automaton needs more than {MAX_STATES} "
                             f"states (read from the eye, it remembers too many events); simplify it")
        current = order[len(rows)]
        row = []
        for k in range(len(SYMBOLS)):
            moved = [t for s in current for label, t in nfa.moves[s] if label is not None and k in label]
            target = nfa.closure(moved)
            if target not in index:
                index[target] = len(order)
                order.append(target)
            row.append(index[target])
        rows.append(row)
    return rows, {i for i, subset in enumerate(order) if final in subset}


def _minimise(rows: list, accepting: set) -> tuple[tuple, frozenset]:
    """Moore's partition refinement; the block of state 0 becomes state 0."""
    block = [1 if i in accepting else 0 for i in range(len(rows))]
    while True:
        signature = [(block[i], *(block[t] for t in row)) for i, row in enumerate(rows)]
        numbering: dict = {}
        for i in range(len(rows)):        # numbered in order of first appearance: state 0 -> 0
            numbering.setdefault(signature[i], len(numbering))
        refined = [numbering[signature[i]] for i in range(len(rows))]
        if len(numbering) == len(set(block)):
            block = refined
            break
        block = refined
    count = max(block) + 1
    table = [None] * count
    for i, row in enumerate(rows):
        table[block[i]] = tuple(block[t] for t in row)
    return tuple(table), frozenset(block[i] for i in accepting)


def compile_expression(text: str) -> DFA:
    """The minimal DFA of the reversed expression (it reads paths eye first); InputError if malformed,
    or if it matches no light path (a string ``L`` … ``E``)."""
    nfa = _NFA()
    start, final = nfa.build(reverse(parse(text)))
    rows, accepting = _subsets(nfa, start, final, text)
    table, accepting = _minimise(rows, accepting)
    dfa = DFA(text, table, accepting)
    if not matches_some_path(dfa):
        raise InputError(f"light path expression '{text}' matches no light path (they read L ... E, "
                         f"e.g. 'L[DG]E')")
    return dfa


def matches_some_path(dfa: DFA) -> bool:
    """Whether some path E X* L (eye first, X scattering) reaches an accepting state."""
    frontier = {dfa.table[0][SYMBOL["E"]]}
    seen = set(frontier)
    while frontier:
        if any(dfa.table[s][SYMBOL["L"]] in dfa.accepting for s in frontier):
            return True
        frontier = {dfa.table[s][k] for s in frontier for k in SCATTERING} - seen
        seen |= frontier
    return False
