"""The README's Python example runs as written, from the repository root."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def readme_python_example() -> str:
    text = (ROOT / "README.md").read_text()
    (block,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    return block


def test_readme_example_is_at_most_ten_lines() -> None:
    assert len(readme_python_example().strip().splitlines()) <= 10


@pytest.mark.slow
def test_readme_example_runs(monkeypatch, capsys) -> None:
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    exec(compile(readme_python_example(), "README.md", "exec"), namespace)
    assert namespace["result"].attrs["status"] == "completed"


def test_readme_starts_with_the_two_commands() -> None:
    lines = [line for line in (ROOT / "README.md").read_text().splitlines() if line.startswith("make ")]
    assert [line.split()[1] for line in lines[:2]] == ["demo", "test"]


def test_ci_runs_make_test() -> None:
    assert "make test" in (ROOT / ".ci" / "run").read_text()
