"""A law added in a file of its own, with its registry entry and no edit anywhere else, is a law
of every layer: a scenario file names it, ``tethersim info`` lists it, a result's provenance
records it, the integrator's length scale covers its lengths, and it runs on both engines.

This module is that file: :class:`SpringTension` imports only the base class (and the unit
declaration of its fields); the fixture ``registered`` is its registry entry
(``register_law``), undone after each test (``unregister_law``) so that no other test sees it.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
from typer.testing import CliRunner

from control.test_registry import M_STAR, OMEGA, ORBIT, OUTPUT_STEP, PARAMS, TOLERANCE, accumulated_error, state_scales
from tethersim import cli
from tethersim.control.base import AttitudeControl, LawContext, TensionLaw
from tethersim.control.registry import (
    LAWS,
    RegistryError,
    register_controller,
    register_law,
    unregister_controller,
    unregister_law,
)
from tethersim.integrate import InitialTetherState, Problem, SolverSettings, Trajectory, run
from tethersim.integrate.run import _form, _variable_scales
from tethersim.io.scenario import Scenario, ScenarioError
from tethersim.model.layout import quantity
from tethersim.simulation import _with_engine, simulate

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "demo.toml"


@dataclass(frozen=True)
class SpringTension(TensionLaw):
    """A spring about the gravity-gradient tension:
    ``P = m_star omega^2 [3 l + stiffness (l - rest_length)] + damping m_star omega l_dot``.

    Parameters
    ----------
    stiffness, damping : float
        Dimensionless gains [1].
    rest_length : float
        Length at which the spring adds nothing [m].
    """

    stiffness: float = quantity("1")
    damping: float = quantity("1")
    rest_length: float = quantity("m")
    name: ClassVar[str] = "test_spring"

    @staticmethod
    def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
        stiffness, damping, rest_length = values
        w = ctx.omega
        return ctx.m_star * w**2 * (3 * ctx.l + stiffness * (ctx.l - rest_length)) + damping * ctx.m_star * w * ctx.l_dot

    @classmethod
    def example(cls, *, omega: float, m_star: float) -> dict[str, Any]:
        """From 2 km paying out at 1 m/s towards a rest length of 3 km, for half an orbit: the
        tension stays above ``m_star omega^2 (3 l - 1 km) > 0``."""
        return dict(law=cls(stiffness=1.0, damping=2.0, rest_length=3e3),  # [1], [1], m
                    l=2e3, l_dot=1.0,  # m, m/s
                    phi=0.05, phi_dot=0.0,  # rad, rad/s
                    duration=0.5 * 2 * math.pi / omega)  # half an orbit [s]


#: The law's scenario table, in the units a scenario file writes.
SPRING_TABLE = {"law": "test_spring", "stiffness": 1.0, "damping": 2.0, "rest_length": "3 km"}


@pytest.fixture
def registered() -> Iterator[type[SpringTension]]:
    """The registry entry of the new law, for one test."""
    register_law(SpringTension)
    yield SpringTension
    unregister_law(SpringTension)


def demo_with(tension: dict[str, Any], duration: float = 600.0) -> dict[str, Any]:
    """The demo scenario with another [tension] table and a shorter run [s]."""
    document = tomllib.loads(DEMO.read_text(encoding="utf-8"))
    document["tension"] = tension
    document["simulation"].pop("duration_orbits")
    document["simulation"]["duration"] = duration
    return document


# ---- the registry ----------------------------------------------------------------------------------

def test_the_registry_holds_the_new_law_under_its_name(registered) -> None:
    assert LAWS["test_spring"] is SpringTension


def test_the_registry_forgets_the_law_it_unregisters(registered) -> None:
    unregister_law(SpringTension)
    assert "test_spring" not in LAWS


def test_a_second_law_cannot_take_a_registered_name(registered) -> None:
    @dataclass(frozen=True)
    class Impostor(SpringTension):
        name: ClassVar[str] = "test_spring"

    with pytest.raises(RegistryError, match="already"):
        register_law(Impostor)


def test_a_law_without_a_name_of_its_own_cannot_be_registered() -> None:
    @dataclass(frozen=True)
    class Unnamed(SpringTension):  # inherits the name, has none of its own
        pass

    with pytest.raises(RegistryError, match="needs a name of its own"):
        register_law(Unnamed)


# ---- the scenario layer ------------------------------------------------------------------------------

def test_a_scenario_builds_the_new_law_from_its_table(registered) -> None:
    problem = Scenario.from_dict(demo_with(SPRING_TABLE)).to_problem()
    assert problem.law == SpringTension(stiffness=1.0, damping=2.0, rest_length=3e3)


def test_a_scenario_file_names_the_new_law(registered, tmp_path) -> None:
    text = DEMO.read_text(encoding="utf-8")
    start, end = text.index("\n[tension]") + 1, text.index("\n[events]") + 1
    table = '[tension]\nlaw = "test_spring"\nstiffness = 1.0\ndamping = 2.0\nrest_length = "3 km"\n\n'
    path = tmp_path / "spring.toml"
    path.write_text(text[:start] + table + text[end:], encoding="utf-8")
    assert Scenario.from_toml(path).to_problem().law.rest_length == 3e3


def test_a_scenario_checks_the_unit_of_the_new_law_values(registered) -> None:
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(demo_with(SPRING_TABLE | {"rest_length": "3 kg"}))
    assert caught.value.errors[0].startswith("tension.rest_length = ")


def test_a_scenario_names_the_new_law_among_the_choices(registered) -> None:
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(demo_with(SPRING_TABLE | {"law": "test_sprung"}))
    assert "did you mean 'test_spring'" in caught.value.errors[0]


def test_a_scenario_refuses_the_law_once_unregistered() -> None:
    # No registry entry in this test: the scenario's tables follow the registry.
    with pytest.raises(ScenarioError) as caught:
        Scenario.from_dict(demo_with(SPRING_TABLE))
    assert caught.value.errors[0].startswith("tension.law = ")


def test_the_scenario_run_records_the_new_law_and_its_values(registered) -> None:
    ds = simulate(Scenario.from_dict(demo_with(SPRING_TABLE)))
    assert (ds.attrs["law"], json.loads(ds.attrs["law_parameters"])) == ("test_spring", {
        "stiffness": {"value": 1.0, "units": "1"}, "damping": {"value": 2.0, "units": "1"},
        "rest_length": {"value": 3e3, "units": "m"}})


def test_the_scenario_run_of_the_new_law_ends_as_intended(registered) -> None:
    ds = simulate(Scenario.from_dict(demo_with(SPRING_TABLE)))
    assert ds.attrs["status"] == "completed", ds.attrs["status_message"]


# ---- tethersim info -------------------------------------------------------------------------------------

def test_tethersim_info_lists_the_new_law_with_its_units(registered) -> None:
    result = CliRunner().invoke(cli.app, ["info"])
    assert "test_spring (tension: stiffness [1], damping [1], rest_length [m])" in result.stdout


# ---- the integrator ---------------------------------------------------------------------------------------

def example_problem(engine: str, **law_values: float) -> Problem:
    """The law's example on the test system of ``test_registry``, on ``engine``."""
    example = SpringTension.example(omega=OMEGA, m_star=M_STAR)
    law = SpringTension(**({"stiffness": 1.0, "damping": 2.0, "rest_length": 3e3} | law_values))
    problem = Problem(params=PARAMS, orbit=ORBIT, law=law, duration=example["duration"], output_step=OUTPUT_STEP,
                      initial=InitialTetherState(l=example["l"], l_dot=example["l_dot"], phi=example["phi"],
                                                 phi_dot=example["phi_dot"], alpha=0.0, alpha_dot=0.0),
                      formulation="coupled", solver=SolverSettings(engine="heyoka", tolerance=TOLERANCE))
    return _with_engine(problem, engine)[0]


