"""Study files: validated like a scenario, every error naming the field; the cases they describe."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from scipy import special, stats

from tethersim.io.scenario import ScenarioError
from tethersim.io.study import Study, StudyError

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "examples" / "demo.toml"
YES2_RETURN = ROOT / "examples" / "yes2_return.toml"


def _study(body: str, scenario: Path = DEMO) -> str:
    return f'scenario = "{scenario}"\n' + body


def _errors(text: str) -> list[str]:
    with pytest.raises(StudyError) as caught:
        Study.from_text(text)
    return caught.value.errors


GRID = """
[study]
name = "gains"
[[grid]]
path = "tension.a"
values = [3.5, "4"]
[[grid]]
path = "tension.l_c"
start = "20 km"
stop = "30 km"
count = 3
"""


def test_grid_cases_are_every_combination_with_the_first_axis_slowest() -> None:
    study = Study.from_text(_study(GRID))
    assert [tuple(study.case_values(k).values()) for k in range(study.n_cases)] == [
        (3.5, 20e3), (3.5, 25e3), (3.5, 30e3), (4.0, 20e3), (4.0, 25e3), (4.0, 30e3)]


def test_grid_values_are_converted_to_the_unit_of_the_field() -> None:
    study = Study.from_text(_study(GRID))
    assert study.grid[1].unit == "m"


def test_a_case_scenario_holds_its_values() -> None:
    law = Study.from_text(_study(GRID)).case_scenario(4).to_problem().law
    assert (law.a, law.l_c) == (4.0, 25e3)


def test_a_case_scenario_keeps_the_rest_of_the_nominal() -> None:
    law = Study.from_text(_study(GRID)).case_scenario(4).to_problem().law
    assert (law.b, law.c) == (3.0, 3.1145)


DISPERSED = """
[study]
name = "dispersed"
seed = 17
samples = 1000
sampling = "{sampling}"
[[dispersion]]
path = "initial.length_rate"
distribution = "normal"
mean = "3 m/s"
std = "0.1 m/s"
[[dispersion]]
path = "tension.b"
distribution = "uniform"
lower = 2.0
upper = 4.0
[[dispersion]]
path = "spacecraft.mass"
distribution = "log_normal"
median = "6 t"
log_std = 0.05
[[dispersion]]
path = "end_body.mass"
distribution = "truncated_normal"
mean = "20 kg"
std = "2 kg"
lower = "19 kg"
upper = "25 kg"
[[dispersion]]
path = "tension.l_c"
distribution = "choice"
values = ["20 km", "25 km"]
weights = [1, 3]
"""


@functools.lru_cache(maxsize=2)
def _draws(sampling: str) -> np.ndarray:
    study = Study.from_text(_study(DISPERSED.format(sampling=sampling)))
    return np.array([list(study.case_values(k).values()) for k in range(study.n_cases)])


@pytest.mark.parametrize("sampling", ["random", "latin_hypercube"])
def test_each_distribution_is_drawn_from_its_law(sampling: str) -> None:
    draws = _draws(sampling)
    laws = [stats.norm(3.0, 0.1), stats.uniform(2.0, 2.0), stats.lognorm(0.05, scale=6000.0),
            stats.truncnorm((19.0 - 20.0) / 2.0, (25.0 - 20.0) / 2.0, loc=20.0, scale=2.0)]
    # Kolmogorov-Smirnov at the 1e-4 level: a correct sampler fails one column in 10^4 studies
    # (the seed is fixed, so the outcome is too); a scale or shift wrong by 10 % fails at 1000 draws.
    p_values = [stats.kstest(draws[:, i], law.cdf).pvalue for i, law in enumerate(laws)]
    assert min(p_values) > 1e-4


@pytest.mark.parametrize("sampling", ["random", "latin_hypercube"])
def test_choice_follows_its_weights(sampling: str) -> None:
    share = float(np.mean(_draws(sampling)[:, 4] == 25e3))
    # Weight 3 of 4; the binomial standard deviation at 1000 draws is sqrt(0.75 * 0.25 / 1000) = 0.0137: 4 sigma.
    assert abs(share - 0.75) < 0.055


def test_a_truncated_normal_stays_within_its_bounds() -> None:
    column = _draws("random")[:, 3]
    assert column.min() >= 19.0 and column.max() <= 25.0


def test_a_latin_hypercube_puts_one_draw_in_each_stratum() -> None:
    # The uniform of tension.b is its own CDF: 1000 draws fill the 1000 strata of [2, 4] once each.
    strata = np.floor((_draws("latin_hypercube")[:, 1] - 2.0) / 2.0 * 1000).astype(int)
    assert sorted(strata) == list(range(1000))


def test_a_case_drawn_alone_equals_the_same_case_of_the_whole_study() -> None:
    text = _study(DISPERSED.format(sampling="random"))
    study = Study.from_text(text)
    whole = [study.case_values(k) for k in range(study.n_cases)]
    assert Study.from_text(text).case_values(734) == whole[734]


def test_a_random_draw_is_that_of_its_spawned_seed_sequence() -> None:
    study = Study.from_text(_study(DISPERSED.format(sampling="random")))
    u = np.random.default_rng(np.random.SeedSequence(17, spawn_key=(5,))).random(5)
    assert study.case_values(5)["initial.length_rate"] == 3.0 + 0.1 * special.ndtri(u[0])


def test_another_seed_draws_other_values() -> None:
    text = DISPERSED.format(sampling="random")
    first = Study.from_text(_study(text)).case_values(0)
    second = Study.from_text(_study(text.replace("seed = 17", "seed = 18"))).case_values(0)
    assert first != second


def test_grid_points_share_the_draws() -> None:
    study = Study.from_text(_study("""
