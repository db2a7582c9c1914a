"""The 24 patches of the ColorChecker: lightgap's names and colour-science's keys for them.

A scene lists and validates its ``surface`` values from this table without importing
colour-science (about 1.5 s); colour is imported only when a patch's spectrum is built
(:func:`mitsuba_scenes.spectra.reflectance`). The names are colour-science's keys of
``SDS_COLOURCHECKERS["ColorChecker N Ohta"]`` with the bracketed density dropped, spaces as
hyphens and dots removed (``"neutral 6.5 (.44 D)"`` is ``neutral-65``); a test checks this table
against colour-science, key for key and in its order (the chart's, row by row).
"""

__all__ = ["CHECKER", "PATCHES"]

CHECKER = "ColorChecker N Ohta"

# lightgap's name -> colour-science's key, in the chart's order
PATCHES = {
    "dark-skin": "dark skin", "light-skin": "light skin", "blue-sky": "blue sky", "foliage": "foliage",
    "blue-flower": "blue flower", "bluish-green": "bluish green",
    "orange": "orange", "purplish-blue": "purplish blue", "moderate-red": "moderate red", "purple": "purple",
    "yellow-green": "yellow green", "orange-yellow": "orange yellow",
    "blue": "blue", "green": "green", "red": "red", "yellow": "yellow", "magenta": "magenta", "cyan": "cyan",
    "white-95": "white 9.5 (.05 D)", "neutral-8": "neutral 8 (.23 D)", "neutral-65": "neutral 6.5 (.44 D)",
    "neutral-5": "neutral 5 (.70 D)", "neutral-35": "neutral 3.5 (1.05 D)", "black-2": "black 2 (1.5 D)",
}
