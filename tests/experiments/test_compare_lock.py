"""compare: one writer per folder (the sweep's lock) and a folder holds one comparison (spec.json fingerprint)."""

from __future__ import annotations

import os

import pytest

from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments.compare import Scene, run_compare
from stackelberg_env.experiments.sweep_store import lock_dir

from .test_strict_outputs import fake_compare_row

SCENES = [Scene("random[seed=0]", None, (), 0), Scene("random[seed=1]", None, (), 1)]


@pytest.fixture(autouse=True)
def no_episodes(monkeypatch):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)


def _run(out, hosts=("stackelberg",), scenes=SCENES, k=2):
    return run_compare(list(hosts), "style", scenes, out, k=k, workers=1, progress=False, figure=False)


def test_a_second_writer_is_refused(tmp_path):
    lock = lock_dir(tmp_path)
    try:
        with pytest.raises(ValueError, match="another sweep or comparison is writing to"):
            _run(tmp_path)
    finally:
        os.close(lock)
    assert not (tmp_path / "compare.csv").exists()


def test_a_different_comparison_is_refused_naming_the_difference(tmp_path):
    _run(tmp_path)
    before = (tmp_path / "compare.csv").read_bytes()
    with pytest.raises(ValueError, match=r"holds a different comparison: host models stackelberg != stackelberg,mobil"):
        _run(tmp_path, hosts=("stackelberg", "mobil"))
    with pytest.raises(ValueError, match=r"holds a different comparison: scenes random\[seed=0\],random\[seed=1\] != random\[seed=0\]"):
        _run(tmp_path, scenes=SCENES[:1])
    assert (tmp_path / "compare.csv").read_bytes() == before


def test_a_different_k_is_a_different_comparison(tmp_path):
    _run(tmp_path, hosts=("level-k",), k=2)
    with pytest.raises(ValueError, match=r"different comparison: k 2 != 3"):
        _run(tmp_path, hosts=("level-k",), k=3)


def test_the_same_comparison_resumes(tmp_path):
    first = _run(tmp_path)
    assert _run(tmp_path) == first
