"""A reference doubled until its own noise is at most 1 % of the gap it measures
(compare.engine.reference.converge_reference): the stop rule, the cap, every render kept and
rendered once, deterministic; on synthetic renders whose noise is known (variance ∝ 1/spp)."""

import numpy as np
import pytest

from compare.engine.reference import converge_reference, level_seeds, reference_seeds
from compare.engine.render import Render

TRUTH = np.full((24, 24, 3), 0.5, np.float32)
SIGMA = 0.5          # per-sample standard deviation of a pixel: a render of n spp has σ/√n


class Halves:
    """render_half for a synthetic scene: truth + Gaussian noise of variance σ²/spp, seeded by the seed."""

    def __init__(self):
        self.calls = []

    def __call__(self, method, spp, seed):
        self.calls.append((method, spp, seed))
        noise = np.random.default_rng(seed).normal(0.0, SIGMA / np.sqrt(spp), TRUTH.shape)
        return Render((TRUTH + noise).astype(np.float32), {}, 0.0, spp, seed, {"method": method})


def gap_image(relmse: float) -> np.ndarray:
    """An image whose relMSE against the truth is about ``relmse`` (ε = 0.01: (d²)/(0.25 + 0.01))."""
    return (TRUTH + np.sqrt(relmse * (0.25 + 0.01))).astype(np.float32)


def test_doubles_until_the_noise_is_one_percent_of_the_gap_and_no_further():
    halves = Halves()
    ref, done = converge_reference(halves, 32, 0, "path", [gap_image(0.3)], cap=1 << 16)
    # the expected relMSE of the mean of n samples against the truth is σ²/n / (0.25 + 0.01)
    expected_noise = SIGMA ** 2 / done.spp / 0.26
    assert done.ratio <= 0.01 and not done.capped
    assert done.noise["relmse"] == pytest.approx(expected_noise, rel=0.15)
    # one level fewer would not have reached it: the rule stops at the first power of two that does
    assert 2 * expected_noise / done.gap > 0.01 * 0.8
    assert ref.render.spp == done.spp
    # and the reference's mean really is that close to the truth
    error = float(np.mean((ref.image - TRUTH) ** 2 / (TRUTH ** 2 + 0.01)))
    assert error == pytest.approx(expected_noise, rel=0.25)


def test_every_render_is_kept_each_once_and_the_halves_never_share_a_seed():
    halves = Halves()
    _, done = converge_reference(halves, 32, 0, "path", [gap_image(0.3)], cap=1 << 16)
    assert len(set(halves.calls)) == len(halves.calls)                        # nothing rendered twice
    assert sum(spp for _, spp, _ in halves.calls) == done.spp                  # everything rendered is used
    assert halves.calls[:2] == [("path", 16, s) for s in reference_seeds(0)]   # level 0 is the plain reference
    seeds = [seed for _, _, seed in halves.calls]
    assert len(set(seeds)) == len(seeds)
    assert set(level_seeds(0, 1)).isdisjoint(reference_seeds(0))


def test_the_cap_stops_it_and_says_so():
    halves = Halves()
    _, done = converge_reference(halves, 32, 0, "path", [gap_image(1e-4)], cap=300)
    assert done.capped and done.ratio > 0.01
    assert done.spp == 256 and done.cap == 256               # the cap rounded down to a doubling of 32
    assert "stopped by the cap of 256 spp" in done.text()


def test_the_smallest_gap_decides_and_the_result_is_deterministic():
    a, done_a = converge_reference(Halves(), 32, 0, "path", [gap_image(0.3), gap_image(0.03)], cap=1 << 16)
    b, done_b = converge_reference(Halves(), 32, 0, "path", [gap_image(0.03)], cap=1 << 16)
    assert done_a.gap == pytest.approx(done_b.gap) and done_a.spp == done_b.spp
    assert np.array_equal(a.image, b.image)                                   # bit for bit
    assert done_a.gap < 0.04


def test_an_asker_with_a_larger_gap_reuses_the_first_levels():
    """Two sections ask for one scene's reference: the later, stricter one renders only the levels
    the first did not (through the store they are the same keys: here, the same calls)."""
    first, strict = Halves(), Halves()
    _, loose = converge_reference(first, 32, 0, "path", [gap_image(0.3)], cap=1 << 16)
    _, tight = converge_reference(strict, 32, 0, "path", [gap_image(0.03)], cap=1 << 16)
    assert tight.spp > loose.spp
    assert strict.calls[:len(first.calls)] == first.calls
