r"""The gap, path by path: which light path classes a method renders, and its missing light split by class.

The reference's light is split into classes by the integrator ``lightpaths``
(:mod:`global_shading.lightpaths.classes`; by default six that partition all light), rendered
with the reference's policy — two independent halves of ``ref_spp / 2`` samples at the
reference's seeds (:func:`compare.engine.reference.reference_seeds`) — so that, being path's
estimator draw for draw, its classes sum to the path-traced reference.

**How much of each class a method renders.** A method's image M is modelled as a mix of the
class images C_c (pixels × channels as observations)::

    M = Σ_c e_c C_c + r

and e_c, the fraction of class c the method renders, is estimated by instrumental variables:
the regressors are the class images of half A, the instruments those of half B (independent
noise, so the reference's own noise does not pull e_c towards 0, as it would in least squares),
with standard errors robust to heteroscedasticity and clustered by pixel (White's, with a pixel's three
channels one draw: they share its samples). A class that is not in the scene (its light below
:data:`ABSENT` of the image's) is left out of the fit.

The observations are weighted by one over the luminance of half B (the instruments' half), box-blurred
(:data:`BLUR`) so that a weight hardly follows the noise of the pixel it weights, plus a floor: relative
errors, as relMSE's, so that the lamps' few bright pixels do not decide every e_c. Weights from both
halves would follow half A's noise too, and a weight that is smaller where the regressors' noise is
positive biases e_c (measured: +1.1 % on a synthetic two-class room, 5.6 standard errors over 200 draws;
+0.5 % on indirect-room's indirect light); weights from half B are independent of half A and of the
method's image, so the fit stays consistent. Without the clustering by pixel the standard errors were
~1.6× too small (the same 200 draws), and converging methods' e_c looked several standard errors from 1.

**The verdict** on class c, two-sided z-tests at α = :data:`ALPHA` each, with a margin of
:data:`TOLERANCE` (a method that computes a class approximately — radiosity's patches — still
renders it): ``renders`` when |e_c − 1| ≤ TOLERANCE is not rejected and |e_c| ≤ TOLERANCE is;
``misses`` when the reverse;
``partly`` when both are rejected (it renders some of it, e.g. Whitted the mirrors' direct light
but not their indirect); ``too little to tell`` when neither is.

**Missing light by class.** With s_c = ΣY(C_c) / ΣY(reference) (Y the luminance, the reference
the path-traced one, as the missing-energy metric sums it)::

    missing = 1 − ΣY(M)/ΣY(ref) = Σ_c s_c (1 − ê_c) + other

where ê_c is 1 for a class the method renders, 0 for one it misses, else e_c clipped to [0, 1].
``other`` is what the classes do not account for; when the model holds it is noise, and its
standard error σ (the pixels' half differences of the two references' difference — zero when
the class reference is path's very draws —, the residuals r = M − Σ ê_c C_c summed in
quadrature, and s_c × the standard error of each ê_c that was fitted) is stated beside it:
the parts add up to the missing light within ± z σ (z for α = :data:`ALPHA`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from local_shading.errors import InputError

from ..engine import methods as methods_mod
from ..engine.reference import Reference, check_ref_spp, reference_seeds
from ..engine.render import SceneSpec
from ..engine.store import Store
from ..image.pixels import luminance

__all__ = ["ABSENT", "ALPHA", "BLUR", "ClassReference", "class_method", "class_reference", "DEFINITION",
           "explained", "Explained", "parse", "rendered_table", "sentence", "split_missing", "Split", "study",
           "TOLERANCE", "WEIGHT_FLOOR", "Z"]

ALPHA = 0.01                 # each test's two-sided false-alarm rate
Z = 2.5758293035489004       # the standard normal's 1 − α/2 quantile
WEIGHT_FLOOR = 0.1           # the weights' floor, a fraction of the mean pixel value
BLUR = 2                     # the weights' box radius, pixels: noise in a weight biases the fit
TOLERANCE = 0.05             # |e_c − 1| (or |e_c|) this small counts as all (none) of the class
ABSENT = 1e-4                # a class with less than this share of the light is not in the scene
DEFINITION = ("missing = Σ_c share_c × (1 − e_c) + other; share_c = ΣY(class c of the lightpaths reference) / "
              "ΣY(path reference); e_c = the fraction of class c the method renders (instrumental-variable fit "
              "of its image on the class images of the reference's two halves); other = what the classes do not "
              f"explain, stated with ± z σ (z = {Z:.3g}, two-sided α = {ALPHA})")


@dataclasses.dataclass
class ClassReference:
    """The reference's light split by class: the mean of two halves and the halves themselves."""
    classes: tuple                    # LightClass, in order
    image: np.ndarray                 # the lightpaths beauty image, mean of the halves
    mean: dict                        # name -> H×W×3 class image (mean of the halves)
    half_a: dict
    half_b: dict
    spp: int
    seconds: float

    def shares(self, reference_image) -> dict:
        """{name: ΣY(class) / ΣY(reference_image)}."""
        total = float(luminance(reference_image).sum())
        return {n: (float(luminance(c).sum()) / total if total > 0 else float("nan")) for n, c in self.mean.items()}



