"""Section 10. Forward, backward, bidirectional: the three directions of ray tracing, at equal time.

The lecture's trio on three scenes built so that each direction wins once: an open room
(backward tracing, ``path``), a caustic from a point light through glass (forward tracing,
``ptracer``, or both), light through a gap from a lamp next door (bidirectional, ``bdpt``), and
Veach's door scene, ``door-ajar``: light through a door left ajar onto glossy surfaces the camera
sees (bidirectional). Beside them: a ray diagram of each direction and bdpt's strategy pyramid
(the (s, t) images, weighted and unweighted, with the power heuristic's weight).
Every method renders each scene in the same sampling time: its samples per pixel come from its
own cost per sample, measured in CPU seconds with the fixed cost of a render apart
(:mod:`.equal_time`), so the images are compared at the cost of their samples; the fixed cost is
stated beside them. The sentences are computed from the relMSE of those very images against a
reference by a method that converges on the scene (``bdpt`` for the caustic, which ``path``
cannot render from a point light and ``ptracer`` cannot see through the ball): when the
scene's expected winner loses, the page says so with the numbers.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from .. import metrics
from ..metrics import RELMSE_EPSILON
from ..engine.render import load_scene
from ..image import display
from ..image.plots import pyplot
from . import equal_time, figures, transport_claims, transport_figures
from .claims import claim, fmt
from .common import ball, command, erode, lum, plane
from .context import exposure_for, exposure_within
from .formulas import svg
from .model import Figure, Panel, Section
from .naive_tracer import lens_hits

__all__ = ["BALL", "Budget", "BUDGETS", "build", "Case", "CASES", "CAUSTIC_CENTRE", "CAUSTIC_RADIUS",
           "EQUAL_TIME_FACTOR", "LADDER_STEP", "MAX_DEPTH", "MAX_EQUAL_SPP", "method_text", "METHODS", "NAIVE_LENS",
           "NAIVE_SCENE", "SHORT", "WARMUP_SEED"]

MAX_DEPTH = 5              # one path length for all three and their references (bdpt's cost grows as depth²)
METHODS = {"ptracer": "forward: light tracing (ptracer)", "path": "backward: path tracing (path)",
           "bdpt": "bidirectional: bdpt"}
SHORT = transport_claims.SHORT
WARMUP_SEED = 7_777        # a render at the same spp before each timed one: the timed one runs a compiled kernel
MAX_EQUAL_SPP = 1 << 14
LADDER_STEP = 4
EQUAL_TIME_FACTOR = 1.2    # the equal-time claim: each image's sampling time b·N within this factor of the budget
CAUSTIC_CENTRE = (0.36, 0.0, 0.0)     # glass-caustic: the spot's centre on the floor (measured on bdpt's image)
CAUSTIC_RADIUS = 0.12
BALL = ((0.0, 0.5, 0.0), 0.5)          # glass-caustic's ball: centre, radius
DIM_ROOM_CLIPPED = 0.05   # light-gap, door-ajar: at the bright end's exposure the room is black (−3 EV)


@dataclasses.dataclass(frozen=True)
class Case:
    scene: str
    what: str              # the kind of light transport, for the sentences
    reference: str         # a method that converges on the scene
    winner: tuple          # the methods expected to win at equal time (any of them)
    params: tuple = ()     # (name, value) scene parameters
    clipped: float = 0.0   # a dim room: the share of pixels its figure gives up to white so the room shows


CASES = (Case("cornell-box", "an open room lit by a ceiling lamp", "path", ("path",)),
         Case("glass-caustic", "a caustic: a point light focused by a glass ball", "bdpt", ("ptracer", "bdpt")),
         # the lamp faces the wall next door: only light that bounced there comes through the slit (Veach's
         # door ajar), which a path tracer's light samples from the room never reach
         Case("light-gap", "light through a gap from a lamp facing a wall next door", "bdpt", ("bdpt",),
              (("lamp_facing", "wall"),), clipped=DIM_ROOM_CLIPPED),
         # Veach's door scene: path tracing rarely finds the gap, light tracing is noisy on the glossy floor
         # and balls the camera sees; bdpt joins an eye path off the gloss to a light path through the gap
         Case("door-ajar", "light through a door left ajar onto glossy surfaces", "bdpt", ("bdpt",),
              clipped=DIM_ROOM_CLIPPED))


@dataclasses.dataclass(frozen=True)
class Budget:
    seconds: float         # render time of each equal-time image
    ladder: tuple          # spp of the convergence curve the dry pass plans (the real one adapts to the budget)
    ref_spp: dict          # reference method -> spp (fixed, not timed: the store finds it again)
    naive_paths: int       # light paths of the naive light tracer's count


# images at the quality's long side; references start at ref_spp and are doubled to 1 % of the gap
BUDGETS = {"draft": Budget(0.2, (1, 4), {"path": 256, "bdpt": 64}, 1 << 16),
           "standard": Budget(0.6, (1, 4, 16), {"path": 256, "bdpt": 64}, 1 << 18),
           "final": Budget(4.0, (1, 4, 16, 64), {"path": 1024, "bdpt": 256}, 1 << 20)}
NAIVE_SCENE, NAIVE_LENS = "cornell-box", 0.01     # a lens of radius 0.01 in a room 2 wide: 1 cm in 2 m
PYRAMID_SCENE, PYRAMID_DEPTH = "cornell-box", 4    # strategies=true needs a finite max_depth (unrolled kernel)
PYRAMID_SPP = {"draft": 16, "standard": 64, "final": 256}
RELMSE_NOTE = ("The relMSE under each image is the one number the sentences below compare: its error scaled to "
               "exactly T by relMSE · t = const (its samples took b·N, which misses T because N is a whole "
               "number), ± its standard error (the render's, from its pixels or from a second render at the same "
               "spp, whichever is larger, and the timing's, from the jackknife of b); two methods whose difference "
               f"is within {equal_time.TIE_Z:g} standard errors of it tie.")


def method_text(method: str) -> str:
    """``method`` at the section's path length (what is rendered and cached)."""
    return f"{method}:max_depth={MAX_DEPTH}"


