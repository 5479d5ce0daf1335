"""The README's Python examples run as written (from the repository root, as their paths say)."""

import re
from pathlib import Path

import pytest
from conftest import CRATES

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_examples():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_readme_example_runs(k, monkeypatch):
    monkeypatch.chdir(CRATES.parent)
    namespace = {}
    exec(compile(BLOCKS[k], f"README.md python block {k}", "exec"), namespace)
    if "m" in namespace:  # the FuzzyART example: its commented outputs
        m = namespace["m"]
        assert m.predict([[0.3, 0.3]]).tolist() == [0]
    if "test" in namespace:
        assert namespace["frame"].shape == (652, 616, 3)
