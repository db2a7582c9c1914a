"""Section 2b. The gap, path by path: the light local illumination misses, split into the kinds of light it is.

Heckbert's notation writes a light path from the light to the eye as L, one event per scattering
vertex (D diffuse, G glossy, S specular), E. The integrator ``lightpaths`` sorts the reference's light
into six classes that partition it (:mod:`global_shading.lightpaths.classes`); for each teaching
scene the section shows their shares as a stacked bar, their images side by side, which classes each
method renders — measured, not typed (:func:`compare.studies.light_paths.explained`) — and local's
missing light as the sum of the classes it misses, each caption a claim checked on those numbers.
"""

from __future__ import annotations

import numpy as np

from global_shading.lightpaths import classes as classes_mod

from ..engine import methods as methods_mod
from ..image.pixels import luminance
from ..image.plots import pyplot
from ..studies import light_paths as lp
from . import figures
from .claims import claim
from .common import command, label
from .context import exposure_for
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["area_light_note", "AREA_LIGHTS", "build", "COLOURS", "excess_claim", "METHODS", "outside_note", "rendered_row", "SCENES",
           "SMALL_SHARE", "stacked_bar"]

SCENES = ("cornell-box", "mirror-and-glass", "indirect-room")
# the methods whose classes are measured (those this build has), in the lecture's order
METHODS = ("local", "whitted", "raster", "radiosity", "path", "bdpt")
COLOURS = {"emitters": "#f2c14e", "direct": "#3b6ea8", "indirect": "#c0504d", "caustics": "#9bbb59",
           "mirrors": "#8064a2", "rest": "#7f7f7f"}
MARK = {"renders": "✓", "misses": "✗", "partly": "partly", "too little to tell": "?", "not in the scene": "–"}
# the bar's labels: "emitters" (LE) is the lamp as the camera sees it, its own pixels, not the light it gives
LEGEND = {"emitters": "lamp seen directly (LE)"}
ON_LAMP = 0.99          # the share of the LE class's light that must lie on the pixels that see a lamp
LAMP_RULE = "the LE class's luminance"


def stacked_bar(png, rows: list, names: list, title: str):
    """One horizontal bar per scene, cut into the classes' shares (%); ``rows``: (scene, {name: share})."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 0.7 + 0.55 * len(rows)))
    for i, (scene, shares) in enumerate(rows):
        left = 0.0
        for name in names:
            width = 100.0 * max(shares[name], 0.0)
            ax.barh(i, width, left=left, color=COLOURS.get(name, "#bbbbbb"),
                    label=LEGEND.get(name, name) if i == 0 else None)
            if width > 4:
                ax.text(left + width / 2, i, f"{width:.0f}", ha="center", va="center", fontsize=8, color="white")
            left += width
    ax.set_yticks(range(len(rows)), [r[0] for r in rows], fontsize=9)
    ax.invert_yaxis()        # the first scene on top
    ax.set_xlim(0, 100)
    ax.set_xlabel("share of the reference image's luminance (%): the lamp's own pixels, then the light surfaces "
                  "reflect, by class", fontsize=9)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, ncol=len(names), loc="upper center", bbox_to_anchor=(0.5, -0.35), frameon=False)
    return figures.save(fig, png)


def _methods() -> list:
    return [m for m in METHODS if m in methods_mod.NAMES]


def _scene(ctx, s: Section, scene: str) -> tuple:
    """One scene's class images, rendered-by row and decomposed sentence; returns (scene, shares)."""
    spec = ctx.spec(scene)
    q = ctx.quality
    ref = ctx.halves(spec)                   # converged against local's gap, listed among the page's references
    cref = lp.class_reference(None, spec, q.ref_spp, 0, render=ctx.render)
    renders = {m: ctx.render(spec, m, q.spp) for m in _methods()}     # all at the local's spp: e_c's SE says how noisy
    lamp = ctx.emitters(spec)                # pixels whose first hit is an emitter
    ev = exposure_for(ref.image, 95.0)
    panels = [Panel(ctx.image(f"{scene}-{c.name}", cref.mean[c.name], ev), c.name, c.expression)
              for c in classes_mod.DEFAULT]
    figure = Figure(f"classes-{scene}", f"{scene}: the reference's light, class by class", panels, exposure=ev,
                    caption="Each image holds one class of light paths.")
    s.figures.append(figure)
    shares = ctx.measured(lambda: _measure(s, scene, figure, ref, cref, renders, lamp),
                          dry={c.name: 0.0 for c in classes_mod.DEFAULT})
    return scene, shares