def build(ctx) -> Section:
    budget = BUDGETS[ctx.quality.name] if ctx.quality.name in BUDGETS else BUDGETS["standard"]
    s = Section("transport", 10, "Forward, backward, bidirectional: the three directions of ray tracing", [
        "Read this first: backward tracing (from the eye) cannot find a caustic cast by a point light, forward "
        "tracing (from the lamp) cannot see a mirror or glass, and bidirectional tracing joins both ends, which "
        "pays where light squeezes through a gap. The rest of the section measures each of these; its accounting "
        "of costs and standard errors is there to check the sentences and can be skipped on a first reading.",
        "Light can be traced forward, from the lights (light tracing), backward, from the eye (path tracing), or "
        "from both ends, joined in the middle (bidirectional path tracing). Each finds some light easily and some "
        "light hardly at all: backward tracing cannot end a path on a point light seen through glass, forward "
        "tracing cannot join a light path to the eye through glass or a mirror (the camera sees a black ball), "
        "and joining both ends should find light that squeezes through a gap.",
        f"Each method renders each scene in the same sampling time ({budget.seconds:g} CPU s of samples per image at "
        "this quality): its samples per pixel are T / b, b its own cost per sample (CPU seconds, the median slope "
        "between its renders of 1, 4, 16 … spp on this machine in this run). The fixed cost a of a render (tracing "
        "its kernel, paid once however many samples follow) is measured apart and stated beside each image. "
        "Where one sample costs more than T, the error at T is scaled by relMSE · t = const, the law of an "
        "unbiased Monte Carlo estimator. The error is the relMSE "
        f"(ε = 0.01) against a long reference by a method that converges on the scene; all paths have at most "
        f"{MAX_DEPTH - 1} bounces (max_depth {MAX_DEPTH}), references included (the strategy pyramid alone uses "
        f"max_depth {PYRAMID_DEPTH}: its per-strategy images need a kernel unrolled to a fixed depth).",
        "Why forward tracing is fast here, though slow in the lecture: the lecture's light tracer waits for a ray "
        "from the light to hit the eye, and through a pinhole camera no ray ever does (the eye is a point: "
        "probability zero). Mitsuba's ptracer instead joins every vertex of a light path to the camera with a "
        "shadow ray and splats it onto the pixel it lands on: next event estimation toward the eye, the "
        "camera's counterpart of a path tracer's light sample (the t = 1 strategy of bidirectional path tracing)."])
    s.formulas = [("equal time: samples from the measured cost", svg(
        r"t(N) = a + b\,N \quad\Rightarrow\quad N_{\mathrm{equal}} = T/b, \quad "
        r"\mathrm{relMSE}(T) = \mathrm{relMSE}(bN)\,\frac{bN}{T}")),
        ("relMSE", svg(r"\mathrm{relMSE} = \mathrm{mean}\,\frac{(I - R)^2}{R^2 + 0.01}"))]
    s.formulas.append(("the power heuristic: the weight of strategy (s, t) of a path of k + 1 vertices", svg(
        r"w_{s,t} = \frac{p_s^2}{\sum_{s'=0}^{k+1} p_{s'}^2}")))
    s.values = {"budget_seconds": budget.seconds, "max_depth": MAX_DEPTH, "scenes": {}}
    _diagrams(ctx, s)
    _pyramid(ctx, s, budget)
    for case in CASES:
        _scene(ctx, s, case, budget)
    _summary(s)
    ctx.measured(lambda: _naive(ctx, s, budget))       # no render the store plans: it counts light paths
    methods = ",".join(method_text(m) for m in METHODS)
    s.commands = [command(f"converge {c.scene} --methods {methods} --reference {method_text(c.reference)} "
                          + "".join(f"--set {k}={v} " for k, v in c.params) + "--metric relmse --spps 1,4,16,64")
                  for c in CASES] + [command("figure transport --out slides/")]
    return s