def _classes():
    """global_shading.lightpaths.classes, imported on first use: importing global_shading registers its
    plugins (radiosity's brings scipy.sparse), which `lightgap --help` and `compare` without --classes
    must not pay for."""
    from global_shading.lightpaths import classes   # late: see the docstring
    return classes


def class_method(classes=None, reference_method=None):
    """The ``lightpaths`` method that splits the reference: the classes (None: the default six), and the
    reference's depths."""
    classes = _classes().DEFAULT if classes is None else classes
    options = {} if tuple(classes) == _classes().DEFAULT else {"classes": _classes().format_classes(classes)}
    if reference_method is not None:
        options.update({k: v for k, v in reference_method.options if k in ("max_depth", "rr_depth")})
    return methods_mod.parse({"name": "lightpaths", **options})


def class_reference(store: Store | None, spec: SceneSpec, ref_spp: int, seed: int, classes=None,
                    reference_method=None, render=None) -> ClassReference:
    """``lightpaths`` with the reference's policy: two halves of ``ref_spp/2`` at the reference's seeds,
    rendered through ``store`` or by ``render(spec, method, spp, seed)`` (the lecture's context)."""
    classes = _classes().DEFAULT if classes is None else classes
    half = check_ref_spp(ref_spp) // 2
    method = class_method(classes, reference_method)
    render = render or store.render
    renders = [render(spec, method, half, s) for s in reference_seeds(seed)]
    halves = [_classes().class_images(r.aovs, classes) for r in renders]
    mean = {n: ((halves[0][n].astype(np.float64) + halves[1][n]) / 2).astype(np.float32) for n in halves[0]}
    image = ((renders[0].image.astype(np.float64) + renders[1].image) / 2).astype(np.float32)
    return ClassReference(tuple(classes), image, mean, halves[0], halves[1], ref_spp,
                          renders[0].seconds + renders[1].seconds)


@dataclasses.dataclass
class Explained:
    """How much of each class one image renders: e_c ± its standard error, and the verdict."""
    fraction: dict          # name -> e_c (NaN for a class not in the scene)
    error: dict             # name -> its standard error
    verdict: dict           # name -> renders | misses | partly | too little to tell | not in the scene
    residual: np.ndarray    # M − Σ e_c C_c (H×W×3, mean class images)

    def as_dict(self) -> dict:
        return {"fraction": self.fraction, "error": self.error, "verdict": self.verdict}


def _blurred(y: np.ndarray, radius: int = BLUR) -> np.ndarray:
    """A (2 radius + 1)² box mean (edges clamped): weights that hardly follow one pixel's noise."""
    padded = np.pad(y, radius, mode="edge")
    out = np.zeros_like(y)
    for dy in range(2 * radius + 1):
        for dx in range(2 * radius + 1):
            out += padded[dy:dy + y.shape[0], dx:dx + y.shape[1]]
    return out / (2 * radius + 1) ** 2


def _verdict(e: float, se: float) -> str:
    one, zero = abs(e - 1.0) <= TOLERANCE + Z * se, abs(e) <= TOLERANCE + Z * se
    if one and not zero:
        return "renders"
    if zero and not one:
        return "misses"
    return "too little to tell" if one else "partly"


