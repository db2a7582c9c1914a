"""A render of many samples as chunks of whole seeds, rendered wherever there is room, combined as one.

A render of ``spp`` samples above the chunk size ``C`` (:data:`DEFAULT_CHUNK_SPP`, range
1..:data:`~compare.engine.render.MAX_SPP`) is ``n = ceil(spp / C)`` renders of the same scene and method,
the chunks: chunk ``i`` has ``spp // n`` samples, one more for the first ``spp % n`` (so every chunk
holds at most ``C``), and its own seed :func:`chunk_seed` ``(seed, i)``, a hash of the render's seed and
the index. The image is the weighted mean Σ_i (spp_i / spp) x_i, summed in float64 in the order of the
index and rounded to float32 once (the AOVs alike): it depends on the chunks' images only, never on
where or in what order they were rendered, so every executor (:mod:`compare.engine.executor`) gives it
bit for bit. The chunks are independent estimates, so the mean is a render of ``spp`` samples: the
same expectation and the same variance as one render of them (not the same pixels).

What is chunked is decided by (spp, C) alone, so the store keys a chunked render as one render with
``chunk_spp`` in its key (:func:`compare.engine.store.render_key`) and no executor in it: asked again
from any executor or machine sharing the store, it is a hit. Renders at or below ``C`` are rendered
and keyed as they always were. Each chunk is kept in the store too (under its own spp and seed), so
an interrupted render resumes from the chunks it finished. The reference's halves are two such
renders (:func:`compare.engine.reference.reference` asks for both at once): its two halves are the two
halves of the chunk set, all in flight together under one progress bar.

``provenance["chunks"]`` of the combined render records the chunk size, each chunk's spp, seed and
worker (``host:pid``, or ``store`` for a chunk found there) and the executor.
"""

from __future__ import annotations

import dataclasses
import hashlib

import mitsuba as mi
import numpy as np

from local_shading.errors import InputError

from . import methods as methods_mod
from .executor import Executor, worker_name
from .render import MAX_SPP, Render, SceneSpec, check_seed, check_spp, render

__all__ = ["Chunk", "check_chunk_spp", "chunk_seed", "combine", "combined", "DEFAULT_CHUNK_SPP", "MAX_CHUNKS", "Mean",
           "plan",
           "render_all", "render_chunk"]

DEFAULT_CHUNK_SPP = 1024    # above every default render (references' halves <= 512): those stay one render
MAX_CHUNKS = 65536          # chunks of one render: each is a task, a store entry and a result to combine
SEED_RANGE = 2 ** 32        # Mitsuba's seeds are 32-bit


@dataclasses.dataclass(frozen=True)
class Chunk:
    """One chunk of a render: its index, samples per pixel and seed."""
    index: int
    spp: int
    seed: int


def check_chunk_spp(value) -> int:
    """The chunk size: a whole number of samples per pixel, 1..MAX_SPP, refused in one line."""
    text = str(value).strip()
    if isinstance(value, bool) or not (text.isascii() and text.isdigit()) or not 1 <= int(text) <= MAX_SPP:
        raise InputError(f"--chunk-spp must be a whole number of samples per pixel, 1..{MAX_SPP}, got '{value}'")
    return int(text)


def chunk_seed(seed: int, index: int) -> int:
    """The seed of chunk ``index`` of a render with ``seed``: 32 bits of SHA-256 of both, so the chunks of
    one render, and of renders with nearby seeds (the reference's halves), share no random numbers."""
    digest = hashlib.sha256(f"lightgap-chunk:{check_seed(seed)}:{int(index)}".encode()).digest()
    return int.from_bytes(digest[:4], "little") % SEED_RANGE