def _scene(ctx, s, case: Case, budget: Budget) -> None:
    spec = ctx.spec(case.scene, **dict(case.params))
    stem = case.scene
    # the convergence ladder, which is also each method's time model: spp ×4 until a render takes a third of
    # the budget; each timed render runs after a warm-up at its spp (ptracer compiles a kernel per spp)
    ladder = {method: _ladder(ctx, spec, method, budget) for method in METHODS}
    timed = {method: _equal_time(ctx, spec, method, ladder[method], budget) for method in METHODS}
    equal = {method: r for method, (r, _, _) in timed.items()}
    models = {method: model for method, (_, model, _) in timed.items()}      # (a, b) from all of its renders
    cost_se = {method: se for method, (_, _, se) in timed.items()}           # the jackknife's σ_b
    sampled = {m: models[m][1] * r.spp for m, r in equal.items()}        # sampling seconds b·N
    reference, noise = ctx.reference(spec, method_text(case.reference), budget.ref_spp[case.reference],
                                     gap_images=[r.image for r in equal.values()])
    error = lambda image: max(ctx.metric("relmse", reference.image, image), 1e-12)
    for rows in ladder.values():
        for row in rows:
            row["relmse"] = error(row.pop("render").image)
    measured_error = {m: error(r.image) for m, r in equal.items()}
    scale = {m: sampled[m] / budget.seconds for m in METHODS}
    again = {m: ctx.render(spec, method_text(m), r.spp, WARMUP_SEED) for m, r in equal.items()}   # the warm-up
    equal_error, equal_se, pair_se = _errors(ctx, reference, equal, again, scale, models, cost_se)
    top = min(len(rows) for rows in ladder.values())     # the ladders share their first rungs: equal spp there
    equal_spp_error = {m: ladder[m][top - 1]["relmse"] for m in METHODS}
    top = ladder["path"][top - 1]["spp"]

    figure, panels = _equal_time_figure(ctx, s, case, budget, reference, noise, equal, equal_error, equal_se,
                                        sampled, models)
    _converge_figure(ctx, s, case, ladder, equal, measured_error, noise, models, budget)
    s.values["scenes"][case.scene] = {
        "reference": {"method": case.reference, "spp": reference.spp, "seconds": reference.seconds,
                      "relmse_noise": noise["relmse"], "image": panels[0].src},
        "time_model": {m: {"fixed_s": a, "per_spp_s": b, "per_spp_se": cost_se[m]} for m, (a, b) in models.items()},
        "ladder": {m: [{**{k: row[k] for k in ("spp", "seconds", "relmse")}, "sampling_s": models[m][1] * row["spp"]}
                       for row in rows] for m, rows in ladder.items()},
        "equal_time": {m: {"spp": r.spp, "seconds": r.seconds, "cpu_seconds": equal_time.cpu_seconds(r),
                           "sampling_s": sampled[m], "relmse": measured_error[m], "relmse_at_budget": equal_error[m],
                           "relmse_at_budget_se": equal_se[m], "image": panels[1 + i].src}
                       for i, (m, r) in enumerate(equal.items())},
        "difference_se": {f"{a}−{b}": v for (a, b), v in pair_se.items()},
        "equal_spp": {"spp": top, "relmse": equal_spp_error}}
    spp_best = min(equal_spp_error, key=equal_spp_error.get)
    spot = _caustic_spot(ctx, spec, reference, equal, again) if case.scene == "glass-caustic" else None
    s.claims.append(transport_claims.winner_claim(case.scene, case.what, case.winner, equal_error, equal_se, pair_se,
                                                  spp_best, top, {m: r.spp for m, r in equal.items()},
                                                  aside=_finders(spot[1]) if spot and spot[0].any() else ""))
    s.claims.append(transport_figures.equal_time_claim(case.scene, sampled, models, budget.seconds,
                                                      EQUAL_TIME_FACTOR))
    if spot is not None:
        _caustic_claim(ctx, s, spec, reference, equal, spot, scale, figure)
    if case.scene == "door-ajar":
        _door_claim(ctx, s, case, reference, equal, equal_error, figure)
    s.numbers += [(f"{case.scene}: {m}, equal time",
                   f"relMSE {transport_claims.relmse_text(equal_error[m], equal_se[m])}",
                   f"{equal[m].spp} spp: {fmt(1e3 * models[m][1])} ms per sample × {equal[m].spp} = "
                   f"{sampled[m]:.2f} s of samples, + {fmt(models[m][0])} s fixed per render (CPU time); relMSE "
                   f"scaled to {budget.seconds:g} s from {fmt(measured_error[m])} at {sampled[m]:.2f} s")
                  for m in METHODS]


