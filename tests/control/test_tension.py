"""Tension laws and length programmes: their expressions, values and validation."""

from __future__ import annotations

import math

import pytest

from tethersim.control.tension import (
    LAWS,
    BoundedRetrieval,
    CallableTension,
    ConstantTension,
    ExponentialDeployment,
    LawContext,
    LawError,
    LinearFeedback,
    UniformDeployment,
)

OMEGA = 1.15e-3  # rad/s
CONTEXT = LawContext(t=0.0, l=12e3, l_dot=2.0, m_star=21.0, omega=OMEGA)


#: The laws this module ships; a law added in its own file joins the registry beside them.
SHIPPED = {"constant": ConstantTension, "linear_feedback": LinearFeedback, "uniform": UniformDeployment,
           "exponential": ExponentialDeployment, "bounded_retrieval": BoundedRetrieval}


@pytest.mark.parametrize("name", SHIPPED)
def test_registry_holds_each_shipped_law_under_its_name(name: str) -> None:
    assert LAWS.get(name) is SHIPPED[name]


def test_linear_feedback_is_the_kissel_law() -> None:
    law = LinearFeedback(a=4.0, b=3.0, c=3.0, l_c=25e3)
    expected = 21.0 * OMEGA**2 * (4.0 * (12e3 - 25e3) + 3.0 * 2.0 / OMEGA + 3.0 * 25e3)
    assert math.isclose(law.expression(math, CONTEXT, law.values()), expected, rel_tol=1e-15)


def test_linear_feedback_holds_a_massless_station_with_c_equal_3() -> None:
    """At l = l_c, l_dot = 0 it gives 3 m_star omega^2 l_c, the equilibrium tension of a massless tether."""
    law = LinearFeedback(a=4.0, b=3.0, c=3.0, l_c=25e3)
    at_station = LawContext(t=0.0, l=25e3, l_dot=0.0, m_star=21.0, omega=OMEGA)
    assert math.isclose(law.expression(math, at_station, law.values()), 3 * 21.0 * OMEGA**2 * 25e3, rel_tol=1e-15)


def test_constant_tension_is_constant() -> None:
    law = ConstantTension(tension=1.5)
    assert law.expression(math, CONTEXT, law.values()) == 1.5


def test_constant_tension_cannot_change_sign() -> None:
    assert not ConstantTension.can_change_sign


def test_uniform_programme_has_no_length_acceleration() -> None:
    law = UniformDeployment(rate=2.0)
    assert law.kind == "length" and law.expression(math, CONTEXT, law.values()) == 0.0


def test_exponential_programme_length_acceleration() -> None:
    law = ExponentialDeployment(c=0.3)
    assert math.isclose(law.expression(math, CONTEXT, law.values()), (0.3 * OMEGA) ** 2 * 12e3, rel_tol=1e-15)


def test_exponential_programme_initial_rate() -> None:
    assert math.isclose(ExponentialDeployment(c=0.3).initial_rate(100.0, OMEGA), 0.3 * OMEGA * 100.0, rel_tol=1e-15)


@pytest.mark.parametrize("law_type", list(LAWS.values()))
def test_units_are_given_for_every_value(law_type) -> None:
    assert len(law_type.units) == len(law_type.parameter_names())


def test_values_are_in_field_order() -> None:
    assert LinearFeedback(a=4.0, b=3.0, c=3.0, l_c=25e3).values() == (4.0, 3.0, 3.0, 25e3)


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: LinearFeedback(a=4.0, b=3.0, c=3.0, l_c=-1.0), "linear_feedback.l_c = -1.0 m: the commanded length must be positive"),
        (lambda: ConstantTension(tension=math.nan), "constant.tension = nan: must be finite"),
        (lambda: UniformDeployment(rate="2 m/s"), "uniform.rate = '2 m/s': expected a real number"),
        (lambda: ExponentialDeployment(c=True), "exponential.c = True: expected a real number"),
        (lambda: CallableTension(function=3.0), "callable.function = 3.0: expected a callable"),
    ],
)
def test_impossible_law_values_are_rejected(build, message: str) -> None:
    with pytest.raises(LawError) as error:
        build()
    assert str(error.value) == message


def test_callable_law_is_not_compiled() -> None:
    assert not CallableTension(lambda t, y: 1.0).compiled
