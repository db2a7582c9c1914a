"""The metrics' registry and the checks every metric shares: :class:`Undefined` (a NaN that says why),
:func:`check_pair` (the one image check at the metrics' public entry), :func:`check_epsilon` (the one check of
relMSE's ε), :class:`Metric` and :data:`METRICS`, filled by :func:`registered` in each family's module.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
from typing import Callable

import numpy as np

from local_shading.errors import InputError
from local_shading.params import parse_number

from ..image.pixels import as_image

__all__ = ["METRICS", "Metric", "RELMSE_EPSILON", "Undefined", "check_epsilon", "check_pair", "masked_mean", "registered"]

RELMSE_EPSILON = 0.01


class Undefined(float):
    """A metric value that does not exist for this pair: NaN, with the ``reason`` to show.

    It is a float (NaN), so tables, JSON (``"nan"``) and arithmetic treat it as any
    missing value; ``value.reason`` says why.

    Examples
    --------
    >>> value = Undefined("the reference is black")
    >>> math.isnan(value), value.reason
    (True, 'the reference is black')
    """

    reason: str

    def __new__(cls, reason: str):
        value = super().__new__(cls, math.nan)
        value.reason = reason
        return value

    def __reduce__(self):          # pickles (process pools) with its reason
        return (Undefined, (self.reason,))

    def __repr__(self) -> str:
        return f"Undefined({self.reason!r})"

    __str__ = float.__repr__


def check_pair(reference, test, mask=None):
    """Validate an image pair (and mask); returns float32 reference, test and a boolean mask or None.

    Raises :class:`~local_shading.errors.InputError` with one line for images of
    different sizes, empty images, NaN, infinite or negative pixels, and a mask of
    another size or that selects no pixel.
    """
    ref = as_image(reference, "reference")
    tst = as_image(test, "test")
    if ref.shape != tst.shape:
        raise InputError(f"image sizes differ: reference is {ref.shape[1]}x{ref.shape[0]}, "
                         f"test is {tst.shape[1]}x{tst.shape[0]}")
    if ref.size == 0:
        raise InputError(f"the images are empty ({ref.shape[1]}x{ref.shape[0]} pixels)")
    if mask is not None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != ref.shape[:2]:
            raise InputError(f"mask is {mask.shape[::-1]}, images are {ref.shape[1]}x{ref.shape[0]}")
        if not mask.any():
            raise InputError("mask selects no pixel")
    return ref, tst, mask


def check_epsilon(value, what: str = "epsilon of relMSE and MAPE") -> float:
    """ε of relMSE and MAPE (the guard of their denominators): a positive finite number, given as a
    number or as text (a command line's); anything else is one :class:`InputError` naming ``what``.
    The one check of ε: the command line, ``lightgap compare``, research reports and sweeps use it.

    Examples
    --------
    >>> check_epsilon("0.1", "--epsilon")
    0.1
    >>> check_epsilon(0, "--epsilon")
    Traceback (most recent call last):
    ...
    local_shading.errors.InputError: --epsilon must be positive, got 0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, str)):
        raise InputError(f"{what} must be a positive number, got {value!r}")
    number = parse_number(value, what)
    if not number > 0:
        raise InputError(f"{what} must be positive, got {value!r}")
    return float(number)


def masked_mean(per_pixel: np.ndarray, mask) -> float:
    """Mean of an HxW or HxWxC map over all pixels (and channels), or over ``mask``."""
    values = per_pixel if mask is None else per_pixel[mask]
    return float(np.mean(values, dtype=np.float64))


@dataclasses.dataclass(frozen=True)
class Metric:
    name: str
    function: Callable[..., float]     # the public metric: checks its inputs, then measures
    better: str                        # "lower" or "higher"
    unit: str                          # "" for unitless
    summary: str
    unchecked: Callable[..., float]    # the same on inputs already checked by check_pair

    def options(self) -> tuple[str, ...]:
        """The keyword options this metric takes (besides reference, test, mask)."""
        names = inspect.signature(self.unchecked).parameters
        return tuple(n for n in names if n not in ("reference", "test", "mask"))


METRICS: dict[str, Metric] = {}


def registered(better: str, unit: str, summary: str):
    """Register a metric written on checked inputs; returns its public, checking form.

    The unit is written here only: it replaces ``{unit}`` in the docstring."""
    def register(unchecked):
        @functools.wraps(unchecked)
        def metric(reference, test, mask=None, **options):
            reference, test, mask = check_pair(reference, test, mask)
            if "epsilon" in options:
                options["epsilon"] = check_epsilon(options["epsilon"])
            return unchecked(reference, test, mask, **options)
        metric.__doc__ = unchecked.__doc__.replace("{unit}", unit or "unitless")
        METRICS[unchecked.__name__] = Metric(unchecked.__name__, metric, better, unit, summary, unchecked)
        return metric
    return register