def _errors(ctx, reference, equal, again, scale, models, cost_se) -> tuple:
    """Each image's relMSE at the budget, its standard error, and each pair's difference's
    (:func:`.equal_time.errors_at_budget`; ``again``: the warm-up renders, at the same spp and another seed);
    the timing's relative error is σ_b / b."""
    timing = {m: cost_se[m] / models[m][1] if models[m][1] > 0 else 0.0 for m in equal}
    return ctx.measured(
        lambda: equal_time.errors_at_budget(reference.image, {m: r.image for m, r in equal.items()},
                                            {m: r.image for m, r in again.items()}, scale, timing),
        dry=({m: 1e-12 for m in equal}, {m: 0.0 for m in equal},
             {(a, b): 0.0 for a, b in itertools.combinations(sorted(equal), 2)}))


def _converge_figure(ctx, s, case: Case, ladder, equal, measured_error, noise, models, budget: Budget) -> None:
    """The scene's convergence plot (error against spp and against sampling time) and its figure."""
    png = ctx.path(f"{case.scene}-converge.png")
    ctx.measured(lambda: _converge_plot(png, case.scene, ladder, equal, measured_error, noise["relmse"], models,
                                        budget.seconds))
    s.figures.append(figures.plot_figure(
        ctx, f"{case.scene}-converge", f"{case.scene}: error against spp and against sampling time", png,
        caption="relMSE against the reference, log-log; the ringed points are the equal-time "
                "images above, each at its own sampling time b·N and its relMSE there (moved along relMSE ∝ 1/t "
                "to the grey line, the budget T, they give the relMSE under each image); the dotted line is the "
                "reference's own noise. Time is each method's sampling time b·N from its measured cost per "
                "sample (fixed cost apart)."))


def _equal_time_figure(ctx, s, case: Case, budget: Budget, reference, noise, equal, value, se, sampled,
                       models) -> tuple:
    """The images at equal sampling time beside the reference, each with its relMSE at the budget ± its
    standard error; returns (the figure, its panels, the reference's first)."""
    stem = case.scene
    ev = exposure_within(reference.image, case.clipped) if case.clipped else exposure_for(reference.image, 99.0)
    panels = [Panel(ctx.image(f"{stem}-reference", reference.image, ev),
                    f"reference: {case.reference}", f"{reference.spp} spp · {reference.seconds:.2f} s")]
    for method, r in equal.items():
        panels.append(Panel(ctx.image(f"{stem}-{method}", r.image, ev), METHODS[method],
                            f"{r.spp} spp · {sampled[method]:.2f} s of samples + {models[method][0]:.2f} s fixed · "
                            f"relMSE {transport_claims.relmse_text(value[method], se[method])}"))
    figure = Figure(f"{stem}-equal-time", f"{case.scene}, {case.what}: the three at equal time "
                    f"({budget.seconds:g} s of samples each)", panels, exposure=ev,
                    caption=f"Reference: {case.reference} at {reference.spp} spp, its own relMSE "
                            f"{fmt(noise['relmse'])} (from its two halves; differences below it are not "
                            f"differences). Each method's spp is T / b from its measured CPU time per sample b; "
                            "its fixed cost per render is stated apart. " + RELMSE_NOTE)
    if case.clipped:
        s.claims.append(transport_claims.dim_room_claim(case.scene, ev, ctx.measured(
            lambda: float((metrics.luminance(reference.image) * 2.0 ** ev > 1.0).mean()), dry=0.0), case.clipped))
        figure.caption += " " + s.claims[-1].sentence
    s.figures.append(figure)
    return figure, panels


def _caustic_spot(ctx, spec, reference, equal, again) -> tuple:
    """glass-caustic: the spot the ball focuses onto the floor (a pixel mask) and each equal-time image's mean
    there over the reference's, with its standard error (from ``again``, the warm-up renders)."""
    p, n = ctx.positions(spec)
    with np.errstate(invalid="ignore"):
        floor = plane(p, n, 1, 0.0, 1.0)
        spot = floor & (np.hypot(p[:, :, 0] - CAUSTIC_CENTRE[0], p[:, :, 2] - CAUSTIC_CENTRE[2]) < CAUSTIC_RADIUS)
    images = lambda renders: {m: r.image for m, r in renders.items()}
    ratio = ctx.measured(lambda: transport_claims.spot_means(reference.image, images(equal), images(again), spot)
                         if spot.any() else {},
                         dry={m: (0.0, 0.0) for m in equal})
    return spot, ratio


