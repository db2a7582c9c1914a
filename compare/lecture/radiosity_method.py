"""Section 9b. Radiosity: the diffuse scene solved as a linear system of patches, and what it cannot show.

The lecture's equation B_i = E_i + ρ_i Σ_j F_ij B_j and its form factor; local | radiosity | path on
the all-diffuse Cornell box (colour bleeding, measured on the tall box's side facing the red wall);
the mirror-and-glass scene (a black mirror, no highlights); the patch-size study with the mesh drawn
over each image (coarse → fine → adaptive, relMSE against path); and the Jacobi iterations as
radiosity's bounce ladder beside path's ``depth:K`` (iteration k = light of at most k bounces).
Every render goes through the store; the meshes' wireframes are kept there too (:mod:`.patch_mesh`).
"""

from __future__ import annotations

import numpy as np

from global_shading.radiosity import study

from .. import metrics
from ..engine import methods as methods_mod
from ..engine.render import load_scene
from ..image.plots import pyplot
from . import figures, patch_mesh
from .claims import claim, fmt
from .common import ball, command, erode, label, lum, panel, rgb
from .context import exposure_for
from .formulas import svg
from .model import Figure, Panel, Section

__all__ = ["build", "LADDER", "MESHES", "MIRROR", "SCENE"]

SCENE = ("cornell-box", {"material": "mitsuba"})                 # every material diffuse
MIRROR = ("mirror-and-glass", {"material": "mitsuba", "light": "area"})   # an area light the mirror can show
BALL_RADIUS = 0.8                                                           # both balls of mirror-and-glass
# the patch-size study, coarse → fine → adaptive (the default: 600 patches refined twice)
MESHES = (("coarse", "radiosity:patches=150,adaptive=0"), ("fine", "radiosity:patches=2400,adaptive=0"),
          ("adaptive", "radiosity"))
LADDER = 5                # Jacobi iterations 0 … LADDER−1 beside depth:1 … depth:LADDER
LADDER_TOLERANCE = 0.05   # the two ladders' energies agree within this share, rung by rung
RADIOSITY_SPP = 64        # radiosity's camera samples only antialias (the solve is the cost): enough to hide them
WIRE_SIDE = 384           # the wireframe images' long side (pixels): the patches must show at draft size


def _bleeding(ctx, s: Section, spec, renders: dict, ev: float) -> None:
    """The claim that the red wall tints the tall box's side facing it. That side faces away from the
    light, so local leaves it black (at draft size a few lit edge pixels join it): its tint is measured as
    the red excess R − G over the face, in units of path's luminance there, which is 0 for a black or a
    neutral face (R/G would be 0/0)."""
    p, n = ctx.positions(spec)
    with np.errstate(invalid="ignore"):     # a face turned towards −x that is not the green wall (x = 1)
        side = (n[:, :, 0] < -0.5) & (p[:, :, 0] < 0.9) & (p[:, :, 1] > -0.98)
    inner = erode(side, 1)
    region = inner if inner.sum() >= 8 else side      # at draft size the face is a few pixels wide
    colour = {m: rgb(r.image, region) for m, r in renders.items()}
    light = {m: float(metrics.luminance(c[None, None, :])[0, 0]) for m, c in colour.items()}
    # R/G is a colour only where there is light: on a black face it is 0/0, undefined (None, not NaN)
    ratio = {m: float(c[0] / c[1]) if c[1] > 1e-6 * max(light["path"], 1e-12) else None for m, c in colour.items()}
    s.claims.append(claim(
        f"Radiosity shows colour bleeding: the side of the tall box facing the red wall turns red (R/G "
        f"{fmt(ratio['radiosity'] or 0)}), as under the path tracer ({fmt(ratio['path'] or 0)}).",
        "R/G on that face: radiosity > 1.15 and within 15 % of path's",
        {"radiosity R/G": ratio["radiosity"] or 0.0, "path R/G": ratio["path"] or 0.0, "pixels": float(region.sum())},
        lambda v: v["radiosity R/G"] > 1.15 and v["path R/G"] > 0 and abs(v["radiosity R/G"] / v["path R/G"] - 1) < 0.15))
    s.claims.append(_local_face(light, ratio))
    s.values["bleeding"] = {"ratio": ratio, "luminance": light}


