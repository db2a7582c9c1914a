# The one source of the lab: tools/make_lab.py writes the student notebook (exercise cells blank)
# and the solutions notebook from it. Cells start with "# %% KIND": md, code, solution NAME, blank
# (the student's version of the solution just before it), check (hidden in Jupyter).

# %% md
# # Lab: local against global illumination
#
# A short lab in the lecture's order. Each exercise has a cell for your answer (marked **your turn**,
# `# your code here`) and a hidden check cell after it: run it, and it draws the exercise's figure when
# your answer is right and stops with an `AssertionError` when it is not (or not written yet).
#
# 1. The Phong terms one at a time: ambient, diffuse, specular.
# 2. The mirror direction R = 2N(N·L) − L, by hand, checked against Mitsuba's own `reflect`.
# 3. The furnace: predict L_e(1 − ρ^k)/(1 − ρ) and verify it with `depth:K`.
# 4. Fit the ambient term to the path tracer, and see what it cannot fake.
# 5. The exponent where Phong and Blinn-Phong match.
#
# Sizes are small so the whole lab runs in a minute; set `LAB_RES` in the environment for larger images.

# %% code
import os

import matplotlib.pyplot as plt
import numpy as np

import local_shading                      # first: it chooses the rendering backend
import drjit as dr
import mitsuba as mi

from compare import metrics
from compare.studies import analysis
from compare.engine.render import render

RES = int(os.environ.get("LAB_RES", "64"))   # image side in pixels
SPP = int(os.environ.get("LAB_SPP", "16"))


def aov(result, name):
    """One colour AOV of a render as an HxWx3 array."""
    return np.stack([result.aovs[f"{name}.{c}"] for c in "RGB"], axis=-1)


def shown(image):
    """Linear radiance as a picture: clipped to [0, 1], gamma 2.2."""
    return np.clip(image, 0.0, 1.0) ** (1 / 2.2)


def not_done(value, exercise):
    assert value is not None, f"exercise {exercise} is not done yet: write your answer in the cell above"

# %% md
# ## 1. The terms one at a time
#
# The local model is a sum: I = I_a k_a + Σ_lights (k_d (N·L) + k_s max(R·E, 0)^n) I_light / d².
# The `local` method can write each term as its own image (an AOV). Render `phong-spheres` with an
# ambient intensity of 0.1 and the AOVs `diffuse`, `specular`, `ambient` (this one is k_a per pixel:
# multiply it by the ambient intensity yourself) and `emission`, then rebuild the picture from its terms.
#
# **Your turn**: set `rebuilt` to the sum of the terms.