def _caustic_claim(ctx, s, spec, reference, equal, spot_and_means, scale, figure) -> None:
    """glass-caustic: the spot's light in each method's equal-time image (who finds the caustic), its relMSE
    at T (who wins where the caustic is), and why the two disagree."""
    spot, ratio = spot_and_means
    p, _ = ctx.positions(spec)
    pixels = int(np.count_nonzero(spot))
    light = {"reference": lum(reference.image, spot), **{m: lum(r.image, spot) for m, r in equal.items()}}
    error = {m: ctx.metric("relmse", reference.image, r.image, mask=spot) * scale[m] if pixels else float("nan")
             for m, r in equal.items()}
    share = pixels / spot.size
    s.values["scenes"]["glass-caustic"]["caustic_spot"] = {
        "pixels": pixels, "share": share, "luminance": light, "relmse": error,
        "mean_over_reference": {m: {"value": r, "se": e} for m, (r, e) in ratio.items()}}
    _caustic_light_claims(s, light, pixels)
    _ball_claim(s, reference, equal, p)
    if not pixels:
        return
    order = sorted(error, key=error.get)
    ranked = ", ".join(f"{m} {fmt(error[m])}" for m in order)
    best = order[0]
    # no standard error is measured for the spot's relMSE: a runner-up within 10 % is called a near tie
    near = f" (a near tie with {order[1]}: within 10 %, and the spot is small)" \
        if error[order[1]] < 1.1 * error[best] else ""
    s.claims.append(claim(
        f"In the caustic spot ({pixels} pixels, {100 * share:.1f} % of the image) {SHORT[best]} has the lowest relMSE "
        f"at equal time{near}: relMSE there (at T) {ranked}. A whole-image mean weighs the spot by its "
        f"{100 * share:.1f} %: path's "
        f"missing caustic adds only about {fmt(error['path'] * share)} to its whole-image relMSE.",
        "lowest relMSE over the caustic spot at equal time is ptracer or bdpt",
        {f"{m} relMSE": e for m, e in error.items()}, lambda v: min(v, key=v.get).split()[0] in ("ptracer", "bdpt"),
        otherwise=f"In the caustic spot {SHORT[best]} has the lowest relMSE at equal time ({ranked}), though it "
                  f"{'misses the caustic' if best == 'path' else 'is noisy there'}."))
    s.claims.append(transport_claims.caustic_light_claim(ratio, error))
    figure.caption += " " + s.claims[-1].sentence


def _finders(ratio: dict) -> str:
    """glass-caustic's equal-time sentence, when it falls back to whole-image relMSE: who finds the caustic."""
    found = ", ".join(f"{SHORT[m]} {fmt(r)}" for m, (r, _) in sorted(ratio.items(), key=lambda kv: -kv[1][0]))
    return f"Who finds the caustic is another question: in its spot, of the reference's light, {found} (below)."


def _caustic_light_claims(s, light: dict, pixels: int) -> None:
    """glass-caustic: forward tracing reaches the caustic spot, backward tracing does not."""
    values = {**light, "spot pixels": pixels}
    s.claims.append(claim(
        "Forward tracing reaches the caustic; backward tracing never finds it: in the spot the ball focuses onto "
        "the floor, ptracer is within 25 % of the reference and path has less than 10 % of its light.",
        "caustic spot luminance: |ptracer − reference| < 25 % and path < 10 % of the reference", values,
        lambda v: v["spot pixels"] > 0 and abs(v["ptracer"] - v["reference"]) < 0.25 * v["reference"]
        and v["path"] < 0.1 * v["reference"],
        otherwise=(f"The caustic spot does not separate the methods at this quality (spot luminance: reference "
                   f"{fmt(light['reference'])}, ptracer {fmt(light['ptracer'])}, path {fmt(light['path'])}, "
                   f"{pixels} pixels).")))


def _ball_claim(s, reference, equal, p) -> None:
    """glass-caustic: ptracer's glass ball is black (it cannot join a light path to the eye through glass)."""
    glass = erode(ball(p, BALL[0], BALL[1]), 1)      # off its silhouette, where pixels also see the floor
    seen = {"reference": lum(reference.image, glass), "ptracer": lum(equal["ptracer"].image, glass),
            "ball pixels": int(np.count_nonzero(glass))}
    s.values["scenes"]["glass-caustic"]["ball"] = seen
    s.claims.append(claim(
        "Forward tracing cannot see the glass ball: a light path cannot be joined to the eye through a "
        "specular bounce, so ptracer's ball is black, a bias no number of samples removes.",
        "ball pixels: ptracer < 2 % of the reference", seen,
        lambda v: v["ball pixels"] > 0 and v["ptracer"] < 0.02 * v["reference"],
        otherwise=f"ptracer's glass ball is not black at this quality (ball luminance {fmt(seen['ptracer'])} against "
                  f"the reference's {fmt(seen['reference'])}, {seen['ball pixels']} pixels)."))