[study]
name = "both"
seed = 1
samples = 3
[[grid]]
path = "tension.a"
values = [3.5, 4.0]
[[dispersion]]
path = "tension.b"
distribution = "uniform"
lower = 2.0
upper = 4.0
"""))
    b = [study.case_values(k)["tension.b"] for k in range(study.n_cases)]
    assert b[:3] == b[3:]


def test_an_inline_scenario_is_read_like_a_file() -> None:
    inline = DEMO.read_text(encoding="utf-8")
    lines = []
    for line in inline.splitlines():  # [spacecraft] -> [scenario.spacecraft]
        lines.append(f"[scenario.{line.strip()[1:]}" if line.startswith("[") else line)
    text = "\n".join(lines) + GRID
    assert Study.from_text(text).case_scenario(0).to_problem().law.a == 3.5


def test_a_relative_scenario_path_is_taken_from_the_study_folder(tmp_path: Path) -> None:
    (tmp_path / "demo.toml").write_text(DEMO.read_text(encoding="utf-8"), encoding="utf-8")
    (tmp_path / "study.toml").write_text('scenario = "demo.toml"\n' + GRID, encoding="utf-8")
    assert Study.from_toml(tmp_path / "study.toml").n_cases == 6


def test_a_path_of_a_return_reaches_the_phases_and_the_capsule() -> None:
    study = Study.from_text(_study("""
[study]
name = "return"
[[grid]]
path = "phases[3].tension.a"
values = [7.0]
[[grid]]
path = "capsule.ballistic_coefficient"
values = ["40 kg/m^2"]
""", YES2_RETURN))
    assert study.case_values(0) == {"phases[3].tension.a": 7.0, "capsule.ballistic_coefficient": 40.0}


def test_an_invalid_drawn_value_raises_the_scenario_error_of_its_field() -> None:
    study = Study.from_text(_study("""