def explained(ref: ClassReference, image: np.ndarray) -> Explained:
    """e_c for ``image`` (see the module doc): IV fit on the halves, weights from the instruments' half, standard
    errors robust to heteroscedasticity and to the three channels of a pixel sharing its samples."""
    names = [c.name for c in ref.classes]
    whole = float(np.abs(ref.image).sum()) or 1.0
    present = [n for n in names if float(np.abs(ref.mean[n]).sum()) > ABSENT * whole]
    y = np.asarray(image, np.float64).reshape(-1)
    x = np.stack([ref.half_a[n].reshape(-1) for n in present], axis=1).astype(np.float64)
    z = np.stack([ref.half_b[n].reshape(-1) for n in present], axis=1).astype(np.float64)
    # relative weights (as relMSE's): the lamps' few bright pixels would otherwise decide every e_c. They come
    # from half B alone, the instruments' half: weights that followed half A's noise (the regressors') would
    # correlate with it and bias e_c (upwards, by ~1 % on a room whose light is mostly indirect)
    instruments = sum(np.asarray(ref.half_b[n], np.float64) for n in names)
    scale = np.repeat(_blurred(luminance(np.abs(instruments)))[..., None], 3, axis=2).reshape(-1)
    w = 1.0 / (scale + WEIGHT_FLOOR * float(scale.mean()) + 1e-30)
    y, x, z = y * w, x * w[:, None], z * w[:, None]
    zx_inv = np.linalg.pinv(z.T @ x)
    e = zx_inv @ (z.T @ y)
    r = y - x @ e
    # the sandwich's meat summed per pixel: a pixel's R, G and B come from the same paths (one cluster)
    scores = (z * r[:, None]).reshape(-1, 3, len(present)).sum(axis=1)
    cov = zx_inv @ (scores.T @ scores) @ zx_inv.T
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    fraction = {n: float("nan") for n in names}
    error = dict(fraction)
    verdict = {n: "not in the scene" for n in names}
    for n, value, s in zip(present, e, se):
        fraction[n], error[n], verdict[n] = float(value), float(s), _verdict(float(value), float(s))
    model = sum(fraction[n] * ref.mean[n].astype(np.float64) for n in present) if present else 0.0
    return Explained(fraction, error, verdict, np.asarray(image, np.float64) - model)


@dataclasses.dataclass
class Split:
    """A method's missing light as the sum of its classes' parts and the rest, with its noise."""
    method: str
    missing: float          # 1 − ΣY(M)/ΣY(ref), the missing-energy metric
    shares: dict            # name -> s_c
    parts: dict             # name -> s_c (1 − e_c) (0 for a class not in the scene)
    other: float            # missing − Σ parts
    sigma: float            # the standard error of ``other`` when the model holds
    explained: Explained

    @property
    def adds_up(self) -> bool:
        """The parts add up to the missing light within ± z σ."""
        return abs(self.other) <= Z * self.sigma

    def as_dict(self) -> dict:
        return {"method": self.method, "missing": self.missing, "parts": self.parts, "other": self.other,
                "plus_minus": Z * self.sigma, "adds_up": self.adds_up, **self.explained.as_dict()}


def _total_variance(a, b) -> float:
    """Var of ΣY of the mean of two independent halves, from the pixels' half differences."""
    d = luminance(np.asarray(a, np.float64) - b)
    return float((d ** 2).sum() / 4.0)


SNAPPED = {"renders": 1.0, "misses": 0.0, "not in the scene": 1.0}


def split_missing(label: str, ref: ClassReference, reference: Reference, image: np.ndarray) -> Split:
    """``image``'s missing light (against the path-traced ``reference``) split by class: a class the
    method renders counts e_c = 1, one it misses e_c = 0 (the verdicts), any other its fitted e_c
    clipped to [0, 1], whose standard error then adds to σ."""
    fit = explained(ref, image)
    total = float(luminance(reference.image).sum())
    shares = ref.shares(reference.image)
    fitted = [n for n in shares if fit.verdict[n] not in SNAPPED]
    used = {n: SNAPPED.get(fit.verdict[n], min(max(fit.fraction[n], 0.0), 1.0)) for n in shares}
    parts = {n: shares[n] * (1.0 - used[n]) for n in shares}
    missing = 1.0 - float(luminance(image).sum()) / total
    residual = np.asarray(image, np.float64) - sum(used[n] * ref.mean[n].astype(np.float64) for n in shares)
    # other = (ΣY(ref) − ΣY(Σ C_c) − ΣY(r)) / ΣY(ref): the two references' difference (0 when they are
    # path's very draws) and the residual's sum (pixels independent: Σ Y(r)², an upper bound)
    difference_a = np.asarray(reference.half_a, np.float64) - sum(ref.half_a.values())
    difference_b = np.asarray(reference.half_b, np.float64) - sum(ref.half_b.values())
    variance = (_total_variance(difference_a, difference_b) + float((luminance(residual) ** 2).sum())) / total ** 2
    variance += sum((shares[n] * min(fit.error[n], 1.0)) ** 2 for n in fitted)
    return Split(label, missing, shares, parts, missing - sum(parts.values()), math.sqrt(variance), fit)


