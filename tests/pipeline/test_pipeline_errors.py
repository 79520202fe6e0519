"""Typed errors naming the argument (issues 14.5, 16.5), for the design steps of the pipeline."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from dvsc import pipeline as P
from dvsc.errors import InfeasibleError, InputError


@pytest.fixture(scope="module")
def di():
    p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    return p, P.design_target(p, G="input", Q=1e4)


@pytest.mark.parametrize("kw, match", [
    ({"method": "lqg"}, "method"), ({"method": "crossover"}, "crossover"), ({"crossover": 10.0}, "crossover"),
    ({"G": "output"}, "G"), ({"G": [[1.0]]}, "G has 1 rows"), ({"Q": "big"}, "Q"), ({"R": 0}, "R"),
    ({"omega": None, "Q": [[1.0, 0.0]]}, "Q"),
])
def test_target_arguments(di, kw, match):
    with pytest.raises(InputError, match=match):
        P.design_target(di[0], **kw)


def test_unreachable_crossover_is_infeasible(di):
    with pytest.raises(InfeasibleError, match="crossover"):
        P.design_target(di[0], method="crossover", crossover=1e7, G="input")


@pytest.mark.parametrize("kw, match", [
    ({"method": "sliding"}, "method"), ({"method": "qltr"}, "rhos"), ({"method": "lqr"}, "Qd"),
    ({"method": "placement"}, "poles"), ({"method": "lqr", "Qd": [1.0, 2.0, 3.0]}, "Qd"),
    ({"method": "placement", "poles": [0.1, 0.2, 0.3]}, "poles"),
    ({"method": "placement", "poles": [0.1], "domain": "w"}, "domain"),
])
def test_hyperplane_arguments(di, kw, match):
    p, t = di
    with pytest.raises(InputError, match=match):
        P.design_hyperplanes(p, t.H, -0.5, **kw)


def test_other_steps(di):
    p, t = di
    with pytest.raises(InputError, match="unknown DVSC quantity"):
        P.dvsc_parameters(alpha=-0.5, dt=1e-3, width=1e-3)
    with pytest.raises(InputError, match="design must have F and G"):
        P.analyse_hyperplane(p, t, SimpleNamespace(F=[[1.0, 1.0]]), -0.5)
    with pytest.raises(InputError, match="w_min"):
        P.frequency_grid(1e-3, w_min=10.0, w_max=1.0)
    with pytest.raises(InputError, match="points"):
        P.frequency_grid(1e-3, points=1)


def test_placement_and_lqr_designs(di):
    p, t = di
    (pl,) = P.design_hyperplanes(p, t.H, -0.5, method="placement", poles=[0.0])
    (lq,) = P.design_hyperplanes(p, t.H, -0.5, method="lqr", Qd=[1.0, 0.0])
    for d in (pl, lq):
        a = P.analyse_hyperplane(p, t, d, -0.5)
        assert a.rho is None and a.closed_loop_stable