[study]
name = "bad"
[[grid]]
path = "spacecraft.mass"
values = ["-1 kg"]
"""))
    with pytest.raises(ScenarioError) as caught:
        study.case_scenario(0)
    assert caught.value.errors[0].startswith("spacecraft.mass")


# ---- errors: each names the field of the study file, the value given and what was expected ----

def test_a_path_that_does_not_exist_suggests_the_closest() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grid]]\npath = "phases[1].tension.a"\nvalues = [1]\n', YES2_RETURN))
    assert errors == ['grid[0].path = "phases[1].tension.a": not a numeric field of the scenario; did you mean '
                      "'phases[3].tension.a', 'phases[0].tension.a', 'phases[3].tension.c'?"]


def test_a_value_in_a_wrong_unit_names_the_field_and_the_unit() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grid]]\npath = "tension.l_c"\nvalues = ["20 km", "3 kg"]\n'))
    assert errors[0].startswith('grid[0].values[1] = "3 kg": ') and "m" in errors[0]


def test_an_unknown_key_is_an_error_with_a_suggestion() -> None:
    errors = _errors(_study('[study]\nname = "x"\nsead = 3\n[[grid]]\npath = "tension.a"\nvalues = [1]\n'))
    assert errors == ["study.sead: unknown key; did you mean 'seed'?"]


def test_an_unknown_table_is_an_error() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grids]]\npath = "tension.a"\nvalues = [1]\n'))
    assert errors == ["grids: unknown key; did you mean 'grid'?"]


def test_an_unknown_key_of_a_dispersion_names_its_entry() -> None:
    errors = _errors(_study('[study]\nname = "x"\nseed = 1\nsamples = 2\n[[dispersion]]\npath = "tension.a"\n'
                            'distribution = "normal"\nmean = 4\nstd = 1\nsigma = 1\n'))
    assert errors[0].startswith("dispersion[0].sigma: unknown key")


def test_a_key_another_distribution_takes_is_named() -> None:
    errors = _errors(_study('[study]\nname = "x"\nseed = 1\nsamples = 2\n[[dispersion]]\npath = "tension.a"\n'
                            'distribution = "uniform"\nlower = 3\nupper = 5\nmean = 4\n'))
    assert errors == ['dispersion[0].mean = 4: not used with distribution = "uniform" (it takes lower, upper)']


def test_a_missing_parameter_is_named() -> None:
    errors = _errors(_study('[study]\nname = "x"\nseed = 1\nsamples = 2\n[[dispersion]]\npath = "tension.a"\n'
                            'distribution = "normal"\nmean = 4\n'))
    assert errors == ['dispersion[0].std: missing; distribution = "normal" needs mean, std']


def test_a_non_positive_std_is_an_error_in_the_unit_of_the_field() -> None:
    errors = _errors(_study('[study]\nname = "x"\nseed = 1\nsamples = 2\n[[dispersion]]\npath = "tension.l_c"\n'
                            'distribution = "normal"\nmean = "25 km"\nstd = "0 km"\n'))
    assert errors == ['dispersion[0].std = "0 km": must be positive; expected > 0 m']


def test_dispersions_need_a_seed_and_samples() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[dispersion]]\npath = "tension.a"\n'
                            'distribution = "uniform"\nlower = 3\nupper = 5\n'))
    assert [e.split(":")[0] for e in errors] == ["study.seed", "study.samples"]


def test_a_path_varied_twice_is_an_error() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grid]]\npath = "tension.a"\nvalues = [1]\n'
                            '[[grid]]\npath = "tension.a"\nvalues = [2]\n'))
    assert errors == ['grid[1].path = "tension.a": varied twice; grid[0].path varies it already']


def test_a_missing_scenario_file_is_named() -> None:
    errors = _errors('scenario = "no_such.toml"\n[study]\nname = "x"\n[[grid]]\npath = "tension.a"\nvalues = [1]\n')
    assert errors[0].startswith('scenario = "no_such.toml": no such file')


def test_an_invalid_nominal_scenario_reports_its_errors() -> None:
    text = DEMO.read_text(encoding="utf-8").replace('mass = "6000 kg"', 'mass = "-6000 kg"')
    lines = [f"[scenario.{line.strip()[1:]}" if line.startswith("[") else line for line in text.splitlines()]
    errors = _errors("\n".join(lines) + GRID)
    assert errors[0].startswith('scenario.spacecraft.mass = "-6000 kg"')


def test_a_study_that_varies_nothing_is_an_error() -> None:
    assert _errors(_study('[study]\nname = "x"\n')) == ["grid, dispersion: neither given; a study varies at least one field"]


def test_histories_need_a_step() -> None:
    errors = _errors(_study('[study]\nname = "x"\nhistories = ["l"]\n[[grid]]\npath = "tension.a"\nvalues = [1]\n'))
    assert errors[0].startswith("study.history_step: missing")


def test_a_grid_with_values_and_a_range_is_an_error() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grid]]\npath = "tension.a"\nvalues = [1]\ncount = 3\n'))
    assert errors == ["grid[0].count = 3: give either values or start, stop and count, not both"]


def test_every_error_is_reported_at_once() -> None:
    errors = _errors(_study('[study]\nname = "x"\n[[grid]]\npath = "tension.aa"\nvalues = [1]\n'
                            '[[grid]]\npath = "tension.l_c"\nvalues = ["1 s"]\n'))
    assert len(errors) == 2


def test_weights_must_match_the_values() -> None:
    errors = _errors(_study('[study]\nname = "x"\nseed = 1\nsamples = 2\n[[dispersion]]\npath = "tension.a"\n'
                            'distribution = "choice"\nvalues = [3.5, 4]\nweights = [1]\n'))
    assert errors == ["dispersion[0].weights = [1]: 1 weights for 2 values; expected one weight per value"]
