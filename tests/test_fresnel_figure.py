"""§3's Fresnel figure: the curves come from Mitsuba's mi.fresnel and agree with the analytic Fresnel equations,
and the claim holds on them (and would fail on a curve without total internal reflection)."""

import math

import numpy as np

from compare.lecture import fresnel_figure


def _analytic(theta_deg, n1, n2):
    """Unpolarized Fresnel reflectance from the textbook equations (1 where sin θ_t > 1)."""
    ti = math.radians(theta_deg)
    st = n1 / n2 * math.sin(ti)
    if st >= 1:
        return 1.0
    tt = math.asin(st)
    rs = (n1 * math.cos(ti) - n2 * math.cos(tt)) / (n1 * math.cos(ti) + n2 * math.cos(tt))
    rp = (n1 * math.cos(tt) - n2 * math.cos(ti)) / (n1 * math.cos(tt) + n2 * math.cos(ti))
    return 0.5 * (rs * rs + rp * rp)


def test_curves_match_the_fresnel_equations_and_show_tir():
    c = fresnel_figure.curves(1.5, count=91)
    for th, fe, fl in zip(c["theta"][:-1], c["entering"][:-1], c["leaving"][:-1]):
        assert abs(fe - _analytic(th, 1.0, 1.5)) < 1e-4
        assert abs(fl - _analytic(th, 1.5, 1.0)) < 1e-4
    assert abs(c["critical"] - 41.81) < 0.01
    assert np.all(c["leaving"][c["theta"] > 42] == 1.0) and c["leaving"][c["theta"] < 41].max() < 1


class _Ctx:
    def __init__(self, tmp):
        self.tmp = tmp

    def path(self, name):
        return self.tmp / name

    def measured(self, fn, dry=None):
        return fn()

    def rel(self, p):
        return str(p)


class _Section:
    def __init__(self):
        self.figures, self.claims, self.values = [], [], {}


def test_the_claim_holds_on_the_plot_and_fails_without_tir(tmp_path, monkeypatch):
    s = _Section()
    fresnel_figure.add(_Ctx(tmp_path), s)
    assert (tmp_path / "fresnel.png").stat().st_size > 1000
    c = s.claims[0]
    assert c.holds and "41.8°" in c.sentence and "4 %" in c.sentence
    no_tir = dict(c.values, **{"min F leaving beyond θ_c": 0.5})
    assert not c.predicate(no_tir)