def _local_face(light: dict, ratio: dict):
    """What local illumination does to that face: black (no light reaches it but the red wall's bounce, which
    local does not trace) or lit but uncoloured; R/G is quoted only where it is defined."""
    share = light["local"] / max(light["path"], 1e-12)
    colour = f"R/G {fmt(ratio['local'])}" if ratio["local"] is not None else "R/G undefined: no light"
    return claim(
        f"Local illumination leaves that face black ({100 * share:.1f} % of path's light there, so it has no colour "
        "at all): the lamp does not see it, and the light that reaches it has bounced off the red wall, which local "
        "illumination does not trace.",
        "luminance on that face: local < 5 % of path's", {"local": light["local"], "path": light["path"]},
        lambda v: v["local"] < 0.05 * v["path"],
        otherwise=f"Local illumination lights that face directly, with {100 * share:.1f} % of path's light there "
                  f"and less red ({colour} against path's {fmt(ratio['path'] or 0)}): the red wall's bounced light is "
                  "what it does not trace.")


def _triptych(ctx, s: Section):
    """local | radiosity | path on the diffuse box; returns the reference (Render, noise)."""
    name, params = SCENE
    spec = ctx.spec(name, **params)
    reference, noise = ctx.reference(spec)
    renders = {"local": ctx.render(spec, "local"), "radiosity": ctx.render(spec, "radiosity", max(ctx.quality.spp, RADIOSITY_SPP)),
               "path": reference}
    ev = exposure_for(reference.image, 95.0)
    errors = {m: ctx.metric("relmse", reference.image, r.image) for m, r in renders.items() if m != "path"}
    info = renders["radiosity"].provenance.get("integrator", {})
    panels = [panel(ctx, "box-local", renders["local"], label("local"), ev, f"relMSE {fmt(errors['local'])}"),
              panel(ctx, "box-radiosity", renders["radiosity"], "radiosity", ev,
                    f"{info.get('patches', 0)} patches · relMSE {fmt(errors['radiosity'])}"),
              panel(ctx, "box-path", reference, label("path"), ev)]
    figure = Figure("radiosity-box", f"{name} (all diffuse): local | radiosity | path", panels, exposure=ev)
    s.figures.append(figure)
    if ctx.dry:
        return spec, reference, noise
    _bleeding(ctx, s, spec, renders, ev)
    s.claims.append(claim(
        "On a diffuse scene radiosity is nearly exact: its error against the path tracer is a small fraction of "
        "local illumination's.",
        "relMSE(radiosity) < 20 % of relMSE(local)", {"radiosity": errors["radiosity"], "local": errors["local"]},
        lambda v: v["radiosity"] < 0.2 * v["local"]))
    figure.caption = " ".join(c.sentence for c in s.claims[-3:])
    s.numbers += [("radiosity on the diffuse box", fmt(errors["radiosity"]),
                   f"relMSE against path at {reference.spp} spp (its own {fmt(noise['relmse'])}); "
                   f"{info.get('patches', 0)} patches, {renders['radiosity'].seconds:.2f} s"),
                  ("local on the diffuse box", fmt(errors["local"]), f"relMSE, {renders['local'].seconds:.2f} s")]
    s.values["box"] = {"relmse": errors, "patches": info.get("patches"), "seconds": renders["radiosity"].seconds}
    return spec, reference, noise