def _measure(s: Section, scene: str, figure, ref, cref, renders, lamp) -> dict:
    """One scene's claims and numbers from its class images; returns the classes' shares of its light."""
    total = sum(cref.mean[c.name].astype(np.float64) for c in classes_mod.DEFAULT)
    s.claims.append(claim(
        f"On {scene} the six class images add up to the path-traced image: they are its light, sorted.",
        "Σ over pixels of |Σ classes − reference| < 0.1 % of Σ reference (each half is path's own draws)",
        {"|Σ classes − reference|": float(np.abs(total - cref.image).sum()),     # the draws they sort: path's
         "Σ reference": float(np.abs(cref.image).sum())},
        lambda v: v["|Σ classes − reference|"] < 1e-3 * v["Σ reference"]))
    figure.caption = f"Each image holds one class of light paths. {s.claims[-1].sentence}"
    fits = {m: lp.explained(cref, r.image) for m, r in renders.items()}
    shares = cref.shares(ref.image)
    s.numbers += [rendered_row(scene, m, fit, shares, renders[m].provenance) for m, fit in fits.items()]
    s.notes += [n for n in (area_light_note(scene, renders.get("raster"), fits.get("raster")),
                            outside_note(scene, fits, shares)) if n]
    _rendered_claims(s, scene, fits)
    total = float(luminance(np.asarray(cref.image, np.float64)).sum())
    excess = {m: float(luminance(np.asarray(r.image, np.float64)).sum()) / total - 1.0 for m, r in renders.items()}
    extra = excess_claim(scene, fits, excess)
    if extra is not None:
        s.claims.append(extra)
    split = lp.split_missing("local", cref, ref, renders["local"].image)
    _split_claim(s, scene, split)
    if shares.get("emitters", 0.0) > lp.ABSENT:
        _lamp_claim(s, scene, cref, lamp, split)
    s.values.setdefault("scenes", {})[scene] = {
        "shares": split.shares, "split": split.as_dict(), "sentence": lp.sentence(split),
        "rendered": {m: f.as_dict() for m, f in fits.items()}}
    return split.shares


SMALL_SHARE = 0.01     # a class with less of the light is not judged: its e is a fit to a few noisy pixels
AREA_LIGHTS = "area lights are drawn with their radiance but light nothing"      # the rasterizer's own note


def _judged(fit, shares: dict) -> list:
    return [n for n, v in fit.verdict.items() if v != "not in the scene" and shares.get(n, 0.0) >= SMALL_SHARE]


def rendered_row(scene: str, method: str, fit, shares: dict, provenance: dict) -> tuple:
    """One row of the rendered-by table: the verdicts, e_c ± its standard error for each class with at least
    :data:`SMALL_SHARE` of the light, the others named as too small to judge, and what the renderer left out."""
    present = [n for n, v in fit.verdict.items() if v != "not in the scene"]
    judged = _judged(fit, shares)
    marks = "  ".join(f"{n} {MARK[fit.verdict[n]] if n in judged else '?'}" for n in present)
    detail = "e = " + ", ".join(f"{n} {fit.fraction[n]:.2f} ± {fit.error[n]:.2f}" for n in judged)
    small = [f"{n} ({100 * shares[n]:.1f} % of the light)" for n in present if n not in judged]
    if small:
        detail += f"; not judged, too little light: {', '.join(small)}"
    left_out = provenance.get("integrator", {}).get("left_out", [])
    if AREA_LIGHTS in left_out:
        detail += f"; {AREA_LIGHTS}"
    return (f"{scene}: {label(method)} renders", marks, detail)


