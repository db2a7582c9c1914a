r"""Image metrics: one function per metric, numpy in, a float out.

Every metric has the signature ``metric(reference, test, mask=None, **options)``:

- ``reference``, ``test``: float32 HxWx3 linear RGB radiance (checked once, at the
  public entry: same shape, not empty, finite, non-negative — NaN never averages
  silently);
- ``mask``: optional HxW boolean array; the metric is then computed over those
  pixels only (a per-region metric);
- ``options``: keywords of that metric only (``epsilon`` of relMSE and MAPE, ``mode``
  and ``exposures`` of FLIP); :func:`compute` hands each metric the options its
  signature names, as colour-science's ``filter_kwargs`` does;
- returns a Python float, in the unit the metric is registered with — the one place
  a unit is written: it appears in the metric's docstring (Returns) and in
  ``METRICS[name].unit``. A metric that has no value for a pair (FLIP or missing
  energy against a black reference) returns :class:`Undefined`, a NaN that says why,
  so that every other metric of the pair is still reported.

Metrics on *display* values (PSNR, SSIM, FLIP-LDR, ΔE2000) first clip to [0, 1] and
(all but ΔE2000) apply the sRGB OETF, as a viewer would: :func:`compare.image.io.srgb`,
computed here in float32 (:func:`display_srgb`, equal to it to 3e-7).
Metrics on *radiance* (MSE, RMSE, MAE, relMSE, MAPE, SMAPE, FLIP-HDR, missing
energy) use the linear values; "radiance" is the unit of the images' pixel values.

:func:`compute` evaluates each metric through :func:`memo.evaluate`: inside :func:`memo.remembering` a
result computed before (same pixels, options and code) is read back from disk instead.

:func:`compute` derives what several metrics need (the sRGB encoding of each image,
its CIE L*a*b*) once per pair and shares it; a metric called alone derives its own; inside
:func:`sharing` every compute() shares them (a reference measured against many tests).

:data:`METRICS` is the registry; :func:`compute` evaluates several at once.

Examples
--------
>>> import numpy as np
>>> reference = np.full((8, 8, 3), 0.5, dtype=np.float32)
>>> test = np.full((8, 8, 3), 0.4, dtype=np.float32)
>>> values = compute(reference, test, ["mse", "missing_energy"])
>>> {name: round(value, 4) for name, value in values.items()}
{'mse': 0.01, 'missing_energy': 0.2}
>>> METRICS["mse"].unit
'radiance²'
"""

from __future__ import annotations

from local_shading.errors import InputError

from ..image.pixels import luminance
from . import memo
from .flip import (FLIP_DARK_MEDIAN, MAX_FLIP_EXPOSURES, FlipExposures, flip, flip_after_display, flip_exposures,
                   flip_ldr, flip_map)
from .perceptual import SSIM_WINDOW, delta_e2000, delta_e2000_map, psnr, ssim, ssim_map
from .radiance import mae, mape, missing_energy, missing_reflected, mse, relmse, rmse, smape
from .registry import METRICS, RELMSE_EPSILON, Metric, Undefined, check_epsilon, check_pair, registered
from .shared import SRGB_LINEAR_LIMIT, display_srgb, sharing

__all__ = ["DEFAULT_METRICS", "FLIP_DARK_MEDIAN", "FlipExposures", "MAX_FLIP_EXPOSURES", "METRICS", "Metric",
           "RELMSE_EPSILON", "SRGB_LINEAR_LIMIT", "SSIM_WINDOW", "Undefined", "check_epsilon", "check_pair", "compute",
           "delta_e2000", "delta_e2000_map", "display_srgb", "filter_options", "flip", "flip_after_display",
           "flip_exposures", "flip_ldr", "flip_map", "luminance", "mae", "mape", "memo", "missing_energy", "missing_reflected", "mse",
           "parse_names",
           "psnr", "relmse", "rmse", "sharing", "smape", "ssim", "ssim_map"]