def _door_claim(ctx, s, case: Case, reference, equal, value, figure) -> None:
    """door-ajar: what its large relMSE values mean (fireflies in a dim room), said at its figure."""
    maps = ctx.measured(lambda: {m: equal_time.relmse_map(reference.image, r.image) for m, r in equal.items()},
                        dry={m: np.zeros((1, 1)) for m in equal})
    dark = ctx.measured(lambda: float((metrics.luminance(reference.image) < math.sqrt(RELMSE_EPSILON)).mean()),
                        dry=0.0)
    s.claims.append(transport_claims.door_claim(case.scene, maps, value, dark))
    s.values["scenes"][case.scene]["fireflies"] = dict(s.claims[-1].values)
    figure.caption += " " + s.claims[-1].sentence


def _diagrams(ctx, s) -> None:
    """The three directions drawn: eye subpath, light subpath, and the connection that joins them."""
    png = ctx.path("directions.png")
    ctx.measured(lambda: transport_figures.directions(png))
    s.figures.append(figures.plot_figure(
        ctx, "directions", "The three directions as ray diagrams", png,
        caption="Backward: the eye subpath x₁, x₂ … bounces off surfaces and each vertex is "
                "joined to the lamp by a light sample. Forward: the light subpath y₁, y₂ … and "
                "each vertex joined to the eye. Bidirectional: an eye subpath of t vertices and "
                "a light subpath of s vertices joined by one connection (a shadow ray); every "
                "(s, t) with the same path length k = s + t − 1 is another way to sample the "
                "same path."))


def _pyramid(ctx, s, budget: Budget) -> None:
    """bdpt's strategy pyramid on one scene: each (s, t) image unweighted (what that strategy alone estimates)
    and weighted by w_{s,t} (what it adds); the weighted ones of each length sum to the image of that length."""
    spp = PYRAMID_SPP.get(ctx.quality.name, PYRAMID_SPP["standard"])
    spec = ctx.spec(PYRAMID_SCENE)
    r = ctx.render(spec, f"bdpt:max_depth={PYRAMID_DEPTH},strategies=true", spp)
    ctx.measured(lambda: _pyramid_figures(ctx, s, r, spp))


def _pyramid_figures(ctx, s, r, spp: int) -> None:
    """The pyramid's two figures from bdpt's (s, t) AOVs, and the claim that the weighted ones sum to the image."""
    ev = exposure_for(r.image, 99.0)
    shown = display.Display(display.current().exposure + ev, display.current().tonemap)
    pairs = [(a, k + 1 - a) for k in range(1, PYRAMID_DEPTH + 1) for a in range(k + 1) if (a, k + 1 - a) != (0, 1)]
    sums = {}
    for kind in ("unweighted", "weighted"):
        images = {st: np.stack([r.aovs[f"s{st[0]}t{st[1]}.{kind}.{c}"] for c in "RGB"], axis=2) for st in pairs}
        png = ctx.path(f"pyramid-{kind}.png")
        transport_figures.pyramid(png, {st: display.encode(x, shown) for st, x in images.items()}, PYRAMID_DEPTH,
                                  f"{PYRAMID_SCENE}, bdpt max_depth {PYRAMID_DEPTH}, {spp} spp: {kind} (s, t) images")
        s.figures.append(figures.plot_figure(ctx, f"pyramid-{kind}", f"The strategy pyramid, {kind}", png, caption=(
                                    "Each strategy alone (C*_{s,t}, unweighted): s light vertices joined to t eye "
                                    "vertices; each row one path length k, each a full estimate of the light of "
                                    "that length, noisy where its sampling is poor." if kind == "unweighted" else
                                    "The same strategies weighted by w_{s,t} = p_s² / Σ p_{s'}² (the power "
                                    "heuristic): each keeps the paths it samples well; a row's weighted images "
                                    "sum to that length's light. The s = 0 column (an eye path that hits the lamp "
                                    "by chance) is nearly black: the lamp is small, so that strategy's density p_0 "
                                    "is the lowest of its row.")))
        sums[kind] = sum(float(metrics.luminance(x).mean()) for x in images.values())
    total = float(metrics.luminance(r.image).mean())
    s.values["pyramid"] = {"scene": PYRAMID_SCENE, "max_depth": PYRAMID_DEPTH, "spp": spp,
                           "weighted_sum": sums["weighted"], "image": total}
    s.claims.append(claim(
        "The weighted strategies add up to the image: the MIS weights of each path's strategies sum to one, so "
        "the weighted (s, t) images sum to bdpt's render.",
        "|Σ weighted (s, t) luminance − image luminance| < 0.1 % of the image", {"Σ weighted": sums["weighted"],
                                                                                 "image": total},
        lambda v: abs(v["Σ weighted"] - v["image"]) < 1e-3 * abs(v["image"]),
        otherwise=f"The weighted strategies do not add up to the image ({fmt(sums['weighted'])} against "
                  f"{fmt(total)}): a weight or a strategy is missing."))


