"""Renders in chunks of whole seeds: the same image on every executor, one render in the store, a worker's death absorbed."""

import os
import signal
import threading

import numpy as np
import pytest

from compare.engine import chunked
from compare.engine.executor import Executor, worker_name
from compare.engine.reference import from_halves, reference, reference_seeds
from compare.engine.render import SceneSpec, render
from compare.engine.store import Store, render_key
from stats import pixel_welch_test

SPEC = SceneSpec.of("cornell-box", resolution=24)
REF_SPP, CHUNK = 24, 4             # halves of 12 spp: 3 chunks of 4 each, 6 chunks in all


class Bars:
    """A progress factory that records every bar it made and their updates."""

    def __init__(self, on_update=None):
        self.made, self.on_update = [], on_update

    def __call__(self, total):
        self.made.append({"total": total, "done": 0, "closed": False})
        bars = self

        class Bar:
            def update(self, n):
                bars.made[-1]["done"] += n
                if bars.on_update:
                    bars.on_update()

            def close(self):
                bars.made[-1]["closed"] = True
        return Bar()


def one_process(spec, method, spp, seed, chunk_spp):
    """The chunks of a render rendered here, one after another, and combined: what every executor must give."""
    chunks = chunked.plan(spp, seed, chunk_spp)
    image, aovs = chunked.combine(chunks, [render(spec, method, c.spp, c.seed) for c in chunks])
    return image