def test_the_length_scale_covers_the_new_law_length_in_metres() -> None:
    # A rest length of 20 km, ten times the initial length and the largest length of the problem.
    problem = example_problem("heyoka", rest_length=20e3)
    form = _form(problem)
    scales, _ = _variable_scales(problem, form, 1)
    from tethersim.integrate.system import integrated_variables

    assert scales[integrated_variables(form, False).quantities.index("l")] == 20e3


_RUNS: dict[str, tuple[Problem, Trajectory]] = {}


def example_run(engine: str) -> tuple[Problem, Trajectory]:
    """The example's problem and run on ``engine`` (once per engine)."""
    if engine not in _RUNS:
        problem = example_problem(engine)
        _RUNS[engine] = (problem, run(problem))
    return _RUNS[engine]


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_the_new_law_runs_on_the_engine_asked_for(registered, engine: str) -> None:
    assert example_run(engine)[1].engine == engine


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["heyoka", "scipy"])
def test_the_new_law_runs_its_whole_duration(registered, engine: str) -> None:
    problem, trajectory = example_run(engine)
    # A run stopped early (slack tether, non-finite state) ends before its end time.
    assert trajectory.time[-1] == pytest.approx(problem.duration, rel=1e-12)


@pytest.mark.slow
def test_the_engines_agree_on_the_new_law_state(registered) -> None:
    (hp, heyoka), (sp, scipy) = example_run("heyoka"), example_run("scipy")
    # As in test_registry: each engine is within its accumulated error of the exact solution,
    # relative to each variable's scale.
    error = accumulated_error(hp, heyoka) + accumulated_error(sp, scipy)
    scales = np.maximum(state_scales(heyoka), state_scales(scipy))
    np.testing.assert_allclose(scipy.state[:, 4:] / scales, heyoka.state[:, 4:] / scales, rtol=0, atol=error)


# ---- an attitude controller: its table and its listing come from the registry too ------------------

@dataclass(frozen=True)
class RateDamper(AttitudeControl):
    """``M_c = -gain beta_dot`` (registered only: the integrator has no branch for it, see
    docs/laws.md, so it is read and listed here, never run)."""

    gain: float = quantity("N m s rad-1")
    name: ClassVar[str] = "test_damper"


@pytest.fixture
def registered_controller() -> Iterator[type[RateDamper]]:
    """The registry entry of the new controller, for one test."""
    register_controller(RateDamper)
    yield RateDamper
    unregister_controller(RateDamper)


def test_a_scenario_builds_a_registered_controller_from_its_table(registered_controller) -> None:
    document = demo_with(tomllib.loads(DEMO.read_text(encoding="utf-8"))["tension"])
    document["attitude"] = {"control": "test_damper", "gain": "2 N m s/rad"}
    assert Scenario.from_dict(document).to_problem().attitude == RateDamper(gain=2.0)


def test_tethersim_info_lists_a_registered_controller_with_its_units(registered_controller) -> None:
    result = CliRunner().invoke(cli.app, ["info"])
    assert "test_damper (gain [N m s rad-1])" in result.stdout
