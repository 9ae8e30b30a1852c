"""``--out`` of sweep and compare (and ``out_dir`` of their APIs): refused when empty, a file or under a file."""

from __future__ import annotations

import pytest

from stackelberg_env.cli import main
from stackelberg_env.experiments.compare import Scene, run_compare
from stackelberg_env.sweep import run_sweep

SPEC = 'base = "case1"\nduration_s = 1.0\n[grid]\n"V2.x" = [-2.0, -2.5]\n"V2.lane" = [2]\n'  # two invalid points


def _argv(command: str, spec, out: str) -> list[str]:
    if command == "sweep":
        return ["sweep", str(spec), "--out", out, "--workers", "1", "--quiet"]
    return ["compare", "--host-models", "stackelberg", "--scenes", "random:1", "--out", out, "--workers", "1", "--quiet"]


@pytest.mark.parametrize("command", ["sweep", "compare"])
def test_empty_out_is_refused_and_nothing_is_written(command, tmp_path, monkeypatch, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    monkeypatch.chdir(tmp_path)
    assert main(_argv(command, spec, "")) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out") and "empty" in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


@pytest.mark.parametrize("command", ["sweep", "compare"])
@pytest.mark.parametrize("where", ["file", "under_file"])
def test_out_that_is_or_is_under_a_file_is_one_line(command, where, tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    blocker = tmp_path / "taken.txt"
    blocker.write_text("keep me\n")
    out = blocker if where == "file" else blocker / "sub"
    assert main(_argv(command, spec, str(out))) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --out {out}") and "is a file" in err and err.count("\n") == 1
    assert blocker.read_text() == "keep me\n"


def test_apis_refuse_an_empty_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="out_dir must not be empty"):
        run_sweep({"base": "case1", "duration_s": 1.0, "grid": {"V2.x": [-2.0], "V2.lane": [2]}}, "", workers=1, progress=False)
    with pytest.raises(ValueError, match="out_dir must not be empty"):
        run_compare(["stackelberg"], "style", [Scene("random[seed=0]", None, (), 0)], "", workers=1, progress=False, figure=False)
    assert list(tmp_path.iterdir()) == []