def plan(spp: int, seed: int, chunk_spp: int = DEFAULT_CHUNK_SPP) -> list[Chunk]:
    """The chunks of a render of ``spp`` at ``seed``; ``[]`` when it is not chunked (``spp <= chunk_spp``)."""
    spp, chunk_spp = check_spp(spp), check_chunk_spp(chunk_spp)
    if spp <= chunk_spp:
        return []
    count = -(-spp // chunk_spp)
    if count > MAX_CHUNKS:
        raise InputError(f"{spp} spp in chunks of {chunk_spp} is {count} chunks, more than {MAX_CHUNKS}; "
                         f"raise --chunk-spp to at least {-(-spp // MAX_CHUNKS)}")
    base, extra = divmod(spp, count)
    return [Chunk(i, base + (i < extra), chunk_seed(seed, i)) for i in range(count)]


class Mean:
    """The weighted mean of a render's chunks, added as they arrive, summed in the order of the index:
    a chunk that arrives early waits (only its image and AOVs) until those before it are in, so at most
    the chunks that overtook others are held, and the sum is the same whatever the order of arrival."""

    def __init__(self, chunks: list[Chunk]):
        self.chunks, self.total = chunks, sum(c.spp for c in chunks)
        self.next, self.waiting, self.image, self.aovs = 0, {}, None, {}

    def add(self, index: int, part: Render) -> None:
        self.waiting[index] = part
        while self.next in self.waiting:
            self._sum(self.chunks[self.next], self.waiting.pop(self.next))
            self.next += 1

    def _sum(self, chunk: Chunk, part: Render) -> None:
        weight = chunk.spp / self.total
        if self.image is None:
            self.image = np.zeros(part.image.shape, dtype=np.float64)
            self.aovs = {name: np.zeros(a.shape, dtype=np.float64) for name, a in part.aovs.items()}
        self.image += weight * part.image.astype(np.float64)
        for name in self.aovs:
            self.aovs[name] += weight * part.aovs[name].astype(np.float64)

    def result(self) -> tuple[np.ndarray, dict]:
        """The image and AOVs, rounded to float32 once; every chunk must be in."""
        if self.next != len(self.chunks):
            raise ValueError(f"{len(self.chunks) - self.next} of {len(self.chunks)} chunks are missing")
        return self.image.astype(np.float32), {name: a.astype(np.float32) for name, a in self.aovs.items()}


def combine(chunks: list[Chunk], renders: list[Render]) -> tuple[np.ndarray, dict]:
    """The weighted mean of the chunks' images and AOVs (float64 in index order, float32 once)."""
    mean = Mean(chunks)
    for chunk, part in zip(chunks, renders):
        mean.add(chunk.index, part)
    return mean.result()


def render_chunk(spec: SceneSpec, method: dict, spp: int, seed: int, variant: str) -> tuple[Render, str]:
    """Render one chunk here (a pool or Dask worker, or this process) in ``variant``; with who ran it."""
    if mi.variant() != variant:
        mi.set_variant(variant)     # lightgap's plugins re-register with the variant (local_shading.plugins)
    return render(spec, methods_mod.parse(method), spp, seed), worker_name()


def _tqdm_bar(total: int):
    from tqdm import tqdm    # on first chunked render only: start-up time of every other command
    return tqdm(total=total, unit="chunk", desc="chunks", leave=False, dynamic_ncols=True)


@dataclasses.dataclass
class _Request:
    """One chunked render being assembled: its key, its chunks, their mean, workers and seconds so far."""
    spec: SceneSpec
    method: object
    spp: int
    seed: int
    key: str | None
    chunks: list
    mean: Mean
    workers: list
    first: Render | None = None
    seconds: float = 0.0

    def add(self, chunk: Chunk, part: Render, worker: str) -> None:
        self.mean.add(chunk.index, part)
        self.workers[chunk.index] = worker
        self.seconds += part.seconds
        if chunk.index == 0:
            self.first = Render(part.image[:0], {}, part.seconds, part.spp, part.seed, part.provenance)


def combined(chunks: list[Chunk], mean: Mean, first: Render, spp: int, seed: int, chunk_spp: int,
             workers: list, seconds: float, executor: dict) -> Render:
    """The render of ``spp`` at ``seed`` made of its chunks (their ``mean``), its provenance ``first``'s (the
    first chunk's) with the chunking, ``workers`` (who rendered each) and ``executor``
    (:meth:`~compare.engine.executor.Executor.describe`); ``seconds`` the chunks' sum."""
    image, aovs = mean.result()
    provenance = {**first.provenance, "spp": spp, "seed": seed,
                  "chunks": {"chunk_spp": chunk_spp, "count": len(chunks), "spp": [c.spp for c in chunks],
                             "seeds": [c.seed for c in chunks], "workers": list(workers), "executor": executor}}
    return Render(image, aovs, float(seconds), spp, seed, provenance)


def render_all(store, requests: list, executor: Executor | None = None, chunk_spp: int = DEFAULT_CHUNK_SPP,
               progress=None) -> list[Render]:
    """Renders ``(spec, method, spp, seed)`` of ``requests``, each above ``chunk_spp``, through ``store``
    (:class:`compare.engine.store.Store`: ``lookup`` and ``keep``): a stored render is returned as it is;
    the chunks missing from the store are rendered on ``executor`` (default: in this process), all
    requests' chunks at once under one progress bar (``progress(total)``: a bar with ``update(n)`` and
    ``close()``; default tqdm), each kept in the store as it arrives, and every render is combined
    and kept once its chunks are in."""
    executor = executor or Executor("inprocess")
    chunk_spp = check_chunk_spp(chunk_spp)
    out, open_requests, missing = [None] * len(requests), {}, []
    for r, (spec, method, spp, seed) in enumerate(requests):
        method, spp, seed = methods_mod.parse(method), check_spp(spp), check_seed(seed)
        key, cached = store.lookup(spec, method, spp, seed, chunk_spp)
        if cached is not None:
            out[r] = cached
            continue
        chunks = plan(spp, seed, chunk_spp)
        if not chunks:
            raise ValueError(f"a render of {spp} spp is not chunked at chunk size {chunk_spp}")
        request = open_requests[r] = _Request(spec, method, spp, seed, key, chunks, Mean(chunks),
                                              [None] * len(chunks))
        for chunk in chunks:
            chunk_key, part = store.lookup(spec, method, chunk.spp, chunk.seed)
            if part is not None:
                request.add(chunk, part, "store")
            else:
                missing.append((r, chunk, chunk_key))
    _render_missing(store, open_requests, missing, executor, progress or _tqdm_bar)
    for r, request in open_requests.items():
        out[r] = combined(request.chunks, request.mean, request.first, request.spp, request.seed, chunk_spp,
                          request.workers, request.seconds, executor.describe())
        store.keep(request.key, out[r])
    return out


def _render_missing(store, open_requests: dict, missing: list, executor: Executor, progress) -> None:
    """Every missing chunk on ``executor``, each kept in the store and placed as it arrives."""
    if not missing:
        return
    variant = mi.variant()
    arguments = [(open_requests[r].spec, open_requests[r].method.as_dict(), chunk.spp, chunk.seed, variant)
                 for r, chunk, _ in missing]
    bar = progress(len(missing))

    def done(i, result):
        part, worker = result
        r, chunk, chunk_key = missing[i]
        store.keep(chunk_key, part)
        open_requests[r].add(chunk, part, worker)
        bar.update(1)

    try:
        executor.run(render_chunk, arguments, done)
    finally:
        bar.close()
