"""Section 2. Global vs local illumination: accurate and slow against approximate and fast, measured.

The trade-off figure: each method's error against a converged path-traced reference as a
function of its render time, log-log. Local illumination's curve flattens at its bias (the
light it never computes); the path tracer's falls as 1/√t. Where they cross is the time
after which the path tracer is the better picture.
"""

from __future__ import annotations

import math

import numpy as np

from ..engine import methods as methods_mod
from ..image.plots import pyplot
from . import figures, radiosity_method
from .claims import claim, fmt
from .common import command, label
from .formulas import svg
from .model import Section

__all__ = ["build", "COSTLY", "crossing", "draw_tradeoff", "GUIDE_NOTE", "GUIDE_SLOPE", "METHODS", "OPTIONAL", "SCENE",
           "SECOND", "WARMUP_SEED"]

SCENE = "cornell-box"
SECOND = "indirect-room"      # where local's bias is largest: the crossing comes early
METHODS = ("local", "whitted", "depth:3", "path", "ptracer")
COSTLY = ("bdpt",)                      # methods whose ladder stops a rung short (see _points)
OPTIONAL = ("radiosity", "bdpt")        # other global methods, shown once they are in compare.engine.methods
WARMUP_SEED = 7_777
# the guide line on the relMSE axis: relMSE ∝ variance ∝ 1/N ∝ 1/t (RMSE, its square root, ∝ t^-1/2)
GUIDE_SLOPE = -1.0
GUIDE_NOTE = ("The dashed guide falls as t⁻¹ because relMSE is a squared error: relMSE ∝ 1/N is the same law as "
              "RMSE ∝ 1/√N (the glossary's noise ∝ 1/√spp), so four times the samples quarter the relMSE and halve "
              "the noise.")


