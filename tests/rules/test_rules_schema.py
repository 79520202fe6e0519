"""The ``[rules]`` / ``[optimize]`` sections: validation, defaults equal to the pipeline's, kwargs that bind."""

from __future__ import annotations

import inspect

import pytest
from pydantic import TypeAdapter, ValidationError

from dvsc.pipeline import optimize, optimize_eval, rules, rules_design, rules_integral
from dvsc.pipeline.lqg import lqg_search
from dvsc.project.schema_rules import RULES_DEFAULTS, OptimizeSpec, RulesSpec


def test_defaults_are_the_pipeline_constants():
    f = optimize_eval.DEFAULT_FLOORS
    assert RULES_DEFAULTS["alpha"] == rules_design.DEFAULT_ALPHA == rules_design.AUTO_ALPHAS[0]
    assert RulesSpec().alpha == "auto" == inspect.signature(rules_design.auto_design).parameters["alpha"].default
    assert (RULES_DEFAULTS["rho_min"], RULES_DEFAULTS["rho_max"]) == rules_design.DEFAULT_RHO_RANGE
    assert RULES_DEFAULTS["layer_sigmas"] == rules.DEFAULT_LAYER_SIGMAS
    assert RULES_DEFAULTS["integrator_ratio"] == rules_integral.DEFAULT_INTEGRATOR_RATIO
    assert (RULES_DEFAULTS["gain_margin_db"], RULES_DEFAULTS["phase_margin_deg"],
            RULES_DEFAULTS["peak_sensitivity_db"]) == (f.gain_margin_db, f.phase_margin_deg, f.peak_sensitivity_db)
    assert RULES_DEFAULTS["optimize_alpha"] == optimize.DEFAULT_ALPHAS
    assert RULES_DEFAULTS["optimize_rho"] == optimize.DEFAULT_RHOS
    assert RULES_DEFAULTS["lqg_rho"] == optimize.DEFAULT_LQG_RHOS
    assert lqg_search  # imported: the LQG comparison the section switches on


def test_kwargs_bind_to_the_pipeline_functions():
    inspect.signature(rules_design.auto_design).bind(None, None, **RulesSpec().auto_design_kwargs())
    inspect.signature(rules_design.auto_design).bind(None, None, **RulesSpec(layer_probability=0.999)
                                                     .auto_design_kwargs())
    inspect.signature(optimize.pes_search).bind(None, None, **OptimizeSpec().pes_search_kwargs())


@pytest.mark.parametrize("bad", [{"alpha": 0.2}, {"alpha": -1.0}, {"alpha": "best"}, {"phi": -1e-3}, {"phi": "automatic"},
                                 {"layer_sigmas": 0.0}, {"layer_probability": 1.0}, {"integrator_ratio": 1.0},
                                 {"rule": "largest"}, {"rho_min": 1e4, "rho_max": 1.0}, {"refine": 60},
                                 {"layer_sigmas": 4.0, "layer_probability": 0.99}, {"alpha": "-0.9"},
                                 {"family": "yes"}, {"unknown": 1}])
def test_rules_section_refuses_bad_values(bad):
    with pytest.raises(ValidationError):  # as the file parser validates a section: from its TOML table
        TypeAdapter(RulesSpec).validate_python(bad)


@pytest.mark.parametrize("bad", [{"alpha": ()}, {"alpha": (-0.5, 0.1)}, {"rho": (0.0,)}, {"over": "best"},
                                 {"forms": ("delayed",)}, {"q_scale": (), "crossover": ()},
                                 {"alpha": tuple(-0.01 * (k + 1) for k in range(90)),
                                  "rho": tuple(10.0**k for k in range(12))}])
def test_optimize_section_refuses_bad_values(bad):
    with pytest.raises(ValidationError):
        TypeAdapter(OptimizeSpec).validate_python(bad)


def test_a_valid_table_parses():
    r = TypeAdapter(RulesSpec).validate_python({"phi": "auto", "layer_probability": 0.9999, "family": False})
    assert r.phi == "auto" and r.auto_design_kwargs()["probability"] == 0.9999
    o = TypeAdapter(OptimizeSpec).validate_python({"alpha": [-0.9, -0.5], "forms": ["prediction", "current"]})
    assert o.pes_search_kwargs()["forms"] == ("prediction", "current")
