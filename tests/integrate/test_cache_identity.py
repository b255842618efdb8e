"""A law defined outside tethersim is compiled from its own code, never from another's of the same name."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar, Sequence

import numpy as np
import pytest

from tethersim.control.tension import ConstantTension, LawContext, TensionLaw
from tethersim.integrate import run
from tethersim.integrate.system import code_digest
from tethersim.model.layout import quantity


def _twice() -> type[TensionLaw]:
    @dataclass(frozen=True)
    class Pull(TensionLaw):
        tension: float = quantity("N")
        name: ClassVar[str] = "pull"

        @staticmethod
        def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
            (tension,) = values
            return 2.0 * tension + 0.0 * ctx.l

    return Pull


def _thrice() -> type[TensionLaw]:
    @dataclass(frozen=True)
    class Pull(TensionLaw):  # the same name, another expression
        tension: float = quantity("N")
        name: ClassVar[str] = "pull"

        @staticmethod
        def expression(ns: Any, ctx: LawContext, values: Sequence[Any]) -> Any:
            (tension,) = values
            return 3.0 * tension + 0.0 * ctx.l

    return Pull


def test_two_classes_of_one_name_and_other_code_have_other_digests() -> None:
    assert code_digest(_twice()) != code_digest(_thrice())


def test_a_class_and_its_copy_from_the_same_code_have_one_digest() -> None:
    assert code_digest(_twice()) == code_digest(_twice())


@pytest.mark.parametrize("factor, make", [(2.0, _twice), (3.0, _thrice)])
def test_each_law_of_the_same_name_runs_its_own_expression(make_problem, factor, make) -> None:
    law = make()(0.1)
    problem = make_problem(law, duration=600.0, output_step=60.0, l=2e3, l_dot=1.0)
    reference = run(replace(problem, law=ConstantTension(factor * 0.1)))
    # The same equations, the tension computed as factor * 0.1 N either way: equal to round-off.
    np.testing.assert_allclose(run(problem).state[-1], reference.state[-1], rtol=1e-12, atol=1e-12)