@pytest.fixture(scope="module")
def expected():
    halves = [one_process(SPEC, "path", REF_SPP // 2, s, CHUNK) for s in reference_seeds(0)]
    return halves, ((halves[0].astype(np.float64) + halves[1]) / 2.0).astype(np.float32)


def test_the_chunks_are_whole_seeds_that_sum_to_the_spp():
    chunks = chunked.plan(1000, 7, 64)
    assert len(chunks) == 16 and sum(c.spp for c in chunks) == 1000 and max(c.spp for c in chunks) <= 64
    assert {c.spp for c in chunks} == {62, 63} and [c.index for c in chunks] == list(range(16))
    assert len({c.seed for c in chunks}) == 16 and chunks == chunked.plan(1000, 7, 64)   # derived, not drawn
    assert not {c.seed for c in chunks} & {c.seed for c in chunked.plan(1000, 8, 64)}
    assert chunked.plan(64, 7, 64) == [] and chunked.plan(65, 7, 64)[0].spp == 33


def test_the_combination_is_the_spp_weighted_mean():
    chunks = [chunked.Chunk(0, 3, 1), chunked.Chunk(1, 1, 2)]
    parts = [chunked.Render(np.full((1, 1, 3), v, np.float32), {"depth": np.full((1, 1), v, np.float32)}, 1.0, s,
                            c.seed, {}) for v, s, c in ((1.0, 3, chunks[0]), (5.0, 1, chunks[1]))]
    image, aovs = chunked.combine(chunks, parts)
    assert image.dtype == np.float32 and np.all(image == 2.0) and np.all(aovs["depth"] == 2.0)


def test_the_mean_is_the_same_whatever_order_the_chunks_arrive_in():
    chunks = chunked.plan(40, 3, 8)
    parts = [render(SPEC, "path", c.spp, c.seed) for c in chunks]
    mean = chunked.Mean(chunks)
    held = []
    for i in (3, 1, 4, 0, 2):
        mean.add(i, parts[i])
        held.append(sorted(mean.waiting))              # only the chunks that overtook another are held
    assert held == [[3], [1, 3], [1, 3, 4], [3, 4], []]
    assert np.array_equal(mean.result()[0], chunked.combine(chunks, parts)[0])
    early = chunked.Mean(chunks)
    early.add(1, parts[1])
    with pytest.raises(ValueError, match="5 of 5 chunks are missing"):
        early.result()


def test_a_sweeps_chunked_reference_equals_compares(tmp_path):
    # the sweep renders on the scene it changed in place, compare through the store: the same chunks, the same rows
    from compare import comparison, sweep
    spec = {"scene": "cornell-box", "params": {"resolution": 8}, "methods": ["local"], "metrics": ["relmse"],
            "spp": 1, "ref_spp": 2 * 1100, "grid": {"wall_albedo": [0.5]}}
    outcome = sweep.run(sweep.spec_from(spec), tmp_path / "sweep", store=tmp_path / "a", plots=False)
    result = comparison.run("cornell-box", methods=["local"], spp=1, ref_spp=2 * 1100, seed=0, metrics=["relmse"],
                            store=Store(tmp_path / "b", progress=Bars()), fit_ambient=False, resolution=8,
                            wall_albedo=0.5)
    assert float(outcome.rows[0]["value"]) == result.rows[0].values["relmse"]
    keys = Store(tmp_path / "a").keys()
    assert render_key(SceneSpec.of("cornell-box", resolution=8, wall_albedo=0.5), "path", 1100,
                      reference_seeds(0)[0], chunked.DEFAULT_CHUNK_SPP) in keys
    assert len(keys) == 2 * (1 + 2) + 1      # each half and its 2 chunks, and local


def test_a_dask_reference_equals_its_chunks_rendered_here_bit_for_bit(dask_client, expected, tmp_path):
    bars = Bars()
    store = Store(tmp_path / "cache", executor=Executor("dask", client=dask_client), chunk_spp=CHUNK, progress=bars)
    ref = reference(store, SPEC, REF_SPP, 0)
    (half_a, half_b), mean = expected
    assert np.array_equal(ref.half_a, half_a) and np.array_equal(ref.half_b, half_b)
    assert np.array_equal(ref.image, mean)
    assert bars.made == [{"total": 6, "done": 6, "closed": True}]          # one bar over both halves' chunks
    workers = {w for key in store.keys() for w in store.get(key).provenance.get("chunks", {}).get("workers", [])}
    pids = set(dask_client.run(os.getpid).values())
    assert workers and {int(w.rsplit(":", 1)[1]) for w in workers} <= pids and worker_name() not in workers
    half = store.render(SPEC, "path", REF_SPP // 2, reference_seeds(0)[0])     # a hit: its provenance
    assert half.provenance["chunks"]["spp"] == [4, 4, 4] and half.provenance["chunks"]["executor"]["kind"] == "dask"
    assert half.provenance["chunks"]["chunk_spp"] == CHUNK and len(half.provenance["chunks"]["workers"]) == 3


def test_a_chunked_render_is_one_store_entry_found_from_any_executor(dask_client, tmp_path):
    root = tmp_path / "cache"
    first = Store(root, executor=Executor("dask", client=dask_client), chunk_spp=CHUNK, progress=Bars())
    made = first.render(SPEC, "path", 10, 3)
    key = render_key(SPEC, "path", 10, 3, CHUNK)
    assert key in first.keys() and key != render_key(SPEC, "path", 10, 3)     # the chunk size is in the key
    again = Store(root, chunk_spp=CHUNK, progress=Bars())                     # in this process this time
    hit = again.render(SPEC, "path", 10, 3)
    assert (again.hits, again.misses) == (1, 0) and np.array_equal(hit.image, made.image)
    other = Store(root, chunk_spp=8, progress=Bars())                         # another chunking: another render
    assert other.lookup(SPEC, chunked.methods_mod.parse("path"), 10, 3, 8)[1] is None


def test_a_process_pool_gives_the_same_image_when_one_of_its_processes_is_killed(tmp_path):
    killed, first_pool = [], set()

    def kill_one():          # after the first chunk is back, while the other process renders
        if not killed:
            first_pool.update(p.pid for p in pool._pool._processes.values())
            victim = next(iter(pool._pool._processes.values()))
            os.kill(victim.pid, signal.SIGKILL)
            killed.append(victim.pid)

    with Executor("process", workers=2) as pool:
        store = Store(tmp_path / "cache", executor=pool, chunk_spp=CHUNK, progress=Bars(on_update=kill_one))
        made = store.render(SPEC, "path", 16, 5)
    assert killed and np.array_equal(made.image, one_process(SPEC, "path", 16, 5, CHUNK))
    workers = made.provenance["chunks"]["workers"]
    assert worker_name() not in workers and len(workers) == 4 and all(workers)
    assert {int(w.rsplit(":", 1)[1]) for w in workers} - first_pool          # a fresh pool rendered what was lost


def test_a_chunked_render_agrees_with_one_render_of_all_its_samples_within_noise(tmp_path):
    # per-pixel Welch t-tests, alpha = 0.01 (Sidak over the channels), 8 seeds each; and the variance must match:
    # 4 chunks that shared their random numbers would have 4x the variance of one 16-spp render
    spec = SceneSpec.of("cornell-box", resolution=16)
    store = Store(tmp_path / "cache", chunk_spp=4, progress=Bars())
    chunked_renders = [store.render(spec, "path", 16, s).image for s in range(8)]
    whole = [render(spec, "path", 16, 100 + s).image for s in range(8)]
    fraction, _ = pixel_welch_test(chunked_renders, whole, alpha=0.01)
    assert fraction >= 0.995
    # per channel the variance ratio is F(7, 7)-distributed, median 1: the median over the channels is robust to
    # the fireflies a mean of variances is dominated by
    var_c, var_w = np.var(chunked_renders, axis=0, ddof=1), np.var(whole, axis=0, ddof=1)
    lit = (var_c > 0) & (var_w > 0)
    assert 0.7 < np.median(var_c[lit] / var_w[lit]) < 1.4


def test_renders_at_or_below_the_chunk_size_are_todays_renders(tmp_path):
    store = Store(tmp_path / "cache", chunk_spp=16)
    made = store.render(SPEC, "path", 16, 2)
    assert np.array_equal(made.image, render(SPEC, "path", 16, 2).image) and "chunks" not in made.provenance
    assert render_key(SPEC, "path", 16, 2, 16) == render_key(SPEC, "path", 16, 2)


def test_a_research_report_records_its_references_chunks_and_workers(tmp_path):
    import json
    from compare.research import build
    store = Store(tmp_path / "cache", chunk_spp=4, progress=Bars())
    build.write(["cornell-box"], tmp_path / "out", methods=["local"], spp=1, ref_spp=16, params={"resolution": 8},
                store=store, metrics=["relmse"], progress=lambda message: None)
    chunks = json.loads((tmp_path / "out" / "provenance.json").read_text())["reference_chunks"]["cornell-box"]
    assert [half["spp"] for half in chunks] == [[4, 4], [4, 4]]
    assert [half["workers"] for half in chunks] == [[worker_name()] * 2] * 2
    assert chunks[0]["executor"] == {"kind": "inprocess"} and chunks[0]["chunk_spp"] == 4


def test_lightgap_render_on_another_executor_is_a_store_hit_with_the_same_pixels(tmp_path, monkeypatch):
    from compare.cli import main
    from compare.engine import executor as executor_mod
    from compare.image.io import read_render_exr
    base = ["render", "cornell-box", "--method", "path", "--res", "16", "--spp", "12", "--chunk-spp", "4",
            "--cache", str(tmp_path / "cache"), "-q"]
    assert main([*base, "-o", str(tmp_path / "here.exr")]) == 0
    keys = Store(tmp_path / "cache").keys()
    assert len(keys) == 1 + 3                                     # the render and its 3 chunks
    monkeypatch.setattr(executor_mod.Executor, "run", lambda *a: pytest.fail("a hit renders nothing"))
    assert main([*base, "--executor", "dask", "--workers", "2", "-o", str(tmp_path / "there.exr")]) == 0
    assert Store(tmp_path / "cache").keys() == keys
    here, there = read_render_exr(tmp_path / "here.exr")[0], read_render_exr(tmp_path / "there.exr")[0]
    assert np.array_equal(here, there) and np.array_equal(here, one_process(SceneSpec.of("cornell-box", resolution=16),
                                                                            "path", 12, 0, 4))


def test_a_worker_killed_mid_chunk_is_replaced_and_the_image_is_the_same(dask_client, tmp_path):
    """Last in the file: the killed worker of the shared cluster is restarted by its nanny."""
    spec = SceneSpec.of("cornell-box", resolution=32, wall_albedo=0.61)    # a scene no worker has loaded
    pids = dask_client.run(os.getpid)
    killed, lock = [], threading.Lock()

    def kill_a_busy_worker():
        with lock:
            if killed:
                return
            busy = [address for address, tasks in dask_client.processing().items() if tasks and address in pids]
            if busy:
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(pids[busy[0]])

    store = Store(tmp_path / "cache", executor=Executor("dask", client=dask_client), chunk_spp=8,
                  progress=Bars(on_update=kill_a_busy_worker))
    made = store.render(spec, "path", 64, 9)
    assert killed, "no worker had a chunk to render when the first chunk came back"
    assert np.array_equal(made.image, one_process(spec, "path", 64, 9, 8))
    assert len(made.provenance["chunks"]["workers"]) == 8