def _naive(ctx, s, budget: Budget) -> None:
    """The lecture's naive light tracer, counted on the open room: light paths that pass through the lens."""
    scene = load_scene(ctx.spec(NAIVE_SCENE))
    pinhole = lens_hits(scene, 0.0, budget.naive_paths, MAX_DEPTH)
    lens = lens_hits(scene, NAIVE_LENS, budget.naive_paths, MAX_DEPTH)
    values = {"light paths": lens.paths, "through the pinhole": pinhole.hits,
              f"through a lens of radius {NAIVE_LENS:g}": lens.hits, "vertices ptracer joins to the eye": lens.vertices}
    s.values["naive"] = {"scene": NAIVE_SCENE, "paths": lens.paths, "pinhole_hits": pinhole.hits,
                         "lens_radius": NAIVE_LENS, "lens_hits": lens.hits, "vertices": lens.vertices}
    key = f"through a lens of radius {NAIVE_LENS:g}"
    s.claims.append(claim(
        f"The lecture's naive light tracer is blind here: of {lens.paths} light paths from the lamp of {NAIVE_SCENE}, "
        f"none passed through the pinhole and {lens.hits} through a lens of radius {NAIVE_LENS:g} (the room is 2 "
        f"wide), so its image would be black; ptracer joined all {lens.vertices} vertices of the same paths to "
        "the eye.",
        "pinhole hits = 0 and lens hits < 0.1 % of the paths", values,
        lambda v: v["through the pinhole"] == 0 and v[key] < 1e-3 * v["light paths"],
        otherwise=f"Light paths reached the eye by themselves more often than expected: {pinhole.hits} through the "
                  f"pinhole and {lens.hits} of {lens.paths} through a lens of radius {NAIVE_LENS:g}."))
    s.numbers.append((f"naive light tracer, {NAIVE_SCENE}", f"{pinhole.hits} / {lens.hits} of {lens.paths}",
                      f"light paths through the pinhole / a lens of radius {NAIVE_LENS:g}; ptracer joins "
                      f"{lens.vertices} vertices to the eye"))


def _summary(s) -> None:
    """Where each direction won or tied, in one line per method (the table of the whole section)."""
    wins, ties = {m: [] for m in METHODS}, {}
    for scene, entry in s.values["scenes"].items():
        errors = {m: v["relmse_at_budget"] for m, v in entry["equal_time"].items()}
        pairs = {tuple(k.split("−")): v for k, v in entry["difference_se"].items()}
        tied = equal_time.ranked(errors, pairs)[0]
        if len(tied) == 1:
            wins[tied[0]].append(scene)
        else:
            ties[scene] = tied
    s.values["wins"], s.values["ties"] = wins, ties
    finds = _who_finds_the_caustic(s.values["scenes"])
    if finds:
        s.notes.append(finds)
    s.notes.append("Lowest relMSE at equal time (noise over the whole image, not who finds the light): " + "; ".join(f"{SHORT[m]}: {', '.join(w) if w else 'none'}"
                                                      for m, w in wins.items()) + "." +
                   "".join(f" Tied on {scene} (within {equal_time.TIE_Z:g} standard errors): {' and '.join(t)}."
                           for scene, t in ties.items()))
    s.notes.append(transport_figures.fixed_cost_note(s.values["scenes"], s.values["budget_seconds"]))


def _who_finds_the_caustic(scenes: dict) -> str:
    """The summary's first line: the caustic spot's mean over the reference's, per direction (who finds the light)."""
    spot = scenes.get("glass-caustic", {}).get("caustic_spot", {}).get("mean_over_reference")
    if not spot:
        return ""
    order = sorted(spot, key=lambda m: -spot[m]["value"])
    found = [m for m in order if abs(spot[m]["value"] - 1) < 0.25]
    missed = [m for m in order if spot[m]["value"] < 0.1]
    listed = ", ".join(f"{SHORT[m]} {fmt(spot[m]['value'])}" for m in order)
    verdict = (f"{' and '.join(SHORT[m] for m in found) or 'no method'} find{'s' if len(found) == 1 else ''} it"
               + (f"; {' and '.join(SHORT[m] for m in missed)} miss{'es' if len(missed) == 1 else ''} it" if missed else ""))
    return f"Who finds the caustic (glass-caustic, the spot's mean light over the reference's): {listed}: {verdict}."