def sentence(split: Split, classes=None, floor: float = 0.0005) -> str:
    """'local misses X % = a % indirect + … + o % not explained (± p % noise)': the parts of at least
    ``floor``, largest first."""
    terms = [(v, n) for n, v in sorted(split.parts.items(), key=lambda kv: -abs(kv[1])) if abs(v) >= floor]
    terms.append((split.other, "not explained by the classes"))
    text = f"{split.method} misses {100 * split.missing:.1f} % ="
    for i, (value, name) in enumerate(terms):
        sign = (" −" if value < 0 else " ") if i == 0 else (" − " if value < 0 else " + ")
        text += f"{sign}{100 * abs(value):.1f} % {name}"
    noise = 100 * Z * split.sigma
    return text + f" (± {noise:.1f} % noise)" if noise >= 0.1 else text + f" (± {noise:.2g} % noise)"


def rendered_table(store: Store, spec: SceneSpec, methods, spp: int, ref_spp: int, seed: int = 0,
                   classes=None) -> dict:
    """{method label: Explained} for each method on ``spec`` against the class reference."""
    ref = class_reference(store, spec, ref_spp, seed, classes)
    table = {}
    for method in methods_mod.parse_list(methods):
        table[method.label] = explained(ref, store.render(spec, method, spp, seed).image)
    return table


def parse(classes) -> tuple:
    """The classes a comparison splits by: True or ``"default"`` -> the six default ones; text as
    ``lightpaths:classes=`` takes it; a sequence of :class:`LightClass`. They must partition all
    light (else the parts could not add up to the whole): refused otherwise, naming a path."""
    if classes is True:
        return _classes().DEFAULT
    if isinstance(classes, (list, tuple)) and all(isinstance(c, _classes().LightClass) for c in classes):
        chosen = tuple(classes)
    else:
        chosen = _classes().parse_classes(classes)
    language = _classes()
    failures = language.partition_failures([language.compile_expression(c.expression) for c in chosen], limit=1)
    if failures:
        path, count = failures[0]
        raise InputError(f"--classes: the classes must partition all light, but the path {path} is in {count} "
                         f"of them")
    return chosen


def study(store: Store, p, ref: Reference, renders: dict) -> dict:
    """The split of a comparison (``p`` its plan): the reference's class shares and, per method of the
    plan, its missing light by class and which classes it renders (JSON-ready)."""
    depth_method = p.ref_method if p.ref_method is not None and p.ref_method.name in ("path", "depth") else None
    cref = class_reference(store, p.spec, p.ref_spp, p.seed, p.classes, depth_method)
    shares = cref.shares(ref.image)
    splits = [split_missing(m.label, cref, ref, renders[m.label].image) for m in p.methods]
    return {"definition": DEFINITION, "alpha": ALPHA, "tolerance": TOLERANCE,
            "reference": {"method": class_method(p.classes, depth_method).label, "spp": cref.spp,
                          "seconds": cref.seconds},
            "classes": [{"name": c.name, "title": c.title, "expression": c.expression, "share": shares[c.name]}
                        for c in p.classes],
            "methods": [{**s.as_dict(), "sentence": sentence(s, p.classes)} for s in splits]}


def text_lines(split: dict) -> list[str]:
    """A comparison's split (:func:`study`) as the lines the compare table prints below itself."""
    ref = split["reference"]
    shares = "  ".join(f"{c['name']} {100 * c['share']:.1f} %" for c in split["classes"])
    lines = [f"light path classes ({ref['method']}, {ref['spp']} spp): {shares}"]
    for m in split["methods"]:
        verdicts = ", ".join(f"{n} {v}" for n, v in m["verdict"].items() if v != "not in the scene")
        lines += [m["sentence"], f"  {m['method']}, class by class: {verdicts}"]
    lines.append(f"definition: {split['definition']}; a class is rendered when |e_c − 1| ≤ {split['tolerance']:g} "
                 f"is not rejected and |e_c| ≤ {split['tolerance']:g} is (z-tests, α = {split['alpha']:g} each)")
    return lines