def _mirror(ctx, s: Section) -> None:
    """What radiosity cannot do: the mirror ball is black, the light's highlight in the balls is absent."""
    name, params = MIRROR
    spec = ctx.spec(name, **params)
    reference, _ = ctx.reference(spec)
    renders = {"local": ctx.render(spec, "local"), "radiosity": ctx.render(spec, "radiosity", max(ctx.quality.spp, RADIOSITY_SPP))}
    ev = exposure_for(reference.image, 95.0)
    figure = Figure("radiosity-mirror", f"{name} (area light): local | radiosity | path",
                    [panel(ctx, "mirror-local", renders["local"], label("local"), ev),
                     panel(ctx, "mirror-radiosity", renders["radiosity"], "radiosity", ev),
                     panel(ctx, "mirror-path", reference, label("path"), ev)], exposure=ev)
    s.figures.append(figure)
    if ctx.dry:
        return
    p, _ = ctx.positions(spec)
    mirror = erode(ball(p, (-1.0, 0.8, 0.0), BALL_RADIUS), 1)
    balls = mirror | erode(ball(p, (1.0, 0.8, 0.4), 0.8), 1)
    y = {m: metrics.luminance(r.image) for m, r in (("radiosity", renders["radiosity"]), ("path", reference))}
    s.claims.append(_black_mirror(y, mirror))
    with np.errstate(invalid="ignore"):     # the highlight: the balls' brightest pixels under path
        spot = balls & (y["path"] >= np.percentile(y["path"][balls], 95))
    s.claims.append(claim(
        "Nor a highlight: the area light's reflection in the balls, the brightest spots of the path-traced image, "
        "is missing.",
        "mean luminance on the balls' brightest 5 % under path: radiosity < 10 % of path's",
        {"radiosity": lum(renders["radiosity"].image, spot), "path": lum(reference.image, spot)},
        lambda v: v["radiosity"] < 0.1 * v["path"]))
    s.claims.append(_smeared_shadows(renders["radiosity"]))
    figure.caption = (" ".join(c.sentence for c in s.claims[-3:]) + " Every surface is a patch with one diffuse "
                      "reflectance: a delta BSDF has none, so both balls, the mirror and the glass, reflect nothing "
                      "and show black.")


def _smeared_shadows(render):
    """The balls' floor shadows under radiosity: one radiosity per patch, interpolated between its corners,
    so no shadow edge on the floor is sharper than a patch (the patch side from the solve's record)."""
    side = float(render.provenance.get("integrator", {}).get("patch_size") or float("nan"))
    v = {"patch side": side, "ball radius": BALL_RADIUS}
    return claim(
        f"The balls' shadows on the floor are blocky and smeared under radiosity: each patch holds one radiosity, "
        f"interpolated between its corners, and the mesh splits only edges longer than {side:.2f} "
        f"({100 * side / BALL_RADIUS:.0f} % of a ball's radius {BALL_RADIUS:g}), so a shadow's edge is as wide as a patch and its outline follows "
        "the patches; the path tracer's shadows are sharp.",
        "radiosity's patch side (from the solve) > 10 % of the ball's radius", v,
        lambda x: x["patch side"] > 0.1 * x["ball radius"],
        otherwise=f"Radiosity's patches are small here ({side:.2f} across), so its floor shadows follow the "
                  "path tracer's closely.")


RIM = 0.7     # the mirror ball's rim: beyond this share of its apparent radius (radiosity's ball is a polygon)


def _rim_sentence(at_rim: float, others: float) -> str:
    """Where the ball's pixels that are not black lie, in plain words."""
    if others <= 0:
        return ""
    share = "All of the others" if at_rim >= 0.995 else f"{100 * at_rim:.0f} % of the others"
    return (f"{share} ({100 * others:.0f} % of the ball) lie near its edge, farther than {RIM:g} of its radius "
            "from its centre. There the wall behind shows through: radiosity's ball is made of a few large flat "
            "patches, so it is drawn as a coarse polygon (the hexagon in the picture) inside the round silhouette.")