def _converge_plot(png, scene, ladder, equal, equal_error, noise, models, budget_s) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.4))
    for i, (method, rows) in enumerate(ladder.items()):
        colour = f"C{i}"
        spp = [r["spp"] for r in rows] + [equal[method].spp]
        seconds = [models[method][1] * n for n in spp]          # sampling time b·N: monotone in N
        errors = [r["relmse"] for r in rows] + [equal_error[method]]
        order = np.argsort(spp, kind="stable")
        for ax, xs in ((axes[0], spp), (axes[1], seconds)):
            ax.loglog(np.array(xs)[order], np.array(errors)[order], "o-", color=colour, label=SHORT[method])
            ax.loglog([xs[-1]], [errors[-1]], "o", ms=11, mfc="none", color=colour)
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullLocator     # heavy (~0.4 s to import): only when a figure is drawn
    for ax in axes:
        if noise > 0:
            ax.axhline(noise, ls=":", color="0.4", label="reference noise")
        # 1-2-5 ticks as plain numbers, no minor labels: log axes' mathtext labels cost seconds to lay out
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0), numticks=12))
            axis.set_major_formatter(FormatStrFormatter("%g"))
            axis.set_minor_locator(NullLocator())
        ax.set_ylabel("relMSE against the reference")
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0,), numticks=12))   # decades: labels do not collide
    axes[0].set_xlabel("samples per pixel")
    axes[1].axvline(budget_s, color="0.6", lw=1)
    axes[1].set_xlabel("sampling time b·N (CPU s; fixed cost apart)")
    fig.suptitle(f"{scene}: forward, backward, bidirectional", fontsize=10)
    fig.subplots_adjust(wspace=0.35)
    figures.save(fig, png)


def _ladder(ctx, spec, method: str, budget: Budget) -> list:
    """Renders at spp 1, 4, 16, ... (at least three) until the last one's samples (its CPU time beyond the 1-spp
    render's) take a third of ``budget.seconds`` (the dry pass plans ``budget.ladder``): [{spp, seconds, render}]."""
    rows, spp = [], 1
    while True:
        r = _timed(ctx, spec, method, spp)
        rows.append({"spp": spp, "seconds": equal_time.cpu_seconds(r), "render": r})
        # the samples (time beyond the 1-spp render's) must outweigh the timer's noise on the last rung
        done = ctx.measured(lambda: len(rows) >= 3 and rows[-1]["seconds"] - rows[0]["seconds"] >= budget.seconds / 3,
                            dry=spp >= budget.ladder[-1])
        if done or spp * LADDER_STEP > MAX_EQUAL_SPP:
            return rows
        spp *= LADDER_STEP


def _timed(ctx, spec, method: str, spp: int):
    """The render of ``method`` at ``spp`` (seed 0), after a warm-up at the same spp: its seconds are a
    compiled kernel's run time."""
    ctx.render(spec, method_text(method), spp, WARMUP_SEED)
    return ctx.render(spec, method_text(method), spp)


def _equal_time(ctx, spec, method: str, rows: list, budget: Budget):
    """The render of ``method`` with ``budget.seconds`` of samples: spp = T / b, b its cost per sample measured
    on the ladder (:func:`.equal_time.cost`); when the cost refitted with that render puts its samples outside
    :data:`EQUAL_TIME_FACTOR` of the budget, once more from the refit. Returns (render, (a, b) refitted on the
    ladder and the renders, the standard error of that b: :func:`.equal_time.cost_error`)."""
    points = [(row["spp"], row["seconds"]) for row in rows]
    spp = ctx.measured(lambda: equal_time.spp_for(equal_time.cost(points)[1], budget.seconds, MAX_EQUAL_SPP),
                       dry=budget.ladder[-1])
    r = _timed(ctx, spec, method, spp)
    return ctx.measured(lambda: _refit(ctx, spec, method, points, spp, r, budget), dry=(r, (0.0, 1.0), 0.0))


def _refit(ctx, spec, method: str, points: list, spp: int, r, budget: Budget):
    """The cost (a, b) refitted with the render ``r`` at ``spp``; when it puts that render's samples outside
    :data:`EQUAL_TIME_FACTOR` of the budget, the render once more at the refitted spp. Returns (render, (a, b),
    σ_b)."""
    points = points + [(spp, equal_time.cpu_seconds(r))]
    model = equal_time.cost(points)
    again = equal_time.spp_for(model[1], budget.seconds, MAX_EQUAL_SPP)
    if again != spp and not equal_time.within(model[1] * spp, budget.seconds, EQUAL_TIME_FACTOR):
        r = _timed(ctx, spec, method, again)     # the longer render moved b: once more, from the refit
        points.append((again, equal_time.cpu_seconds(r)))
        model = equal_time.cost(points)
    return r, model, equal_time.cost_error(points)