# the registry's order (``all``, the tables' columns): as the metrics were always listed
ORDER = ("mse", "rmse", "mae", "relmse", "mape", "smape", "psnr", "ssim", "flip", "flip_ldr", "delta_e2000",
         "missing_energy", "missing_reflected")
for _name in ORDER:
    METRICS[_name] = METRICS.pop(_name)
del _name


DEFAULT_METRICS = ("mse", "relmse", "psnr", "ssim", "flip", "delta_e2000", "missing_energy")


def parse_names(names) -> list[str]:
    """Metric names from a list or a comma-separated string; ``all`` means every metric.

    Examples
    --------
    >>> parse_names("mse, flip")
    ['mse', 'flip']
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = list(names)
    if names == ["all"]:
        return list(METRICS)
    unknown = [n for n in names if n not in METRICS]
    if unknown:
        raise InputError(f"unknown metric {', '.join(unknown)} (valid: {', '.join(METRICS)}, all)")
    if not names:
        raise InputError("no metric named")
    return names


def filter_options(metric: Metric, options: dict) -> dict:
    """The subset of ``options`` that ``metric``'s signature names (colour's ``filter_kwargs``).

    Examples
    --------
    >>> filter_options(METRICS["relmse"], {"epsilon": 0.1, "exposures": None})
    {'epsilon': 0.1}
    >>> filter_options(METRICS["mse"], {"epsilon": 0.1})
    {}
    """
    accepted = metric.options()
    return {k: v for k, v in options.items() if k in accepted}


def compute(reference, test, names=DEFAULT_METRICS, mask=None, return_maps: bool = False,
            **options):
    """Evaluate the named metrics on one pair; returns {name: value} in the order asked.

    The pair is checked once; each metric gets the ``options`` its signature names
    (:func:`filter_options`): ``epsilon`` reaches relMSE and MAPE, ``exposures`` FLIP.
    An option no metric takes is refused.

    Parameters
    ----------
    reference, test : array_like
        HxWx3 linear RGB images.
    names : str or sequence of str, optional
        Metric names, a comma-separated string, or ``"all"`` (default: DEFAULT_METRICS).
    mask : array_like of bool, optional
        HxW: the pixels every metric averages over.
    return_maps : bool, optional
        Also return the per-pixel maps the metrics computed on the way ({"flip": map}
        when ``flip`` is asked for), so that a caller drawing them does not compute
        them again.
    **options
        Keyword options of the metrics, e.g. ``epsilon=0.01``.

    Returns
    -------
    dict or (dict, dict)
        {name: value} in each metric's unit (``METRICS[name].unit``); with
        ``return_maps``, also {name: HxW map or None}.

    Examples
    --------
    >>> import numpy as np
    >>> r = np.full((8, 8, 3), 0.5, dtype=np.float32)
    >>> values, maps = compute(r, r * 0.5, ["relmse", "flip"], epsilon=0.25, return_maps=True)
    >>> round(values["relmse"], 4), maps["flip"].shape
    (0.125, (8, 8))
    """
    reference, test, mask = check_pair(reference, test, mask)
    chosen = [METRICS[name] for name in parse_names(names)]
    known = {option for metric in METRICS.values() for option in metric.options()} - {"return_map"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise InputError(f"unknown metric option {', '.join(unknown)} (valid: {', '.join(sorted(known))})")
    if "epsilon" in options:
        options["epsilon"] = check_epsilon(options["epsilon"])
    values, maps = {}, {}
    with sharing():
        for metric in chosen:
            own = filter_options(metric, options)
            if return_maps and "return_map" in metric.options():
                values[metric.name], maps[metric.name] = memo.evaluate(metric, reference, test, mask, own, True)
            else:
                values[metric.name] = memo.evaluate(metric, reference, test, mask, own, False)
    return (values, maps) if return_maps else values