def _black_mirror(y: dict, mirror: np.ndarray):
    """The mirror ball is black under radiosity: its median pixel, the share of black pixels, and where the
    others lie (the rim, where radiosity's ball of flat patches is a polygon inside the round silhouette and
    the wall behind it shows)."""
    rows, cols = np.nonzero(mirror)
    radius = np.hypot(rows - rows.mean(), cols - cols.mean()) / max(np.sqrt(mirror.sum() / np.pi), 1e-9)
    path_mean = float(y["path"][mirror].mean())
    black = y["radiosity"][mirror] < 0.01 * path_mean
    at_rim = float((radius[~black] > RIM).mean()) if (~black).any() else 1.0
    values = {"radiosity median": float(np.median(y["radiosity"][mirror])), "path mean": path_mean,
              "black share": float(black.mean()), "non-black at the rim": at_rim}
    return claim(
        f"Radiosity cannot show a mirror. Under radiosity the mirror ball is black, where the path tracer shows "
        f"the room in it: {100 * black.mean():.0f} % of its pixels are black. "
        f"{_rim_sentence(at_rim, 1 - black.mean())}".strip(),
        "mirror ball: radiosity's median luminance < 1 % of path's mean, and ≥ 90 % of its non-black pixels at the rim",
        values, lambda v: v["radiosity median"] < 0.01 * v["path mean"] and v["non-black at the rim"] >= 0.9,
        otherwise=f"Radiosity's mirror ball is not black at this quality (median luminance "
                  f"{fmt(values['radiosity median'])} against path's mean {fmt(path_mean)}; "
                  f"{100 * black.mean():.0f} % of its pixels black).")