def crossing(local_rows, path_rows):
    """First time at which path's error (interpolated in log-log) drops below local's lowest error."""
    floor = min(r[1] for r in local_rows)
    for (t0, e0), (t1, e1) in zip(path_rows, path_rows[1:]):
        if e0 >= floor > e1:
            f = (math.log(floor) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return path_rows[0][0] if path_rows and path_rows[0][1] < floor else float("nan")


def draw_tradeoff(series: list, guide: tuple, title: str):
    """The trade-off plot, log-log, its legend beside the axes (never over a point): ``series`` = [(label, xs,
    ys)] or [(label, xs, ys, "s")] (points only: radiosity's meshes), ``guide`` = (label, xs, ys) dashed.
    Returns the matplotlib figure (:func:`.figures.save` writes and closes it)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.6, 4.2))
    for label_text, xs, ys, *style in series:
        points_only = bool(style) and style[0] == "s"
        ax.loglog(xs, ys, "s" if points_only else "o-", ms=8 if points_only else 6, label=label_text,
                  zorder=3 if points_only else 2)
    ax.loglog(guide[1], guide[2], "--", color="0.4", label=guide[0], zorder=1)
    ax.set_xlabel("render time (seconds)", fontsize=11)
    ax.set_ylabel("relMSE against the converged reference", fontsize=11)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=9, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)
    ax.set_title(title, fontsize=11)
    fig.tight_layout()
    return fig


def _points(ctx, scene, method, reference) -> list:
    """(seconds, relMSE) of ``method``: one per spp of the preset, or for radiosity one per mesh (its time
    is the solve's, which more camera samples do not change; its error is the mesh's)."""
    q = ctx.quality
    if method == "radiosity":
        spp = max(q.spp, radiosity_method.RADIOSITY_SPP)
        renders = [ctx.render(scene, m, spp) for _, m in radiosity_method.MESHES]
    else:
        ctx.render(scene, method, 1, WARMUP_SEED)        # compiles the kernel: the timings below are warm
        # bdpt costs ~3x path's time per sample: one rung fewer spans about path's range of times
        spps = q.tradeoff_spps[:-1] if method in COSTLY else q.tradeoff_spps
        renders = [ctx.render(scene, method, spp) for spp in spps]
    points = [(max(r.seconds, 1e-4), max(ctx.metric("relmse", reference.image, r.image), 1e-12)) for r in renders]
    return sorted(points) if method == "radiosity" else points       # the meshes in the order of their time


def build(ctx) -> Section:
    s = Section("global-vs-local", 2, "Global vs local illumination: accurate and slow, approximate and fast", [
        "Local illumination lights each point only from the light sources; global illumination also from every "
        "other surface. Local is fast and wrong by a fixed amount (its bias); a path tracer is right on "
        "average and noisy, and its noise falls as one over the square root of the time spent.",
        "The figure measures that trade-off on the Cornell box: error against a converged reference, against seconds."])
    s.formulas = [("the rendering equation (global)", svg(r"L_o = L_e + \int_\Omega f_r\,L_i\,\cos\theta\,d\omega")),
                  ("Monte Carlo error", svg(r"\mathrm{RMSE} \propto 1/\sqrt{N} \propto t^{-1/2},\;\; "
                                             r"\mathrm{relMSE} \propto 1/N \propto t^{-1}"))]
    methods = list(METHODS) + [m for m in OPTIONAL if m in methods_mod.NAMES]
    crossings, measured = {}, {}
    for scene in (SCENE, SECOND):
        measured[scene] = _tradeoff(ctx, s, scene, methods)
        crossings[scene] = measured[scene][0]
    s.values["crossing_seconds"] = crossings
    rows, reference, _ = measured[SCENE][1:]
    _rate_claims(ctx, s, rows)
    _headline(ctx, s, reference, crossings, rows)
    s.commands = [command(f"converge {SCENE} --methods local,path,ptracer --spps 1,4,16,64"),
                  command(f"compare {SCENE}")]
    return s


def _tradeoff(ctx, s, scene: str, methods: list):
    """The error-against-time figure of ``scene``: every method's (seconds, relMSE) against the reference.
    Returns (the time path passes local's best error, {method: points}, the reference, its noise)."""
    reference, noise = ctx.reference(scene)
    series, rows = [], {}
    for method in methods:
        points = _points(ctx, scene, method, reference)
        rows[method] = points
        if method == "radiosity":      # points, not a line: a coarser or finer mesh is another method
            series.append(("radiosity (one point per mesh)", [p[0] for p in points], [p[1] for p in points], "s"))
        else:
            series.append((label(method), [p[0] for p in points], [p[1] for p in points]))
    png = ctx.path(f"tradeoff-{scene}.png")
    t = np.array([p[0] for p in rows["path"]])
    anchor = rows["path"][0]
    guide = ("∝ t⁻¹ (relMSE ∝ 1/N: RMSE ∝ 1/√N)", t, anchor[1] * (t / anchor[0]) ** GUIDE_SLOPE)
    ctx.measured(lambda: figures.save(draw_tradeoff(series, guide, f"{scene}: error against time"), png))
    cross = ctx.measured(lambda: crossing(rows["local"], rows["path"]), dry=float("nan"))
    s.figures.append(figures.plot_figure(
        ctx, f"tradeoff-{scene}", f"{scene}: error against time, log-log", png,
        caption=f"Reference: path tracing at {reference.spp} spp (its own relMSE "
                f"{fmt(noise['relmse'])}). Path tracing passes local's best error after "
                f"{fmt(cross)} s. {GUIDE_NOTE}"))
    s.values.setdefault("tradeoff", {})[scene] = {m: [list(p) for p in pts] for m, pts in rows.items()}
    return cross, rows, reference, noise


def _rate_claims(ctx, s, rows: dict) -> None:
    """Local's error is bias (it stays put); path's is noise (it falls at the Monte Carlo rate)."""
    spps = np.log(np.array(ctx.quality.tradeoff_spps, float))
    slope = ctx.measured(lambda: float(np.polyfit(spps, np.log([e for _, e in rows["path"]]), 1)[0]), dry=-0.5)
    s.claims.append(claim(
        "Local illumination's error stays put as it gets more time: its error is bias, not noise.",
        "local's relMSE at the most spp > 50 % of its value at 1 spp",
        {"relMSE at 1 spp": rows["local"][0][1], "at most spp": rows["local"][-1][1]},
        lambda v: v["at most spp"] > 0.5 * v["relMSE at 1 spp"]))
    s.claims.append(claim(
        "The path tracer's error falls with the samples it takes, close to the Monte Carlo rate: relMSE ∝ 1/spp "
        "(RMSE ∝ 1/√spp).",
        "fitted log-log slope of path's relMSE against spp between −1.3 and −0.6", {"slope": slope},
        lambda v: -1.3 < v["slope"] < -0.6,
        otherwise="At this quality the path tracer's error curve is flattened by the reference's own noise."))


def _headline(ctx, s, reference, crossings: dict, rows: dict) -> None:
    """The page's headline: the light local misses (reflected by surfaces, and all of it) and its speed-up."""
    local_floor = min(e for _, e in rows["local"])
    path_last = rows["path"][-1]
    local = ctx.render(SCENE, "local")
    missing = ctx.metric("missing_energy", reference.image, local.image)
    lamp = ctx.emitters(SCENE)
    reflected = ctx.metric("missing_reflected", reference.image, local.image, emitters=lamp)
    speed = reference.seconds / max(local.seconds, 1e-9)
    s.values.update({"speedup": speed, "missing_energy": missing, "missing_reflected": reflected,
                     "lamp_pixels": ctx.measured(lambda: float(lamp.mean()), dry=0.0),
                     "headline": f"{SCENE}: local misses {100 * reflected:.0f} % of the light that surfaces "
                                 f"reflect ({100 * missing:.0f} % of all the light, counting the lamp's own "
                                 f"pixels) and is {speed:.0f}× faster ({local.seconds:.2f} s against "
                                 f"{reference.seconds:.2f} s for the {reference.spp}-spp reference)"})
    s.numbers = [("local render time", f"{local.seconds:.3f} s", f"{local.spp} spp"),
                 ("path reference time", f"{reference.seconds:.3f} s", f"{reference.spp} spp"),
                 ("local misses", f"{100 * reflected:.1f} %", "of the light surfaces reflect (pixels whose "
                  "first hit is no emitter)"),
                 ("local misses", f"{100 * missing:.1f} %", "of all the reference's light, the lamp's "
                  f"{100 * s.values['lamp_pixels']:.1f} % of the pixels included"),
                 *[(f"{sc}: path passes local after", f"{fmt(t)} s", "crossing of the two curves")
                   for sc, t in crossings.items()],
                 ("local's lowest relMSE", fmt(local_floor), "its bias"),
                 ("path's relMSE at the most time", fmt(path_last[1]), f"{fmt(path_last[0])} s")]
