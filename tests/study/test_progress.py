"""The progress bar of `tethersim sweep`: the text it writes for known completions on a fake clock, and
when the command draws it."""

from __future__ import annotations

import io
from pathlib import Path

import pytest
from typer.testing import CliRunner

from studies import gains, write
from tethersim import cli
from tethersim.study.progress import ProgressBar, format_duration

runner = CliRunner()


class Clock:
    """A clock that reads the times it is given, one per call [s]."""

    def __init__(self, *times: float) -> None:
        self.times = list(times)

    def __call__(self) -> float:
        return self.times.pop(0)


def _drawn(calls: list[tuple[int, int]], times: list[float], interval: float = 0.0) -> str:
    stream = io.StringIO()
    bar = ProgressBar(stream, clock=Clock(*times), interval=interval)
    for finished, total in calls:
        bar(finished, total)
    bar.close()
    return stream.getvalue()


def test_the_bar_shows_cases_rate_and_time_left_for_each_completion() -> None:
    # 4 cases finishing 2 s apart: the rate is counted from the first (0.5 case/s), the time left
    # is the cases left at that rate.
    text = _drawn([(1, 4), (2, 4), (3, 4), (4, 4)], [10.0, 12.0, 14.0, 16.0])
    assert text == ("\rcases 1/4 [######..................]  25%  -- cases/s  --:--:-- left"
                    "\rcases 2/4 [############............]  50%  0.5 cases/s  0:00:04 left"
                    "\rcases 3/4 [##################......]  75%  0.5 cases/s  0:00:02 left"
                    "\rcases 4/4 [########################] 100%  0.5 cases/s  0:00:00 left\n")


def test_a_resumed_study_counts_only_the_cases_of_this_run_in_the_rate() -> None:
    # 6 of 10 cases were in the store; the 7th finishes at 0 s, two more by 4 s: 0.5 case/s (not
    # 9 cases in 4 s), and the 1 case left takes 2 s.
    text = _drawn([(7, 10), (9, 10)], [0.0, 4.0])
    assert text.split("\r")[-1] == "cases 9/10 [#####################...]  90%  0.5 cases/s  0:00:02 left\n"


def test_the_bar_is_redrawn_at_most_once_per_interval_and_always_at_the_end() -> None:
    text = _drawn([(1, 3), (2, 3), (3, 3)], [0.0, 0.05, 0.06], interval=0.1)
    assert [line.split(" [")[0] for line in text.split("\r")[1:]] == ["cases 1/3", "cases 3/3"]


def test_a_shorter_line_clears_the_end_of_the_longer_one_before_it() -> None:
    # The second case after 1 ms: "1e+03 cases/s"; the last after 4 s: "0.5 cases/s", two
    # characters shorter, so two spaces rub out the end of the line before it.
    text = _drawn([(1, 3), (2, 3), (3, 3)], [0.0, 0.001, 4.0])
    lines = text.rstrip("\n").split("\r")[1:]
    assert lines[2] == "cases 3/3 [########################] 100%  0.5 cases/s  0:00:00 left  "


@pytest.mark.parametrize(("seconds", "shown"), [(0.2, "0:00:01"), (3725.0, "1:02:05"), (float("nan"), "--:--:--")])
def test_a_duration_is_shown_as_hours_minutes_seconds(seconds: float, shown: str) -> None:
    assert format_duration(seconds) == shown


@pytest.fixture(scope="module")
def study_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("progress"), gains(cases_b=1))


def test_sweep_draws_no_bar_when_standard_error_is_not_a_terminal(study_file: Path, tmp_path: Path) -> None:
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0"])
    assert "cases 2/2" not in outcome.stderr


def test_sweep_progress_draws_the_bar_on_standard_error(study_file: Path, tmp_path: Path) -> None:
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0",
                                      "--progress"])
    assert "cases 2/2 [" in outcome.stderr.split("\r")[-1]


def test_sweep_progress_leaves_standard_output_to_the_summary(study_file: Path, tmp_path: Path) -> None:
    outcome = runner.invoke(cli.app, ["sweep", str(study_file), "-o", str(tmp_path / "out.zarr"), "--workers", "0",
                                      "--progress"])
    assert "cases 2/2" not in outcome.stdout