def _study(ctx, s: Section, spec, reference) -> list:
    """coarse → fine → adaptive, the mesh drawn over each image; returns the rows (name, patches, relMSE, s)."""
    q = ctx.quality
    scale = max(1, -(-WIRE_SIDE // q.long_side))
    ev = exposure_for(reference.image, 95.0)
    rows, panels = [], []
    for name, method in MESHES:
        r = ctx.render(spec, method, max(q.spp, RADIOSITY_SPP))
        wire = patch_mesh.edges(ctx, spec, method, scale)
        error = ctx.metric("relmse", reference.image, r.image)
        patches = r.provenance.get("integrator", {}).get("patches", 0)
        rows.append((name, patches, error, r.seconds))
        text = f"{patches} patches · relMSE {fmt(error)} · {r.seconds:.2f} s"
        panels.append(Panel(ctx.image(f"mesh-{name}", patch_mesh.overlay(r.image, wire, ev), ev), name, text))
    figure = Figure("radiosity-mesh", "The patch mesh: coarse → fine → adaptive (relMSE against path)", panels,
                    exposure=ev)
    s.figures.append(figure)
    if ctx.dry:
        return rows
    errors = {name: e for name, _, e, _ in rows}
    count = {name: n for name, n, _, _ in rows}
    passes = ctx.render(spec, MESHES[-1][1], max(q.spp, RADIOSITY_SPP)).provenance.get("integrator", {}).get(
        "passes", [])
    grown = [int(p_["patches"]) for p_ in passes] or [count["adaptive"]]
    s.claims.append(claim(
        f"Finer patches, smaller error. The adaptive mesh starts from a uniform mesh of {grown[0]} patches (the "
        f"regular grid under the extra lines) and, in {len(grown) - 1} passes ({' → '.join(map(str, grown))} "
        "patches), splits the triangles whose corners' radiosities differ most (the small triangles along the "
        "shadow edges and in the corners) and bisects their neighbours to keep the mesh conforming (the long "
        "diagonals). With about as many patches it beats the uniform fine mesh.",
        "relMSE coarse > fine > adaptive, adaptive's patches ≤ 1.2 × fine's, and the adaptive passes grow the "
        "first mesh",
        {**{f"relMSE {k}": v for k, v in errors.items()}, **{f"patches {k}": v for k, v in count.items()},
         "first mesh": grown[0], "passes": len(grown) - 1},
        lambda v: v["relMSE coarse"] > v["relMSE fine"] > v["relMSE adaptive"]
        and v["patches adaptive"] <= 1.2 * v["patches fine"] and v["patches adaptive"] > v["first mesh"]))
    figure.caption = s.claims[-1].sentence
    s.values["meshes"] = [{"mesh": n, "patches": c, "relmse": e, "seconds": t} for n, c, e, t in rows]
    return rows


def _noise(ctx, s: Section, spec, reference, noise) -> None:
    """The default's error split (:func:`global_shading.radiosity.study.noise_and_discretisation`): the
    form factors' noise (two solves of two seeds under the same camera samples) and the rest. Seed 0's
    image is the triptych's render (the store's: its solve is seeded 0, its camera too), so only seed 1
    is solved here."""
    if ctx.dry:
        return
    spp = max(ctx.quality.spp, RADIOSITY_SPP)
    options = {k: v for k, v in methods_mod.parse("radiosity").integrator().items() if k != "type"}  # registers it

    def split_of_two_seeds():
        first = ctx.render(spec, "radiosity", spp)
        return study.noise_and_discretisation(load_scene(spec), np.asarray(reference.image, np.float64), options,
                                              spp=spp, first=(first.image, first.provenance["integrator"]))

    split = patch_mesh.stored_numbers(ctx, "noise_and_discretisation", spec, "radiosity", split_of_two_seeds)
    s.claims.append(claim(
        "The form factors' noise is below the discretisation error: what is left is the mesh, not Monte Carlo.",
        "relMSE(seed 0, seed 1)/2 < mean relMSE against path − that noise",
        {"noise": split["noise"], "discretisation": split["discretisation"], "reference's own noise": noise["relmse"]},
        lambda v: v["noise"] < v["discretisation"]))
    s.numbers += [("radiosity: form-factor noise", fmt(split["noise"]), "relMSE of two solves (seeds 0, 1) / 2, "
                   "the same camera samples"),
                  ("radiosity: discretisation", fmt(split["discretisation"]),
                   f"mean relMSE against path − that noise (the reference's own noise {fmt(noise['relmse'])} "
                   f"included)")]
    s.values["noise"] = split


def ladder_plot(png, energies: dict, title: str):
    """The energy each rung adds (mean luminance), radiosity's iterations beside path's depths."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ks = np.arange(LADDER)
    for offset, (name, values) in zip((-0.2, 0.2), energies.items()):
        added = np.diff(np.concatenate([[0.0], values]))
        ax.bar(ks + offset, added, width=0.4, label=name)
    ax.set_xticks(ks, [f"k = {k}\n(depth:{k + 1})" for k in ks], fontsize=8)
    ax.set_ylabel("luminance the rung adds (image mean)", fontsize=9)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return figures.save(fig, png)


def _ladder(ctx, s: Section, spec) -> None:
    """Jacobi iteration k beside depth:k+1: light of at most k bounces, rung by rung."""
    q = ctx.quality
    spp = max(q.ladder_spp, RADIOSITY_SPP)       # the emitter rung is a few pixels at draft size: fewer is noisy
    rad = [ctx.render(spec, f"radiosity:iterations={k},tolerance=0,adaptive=0", spp) for k in range(LADDER)]
    path = [ctx.render(spec, f"depth:{k + 1}", spp) for k in range(LADDER)]
    ev = exposure_for(path[-1].image, 95.0)
    s.figures.append(Figure("radiosity-ladder", "Jacobi iteration k beside path with max_depth k+1", compare=False,
                            exposure=ev, slider={
                                "name": "bounces k", "values": [str(k) for k in range(LADDER)],
                                "rows": [{"label": "radiosity, k iterations",
                                          "srcs": [ctx.image(f"ladder-rad-{k}", r.image, ev) for k, r in enumerate(rad)]},
                                         {"label": f"path, max_depth k+1, {spp} spp",
                                          "srcs": [ctx.image(f"ladder-path-{k}", r.image, ev)
                                                   for k, r in enumerate(path)]}]}))
    png = ctx.path("ladder-energy.png")
    energies = {"radiosity": [float(metrics.luminance(r.image).mean()) for r in rad],
                "path": [float(metrics.luminance(r.image).mean()) for r in path]}
    s.figures.append(Figure("radiosity-ladder-energy", "The energy each rung adds", plot=ctx.rel(png),
                            plot_svg=ctx.rel(png.with_suffix(".svg")), compare=False))
    if ctx.dry:
        return
    ladder_plot(png, energies, f"{spec.label}: each bounce's light, two ways")
    gaps = [abs(r / p - 1) for r, p in zip(energies["radiosity"], energies["path"])]
    s.claims.append(claim(
        f"The two ladders agree rung by rung: Jacobi iteration k holds the light of at most k bounces, as path "
        f"with max_depth k+1 does (within {100 * LADDER_TOLERANCE:.0f} %: the mesh's discretisation and path's noise).",
        f"|radiosity_k / path_(k+1) − 1| < {LADDER_TOLERANCE:g} for k = 0 … {LADDER - 1}",
        {f"gap k={k}": g for k, g in enumerate(gaps)}, lambda v: max(v.values()) < LADDER_TOLERANCE))
    s.figures[-1].caption = s.claims[-1].sentence
    s.numbers += [(f"rung k = {k}", f"{fmt(a, 4)} | {fmt(b, 4)}",
                   f"radiosity | depth:{k + 1}; adds {fmt(a - (energies['radiosity'][k - 1] if k else 0.0), 3)} | "
                   f"{fmt(b - (energies['path'][k - 1] if k else 0.0), 3)}")
                  for k, (a, b) in enumerate(zip(energies["radiosity"], energies["path"]))]
    s.values["ladder"] = {**energies, "gaps": gaps}


def build(ctx) -> Section:
    s = Section("radiosity", "9b", "Radiosity: diffuse light as a system of patches", [
        "Radiosity cuts every surface into patches and assumes each is diffuse, so one number per patch — the "
        "light leaving it, B — says what it looks like from everywhere. The light leaving a patch is what it "
        "emits plus its albedo times what arrives from all the others: one linear equation per patch.",
        "The form factor F_ij is the share of the light leaving patch i that lands on patch j; solved once, the "
        "solution is viewed from any camera. What it cannot hold is anything that depends on the view: "
        "highlights, mirrors, glass."])
    s.formulas = [("the radiosity equation", svg(r"B_i = E_i + \rho_i \sum_j F_{ij}\,B_j")),
                  ("the form factor", svg(r"F_{ij} = \frac{1}{A_i}\int_{A_i}\int_{A_j} "
                                          r"\frac{\cos\theta_i\,\cos\theta_j}{\pi\,r^2}\,V\,dA_j\,dA_i")),
                  ("Jacobi: one bounce per iteration", svg(r"B^{(k+1)} = E + \rho\,F\,B^{(k)},\quad B^{(0)} = E"))]
    s.notes.append("In the picture: B_i is how bright patch i is (L = B/π on screen), E_i is what it emits (only the "
                   "ceiling light's patches), ρ_i its colour (the red wall's ρ is red), F_ij how much of patch j it "
                   "sees — θ_i, θ_j the angles between each patch's normal and the line between them, r its length, "
                   "A_i the area of patch i, and V is 1 where the two points see each other and 0 where a box is in "
                   "between (the box's shadow).")
    spec, reference, noise = _triptych(ctx, s)
    _mirror(ctx, s)
    _study(ctx, s, spec, reference)
    _noise(ctx, s, spec, reference, noise)
    _ladder(ctx, s, spec)
    if not ctx.dry:
        s.values["headline"] = (f"{spec.label}: radiosity relMSE {fmt(s.values['box']['relmse']['radiosity'])} "
                                f"against local's {fmt(s.values['box']['relmse']['local'])}")
    s.commands = [command("compare cornell-box --set material=mitsuba --methods local,radiosity,path"),
                  command("compare mirror-and-glass --set material=mitsuba --set light=area "
                          "--methods local,radiosity,path"),
                  command("compare cornell-box --set material=mitsuba --methods radiosity:patches=150,adaptive=0,"
                          "radiosity:patches=2400,adaptive=0,radiosity")]
    return s