def area_light_note(scene: str, render, fit) -> str:
    """Why the rasterizer renders no direct light on a scene lit by area lamps: it said so itself (its render's
    ``left_out``), and its measured e_direct is 0."""
    if render is None or fit is None or AREA_LIGHTS not in render.provenance.get("integrator", {}).get("left_out", []):
        return ""
    if fit.verdict.get("direct") != "misses":
        return ""
    return (f"On {scene} the rasterizer draws the lamp and lights nothing (e_direct = {fit.fraction['direct']:.2f}): "
            "its lamp is an area light, and the rasterizer, like OpenGL's fixed pipeline, lights a scene only with "
            "point and directional lights; an area emitter is drawn with its radiance but lights nothing. "
            "§3 compares it with ray casting on a scene lit by a point light, where the two agree.")


UNBIASED = ("path", "bdpt", "ptracer")     # methods that converge to the scene's light
EXCESS = 0.01          # a converging method's image this much brighter than the reference holds light it lacks


def _beyond(fit, n) -> bool:
    """e_c above 1 by more than the margin and z standard errors: more of the class than the reference has."""
    return fit.fraction[n] - 1.0 > lp.TOLERANCE + lp.Z * fit.error[n]


def outside_note(scene: str, fits: dict, shares: dict) -> str:
    """What an e_c far outside [0, 1] means, with the scene's own cases: e_c is a fit coefficient. For a
    method that draws other light than the reference's, the fit borrows classes; for one that converges, an
    e_c within its noise of 1 is a small class the fit does not tell apart from larger ones, and one beyond
    it is light the reference lacks (:func:`excess_claim` measures it)."""
    odd = {m: [n for n in _judged(fit, shares) if not -0.5 <= fit.fraction[n] <= 1.5] for m, fit in fits.items()}
    show = lambda m, names: f"{label(m)} " + ", ".join(f"{n} {fits[m].fraction[n]:.2f} ± {fits[m].error[n]:.2f}"
                                                       for n in names)
    other = [show(m, v) for m, v in odd.items() if v and m not in UNBIASED]
    noisy = [show(m, [n for n in v if not _beyond(fits[m], n)]) for m, v in odd.items()
             if m in UNBIASED and any(not _beyond(fits[m], n) for n in v)]
    beyond = [show(m, [n for n in v if _beyond(fits[m], n)]) for m, v in odd.items()
              if m in UNBIASED and any(_beyond(fits[m], n) for n in v)]
    if not other and not noisy and not beyond:
        return ""
    text = (f"On {scene} some e_c lie far outside [0, 1]. e_c is the coefficient of the class's image in a fit of "
            "the method's image, a fraction only when that image is a sum of the reference's class images.")
    if other:
        text += (f" {'; '.join(other)}: these methods put light where no class has it (the rasterizer and "
                 "radiosity shade the mirror and glass balls as diffuse or Phong surfaces), and the fit borrows the "
                 "classes whose images look most like it; read ✗ or 'partly' there as 'not this class as the "
                 "reference has it'.")
    if noisy:
        text += (f" {'; '.join(noisy)}: these methods converge, and each of these e_c is 1 within its noise: a small "
                 "class shares its pixels with larger ones and the fit does not tell them apart: not a class the "
                 "method misses.")
    if beyond:
        text += (f" {'; '.join(beyond)}: above 1 beyond the noise: this method renders more light there than the "
                 "path-traced reference has (the sentence below measures it).")
    return text