# %% code
AMBIENT = 0.1
terms = render("phong-spheres", f"local:aovs=diffuse,specular,ambient,emission,ambient={AMBIENT}",
               spp=4, resolution=(2 * RES, RES // 2))

# %% solution terms
rebuilt = aov(terms, "diffuse") + aov(terms, "specular") + AMBIENT * aov(terms, "ambient") + aov(terms, "emission")

# %% blank
# your code here: the sum of the terms, an HxWx3 array
rebuilt = None

# %% check
not_done(rebuilt, 1)
assert rebuilt.shape == terms.image.shape, "rebuild the whole HxWx3 image"
assert np.allclose(rebuilt, terms.image, atol=1e-5), "the terms do not add up to the picture: which one is missing?"
assert aov(terms, "specular").max() > 0 and aov(terms, "diffuse").max() > 0
fig, axes = plt.subplots(1, 5, figsize=(15, 1.6))
for ax, (name, image) in zip(axes, [("ambient k_a I_a", AMBIENT * aov(terms, "ambient")),
                                    ("diffuse", aov(terms, "diffuse")), ("specular", aov(terms, "specular")),
                                    ("your sum", rebuilt), ("the render", terms.image)]):
    ax.imshow(shown(image)); ax.set_title(name, fontsize=9); ax.axis("off")
plt.show()
print("1: the picture is the sum of its terms")

# %% md
# ## 2. The mirror direction
#
# For a unit normal N and a unit direction towards the light L, the reflected direction is
# R = 2N(N·L) − L: it lies in the plane of N and L, makes the same angle with N, and is a unit vector.
#
# **Your turn**: write `reflect(N, L)` with numpy. The check compares it with Mitsuba's `mi.reflect`,
# the function its own BSDFs use, and draws N, L and your R.

# %% solution reflect
def reflect(N, L):
    N, L = np.asarray(N, dtype=float), np.asarray(L, dtype=float)
    return 2.0 * N * np.dot(N, L) - L

# %% blank
def reflect(N, L):
    # your code here: return R, a numpy array of 3 numbers
    return None

# %% check
not_done(reflect([0.0, 0.0, 1.0], [0.0, 0.6, 0.8]), 2)
rng = np.random.default_rng(1)
for _ in range(20):
    N, L = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
    if np.dot(N, L) <= 0:
        L = -L
    R = np.asarray(reflect(N, L), dtype=float)
    theirs = np.array(mi.reflect(mi.ScalarVector3f(*L), mi.ScalarVector3f(*N)), dtype=float).ravel()
    assert np.allclose(R, theirs, atol=1e-6), f"R = {R}, Mitsuba says {theirs} (N = {N}, L = {L})"
    assert abs(np.linalg.norm(R) - 1) < 1e-6 and abs(np.dot(R, N) - np.dot(L, N)) < 1e-6
N, L = np.array([0.0, 1.0, 0.0]), np.array([0.6, 0.8, 0.0])
R = np.asarray(reflect(N, L), dtype=float)
fig, ax = plt.subplots(figsize=(4, 2.4))
for name, v, colour in (("N", N, "k"), ("L", L, "C1"), ("R", R, "C3"), ("2N(N·L)", 2 * N * N.dot(L), "0.6")):
    ax.annotate("", v[:2], (0, 0), arrowprops=dict(arrowstyle="->", color=colour, lw=2))
    ax.text(*(1.08 * v[:2]), name, color=colour)
ax.plot([L[0], 2 * N[0] * N.dot(L)], [L[1], 2 * N[1] * N.dot(L)], ":", color="0.5")
ax.axhline(0, color="0.3"); ax.set_aspect("equal"); ax.set_xlim(-1, 1); ax.set_ylim(-0.1, 1.8); ax.axis("off")
plt.show()
print("2: R = 2N(N·L) − L agrees with Mitsuba")

# %% md
# ## 3. The furnace
#
# A closed diffuse sphere of albedo ρ whose walls emit L_e: a path of at most k vertices sees
# L_e (1 + ρ + ρ² + … + ρ^(k−1)) = L_e (1 − ρ^k) / (1 − ρ), and L_e / (1 − ρ) in the limit.
#
# **Your turn**: write `furnace(Le, rho, k)`. The check renders the `furnace` scene with `depth:K`
# (Mitsuba's path tracer with `max_depth` K), compares the image's mean and plots both.

# %% solution furnace
def furnace(Le, rho, k):
    return Le * (1.0 - rho ** k) / (1.0 - rho)

# %% blank
def furnace(Le, rho, k):
    # your code here: the radiance seen with paths of at most k vertices
    return None

# %% check
not_done(furnace(1.0, 0.5, 1), 3)
fig, ax = plt.subplots(figsize=(5, 3))
for rho in (0.5, 0.8):
    ks = (1, 2, 4)
    seen = [render("furnace", f"depth:{k}", spp=SPP, resolution=max(16, RES // 2), albedo=rho, radiance=1.0).image.mean()
            for k in ks]
    for k, s in zip(ks, seen):
        predicted = furnace(1.0, rho, k)
        assert abs(s - predicted) < 0.02 * predicted, f"rho={rho}, k={k}: predicted {predicted:.4f}, rendered {s:.4f}"
    kk = np.arange(1, 9)
    ax.plot(kk, [furnace(1.0, rho, k) for k in kk], "-", label=f"your formula, ρ = {rho}")
    ax.plot(ks, seen, "o", label=f"rendered depth:k, ρ = {rho}")
ax.set_xlabel("k (max_depth)"); ax.set_ylabel("mean radiance"); ax.legend(fontsize=8)
plt.show()
print("3: the furnace series holds")

# %% md
# ## 4. What the ambient term can fake
#
# The ambient term I_a k_a was invented to stand in for all the light that bounced at least once.
# Fit it: find the I_a that brings the local image L0 + I_a A closest (least squares) to the path tracer's
# image R, where L0 is `local` with ambient 0 and A its `ambient` AOV.
#
# **Your turn**: compute `I_a` by least squares, I_a = ⟨A, R − L0⟩ / ⟨A, A⟩ (clipped at 0), and the
# image `fitted` = L0 + I_a A.

# %% code
local0 = render("cornell-box", "local:ambient=0,aovs=ambient", spp=4, resolution=RES)
L0, A = local0.image.astype(np.float64), aov(local0, "ambient").astype(np.float64)
R = render("cornell-box", "path", spp=4 * SPP, resolution=RES).image.astype(np.float64)

# %% solution ambient
I_a = max(float(np.sum(A * (R - L0)) / np.sum(A * A)), 0.0)
fitted = L0 + I_a * A

# %% blank
# your code here: the least-squares I_a (a float) and the image fitted = L0 + I_a A
I_a = None
fitted = None

# %% check
not_done(I_a, 4)
ours = analysis.fit_ambient(R.astype(np.float32), L0.astype(np.float32), A.astype(np.float32))
assert abs(I_a - ours["ambient"]) < 1e-4 * max(1.0, ours["ambient"]), f"I_a = {I_a}, least squares gives {ours['ambient']}"
before = metrics.compute(R, L0, ["missing_energy", "relmse"])
after = metrics.compute(R, fitted, ["missing_energy", "relmse"])
assert abs(after["missing_energy"]) < abs(before["missing_energy"]) / 2, (before, after)
assert after["relmse"] < before["relmse"]
# what it cannot fake: one constant cannot follow light that varies across the image (colour bleeding,
# the lit ceiling, soft corners): a large part of the error stays
assert after["relmse"] > 0.5 * before["relmse"], (before, after)
fig, axes = plt.subplots(1, 3, figsize=(9, 3))
for ax, (name, image) in zip(axes, [("local, no ambient", L0), (f"local + fitted I_a = {I_a:.3f}", fitted),
                                    ("path tracing", R)]):
    ax.imshow(shown(image)); ax.set_title(name, fontsize=9); ax.axis("off")
plt.show()
print(f"4: I_a = {I_a:.4f}; missing energy {before['missing_energy']:+.3f} -> {after['missing_energy']:+.3f}, "
      f"relMSE {before['relmse']:.4f} -> {after['relmse']:.4f}")

# %% md
# **Explain** (in a markdown cell of your own): the fit fixes the total energy but leaves most of the
# relMSE. Which parts of the image does one constant get wrong? Look at the ceiling and at the sides of
# the boxes facing the red and green walls.

# %% md
# ## 5. Phong against Blinn-Phong
#
# Phong's lobe uses cos α = R·E, Blinn-Phong's N·H with the half vector H = normalize(L + E). Seen from
# the normal direction, the half vector turns by half the angle, so the same exponent gives a wider
# Blinn lobe. Evaluate both lobes with lightgap's `phong` BSDF (k_d = 0, k_s = 1) along a plane of
# outgoing directions and find the Blinn exponent that matches the shape of a Phong lobe of exponent 20.
#
# **Your turn**: set `best` to the Blinn exponent (from `candidates`) whose lobe, normalized to its peak,
# is closest in least squares to the Phong lobe.

# %% code
def lobe(kind, exponent, theta):
    """The specular lobe f(θ) of lightgap's phong BSDF for light from the normal, normalized to its peak."""
    bsdf = mi.load_dict({"type": "phong", "diffuse_reflectance": {"type": "rgb", "value": 0.0},
                         "specular_reflectance": {"type": "rgb", "value": 1.0}, "exponent": float(exponent),
                         "lobe": kind})
    si = dr.zeros(mi.SurfaceInteraction3f)
    si.wi, si.n = mi.Vector3f(0, 0, 1), mi.Vector3f(0, 0, 1)
    si.sh_frame = mi.Frame3f(si.n)
    wo = mi.Vector3f(np.sin(theta), 0 * theta, np.cos(theta))
    value = np.array(bsdf.eval(mi.BSDFContext(), si, wo))[0] / np.cos(theta)   # eval returns f · cos θ_o
    return value / value[0]


theta = np.linspace(0.0, 1.2, 200)
PHONG_N = 20
candidates = np.arange(20, 161, 2)
phong = lobe("phong", PHONG_N, theta)

# %% solution blinn
errors = [np.sum((lobe("blinn", m, theta) - phong) ** 2) for m in candidates]
best = int(candidates[int(np.argmin(errors))])

# %% blank
# your code here: the Blinn exponent from candidates whose lobe is closest to phong (least squares)
best = None

# %% check
not_done(best, 5)
assert best in candidates
assert 3.5 * PHONG_N <= best <= 4.5 * PHONG_N, f"best = {best}: compare the lobes' widths again"
assert np.sum((lobe("blinn", best, theta) - phong) ** 2) <= np.sum((lobe("blinn", PHONG_N, theta) - phong) ** 2)
fig, ax = plt.subplots(figsize=(5, 3))
ax.plot(np.degrees(theta), phong, lw=2, label=f"Phong, n = {PHONG_N}")
ax.plot(np.degrees(theta), lobe("blinn", PHONG_N, theta), "--", label=f"Blinn, n = {PHONG_N}")
ax.plot(np.degrees(theta), lobe("blinn", best, theta), ":", lw=2, label=f"Blinn, your n = {best}")
ax.set_xlabel("angle of the outgoing direction from N (degrees)"); ax.legend(fontsize=8)
plt.show()
print(f"5: Blinn-Phong with n = {best} matches Phong with n = {PHONG_N} (about 4×: H turns by half the angle)")