def excess_claim(scene: str, fits: dict, excess: dict):
    """A converging method whose e_c exceed 1 beyond their noise: its image holds more light than the reference
    (``excess``: method -> ΣY(image)/ΣY(reference) − 1), path's own image (the reference's estimator) does not.
    None when no converging method other than path has such an e_c."""
    over = {m: [n for n, v in fit.verdict.items() if v != "not in the scene" and _beyond(fit, n)]
            for m, fit in fits.items() if m in UNBIASED and m != "path"}
    over = {m: names for m, names in over.items() if names}
    if not over or "path" not in excess:
        return None
    m = max(over, key=lambda k: excess[k])
    listed = ", ".join(f"{n} {fits[m].fraction[n]:.2f} ± {fits[m].error[n]:.2f}" for n in over[m])
    values = {f"{m} image / reference − 1": excess[m], "path image / reference − 1": excess["path"]}
    return claim(
        f"On {scene} {label(m)}'s e_c exceed 1 beyond their noise ({listed}) because its image holds "
        f"{100 * excess[m]:.1f} % more light than the path-traced reference, whose own estimator ({label('path')}, "
        f"{100 * excess['path']:+.2f} %) cannot find that light: from a point light no eye path ends on the light "
        "after glass or a mirror (paths L S⁺ D … E), which bdpt's light subpaths reach; the fit puts the extra "
        "light into the classes on whose pixels it falls. A property of the reference, not an error of the fit.",
        f"{m}'s image ≥ {100 * EXCESS:g} % brighter than the reference, path's within {100 * EXCESS:g} %", values,
        lambda v, k=m: v[f"{k} image / reference − 1"] >= EXCESS and abs(v["path image / reference − 1"]) < EXCESS,
        otherwise=(f"On {scene} {label(m)}'s e_c exceed 1 beyond their noise ({listed}), though its image holds "
                   f"only {100 * excess[m]:+.1f} % more light than the reference (path's own: "
                   f"{100 * excess['path']:+.2f} %): the fit's classes do not separate it here."))


def _rendered_claims(s: Section, scene: str, fits: dict) -> None:
    """The rendered-by table's claims: local renders L[DG]E (and LE) only; path misses no class."""
    local = fits["local"]
    s.claims.append(claim(
        f"On {scene}, local illumination renders the direct light (L[DG]E) and the emitters seen, and no other "
        f"class of light.",
        f"local: e_direct consistent with 1 (±{lp.TOLERANCE:g}), and no class but LE and L[DG]E consistent with 1 "
        f"and inconsistent with 0 or 'partly' (z-tests, α = {lp.ALPHA:g})",
        {f"e_{n}": local.fraction[n] for n, v in local.verdict.items() if v != "not in the scene"},
        lambda v, verdict=local.verdict: verdict["direct"] == "renders" and all(
            x in ("misses", "not in the scene", "too little to tell")
            for n, x in verdict.items() if n not in ("emitters", "direct"))))
    if "path" in fits:
        path = fits["path"]
        s.claims.append(claim(
            f"On {scene} the path tracer misses no class of light the scene has.",
            "path: no class present is missed or 'partly' rendered (z-tests as above)",
            {f"e_{n}": path.fraction[n] for n, v in path.verdict.items() if v != "not in the scene"},
            lambda v, verdict=path.verdict: not {"misses", "partly"} & set(verdict.values()),
            otherwise=f"On {scene} at this quality the path tracer's image does not yet show every class."))


def _grown(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one pixel (8-neighbourhood), the image's border not wrapped."""
    m = np.asarray(mask, bool)
    out = m.copy()
    h, w = m.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out[max(dy, 0):h + min(dy, 0), max(dx, 0):w + min(dx, 0)] |= m[max(-dy, 0):h + min(-dy, 0),
                                                                           max(-dx, 0):w + min(-dx, 0)]
    return out


def _lamp_claim(s: Section, scene: str, cref, lamp: np.ndarray, split) -> None:
    """What the bar's "lamp seen directly" share is: the LE class, the lamp's own pixels (checked: its light lies
    on the pixels that see a lamp), not the light the lamp gives the room; and the two shares of local's missing
    light that follow (of all the light, of the light surfaces reflect)."""
    y = luminance(np.asarray(cref.mean["emitters"], np.float64))
    near = _grown(lamp)             # and their neighbours: the pixel filter spreads an edge pixel's samples
    on_lamp = float(y[near].sum() / y.sum()) if y.sum() > 0 else 0.0
    emitted, missing = split.shares["emitters"], split.missing
    values = {"lamp seen directly (share of the light)": emitted, "its light on the lamp's pixels": on_lamp,
              "lamp's pixels and their neighbours (share of the image)": float(near.mean()), "local misses (of all the light)": missing,
              "local's e_emitters": split.explained.fraction["emitters"]}
    s.claims.append(claim(
        f"On {scene} the bar's first {100 * emitted:.0f} %, 'lamp seen directly', is the lamp's own pixels (LE: "
        f"light from the lamp straight into the eye; {100 * on_lamp:.1f} % of it lies on the "
        f"{100 * near.mean():.1f} % of the pixels that see the lamp or touch one that does), not the light the lamp gives the room, "
        "which is all in the other classes. Local draws those pixels too, so its missing light is reflected "
        f"light: {100 * missing:.0f} % of all the light is {100 * missing / (1 - emitted):.0f} % of the "
        f"{100 * (1 - emitted):.0f} % that surfaces reflect.",
        f"{LAMP_RULE}: ≥ {100 * ON_LAMP:g} % on the pixels whose first hit is an emitter and their 8 "
        "neighbours; local "
        "renders it (e_emitters ✓)",
        values, lambda v, ok=split.explained.verdict["emitters"] == "renders":
        v["its light on the lamp's pixels"] >= ON_LAMP and ok,
        otherwise=(f"On {scene} the class 'lamp seen directly' (LE, {100 * emitted:.0f} % of the light) is not "
                   f"only the lamp's own pixels at this quality ({100 * on_lamp:.1f} % of it lies on them), or "
                   "local does not render it.")))


def _split_claim(s: Section, scene: str, split) -> None:
    """The decomposed sentence, true when the parts add up to the missing light within the noise."""
    s.claims.append(claim(
        lp.sentence(split) + ".",
        f"the parts add up to the missing light within ± z σ (z = {lp.Z:.3g})",
        {"missing": split.missing, "sum of the parts": sum(split.parts.values()), "other": split.other,
         "z sigma": lp.Z * split.sigma},
        lambda v: abs(v["other"]) <= v["z sigma"],
        otherwise=f"On {scene} the classes do not account for all that local misses: "
                  f"{100 * split.other:.1f} % is left over (± {100 * lp.Z * split.sigma:.1f} %)."))


def build(ctx) -> Section:
    s = Section("path-by-path", "2b", "The gap, path by path: which light local illumination misses", [
        "Read this first: the light local illumination misses is split into named kinds of light path (colour "
        "bleeding, caustics, what mirrors show …), and for each kind the section says whether a method renders "
        "it, misses it, or renders part of it. The fit behind those verdicts (e_c and its standard error) is there "
        "to check them and can be skipped on a first reading.",
        "A light path is written from the light to the eye: L, then one letter per bounce — D diffuse, G glossy, "
        "S specular (a mirror or glass) — then E. The Phong model computes L[DG]E: light that met one surface. "
        "Everything else is what local illumination misses, and it comes in kinds a student can name.",
        "A path tracer that sorts its light by these expressions splits the reference into six classes that add up "
        "to it; each method's image is then measured against them, so 'local misses X %' becomes a sum of named "
        "parts."])
    s.formulas = [("Heckbert's notation", svg(r"L\,(D|G|S)^{*}\,E")),
                  ("the missing light, by class", svg(r"1 - \frac{\sum Y_{\mathrm{method}}}{\sum Y_{\mathrm{ref}}}"
                                                     r" = \sum_c s_c\,(1 - e_c) + \epsilon"))]
    rows = [_scene(ctx, s, scene) for scene in SCENES]
    # the page's headline: the first scene's missing light, by class
    s.values["headline"] = ctx.measured(lambda: f"{SCENES[0]}: {s.values['scenes'][SCENES[0]]['sentence']}", dry="")
    png = ctx.path("class-shares.png")
    ctx.measured(lambda: stacked_bar(png, rows, classes_mod.names(), "the reference's light, by light path class"))
    s.figures.insert(0, figures.plot_figure(
        ctx, "class-shares", "Each scene's light by class", png,
        caption=" ".join(["Shares of the path-traced reference's luminance, by light path class."] +
                         [c.sentence for c in s.claims if c.rule.startswith(LAMP_RULE)])))
    s.notes.append(f"Definition: {lp.DEFINITION}. A class counts as rendered when |e_c − 1| ≤ {lp.TOLERANCE:g} is "
                   f"not rejected and |e_c| ≤ {lp.TOLERANCE:g} is (✓), missed for the reverse (✗); 'partly' when "
                   f"both are rejected, '?' when neither is.")
    s.commands = [command("compare cornell-box --classes"), command("compare mirror-and-glass --methods "
                                                                    "local,whitted,path --classes")]
    return s
