"""Broken sweep / compare folders and a full disk give one line naming the file (and row / column), no traceback."""

from __future__ import annotations

import errno
import json
import os
import types

import pytest

from stackelberg_env.cli import main
from stackelberg_env.experiments import compare as cmp
from stackelberg_env.experiments import sweep_store
from stackelberg_env.sweep import load_results

from .test_strict_outputs import fake_compare_row

SPEC = 'base = "case1"\nduration_s = 1.0\n[grid]\n"V2.x" = [-2.0, -2.5]\n"V2.lane" = [2]\n'  # two invalid points


@pytest.fixture
def sweep_dir(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    return spec, out


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1, err
    return err


def _sweep_again(spec, out, capsys) -> str:
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 2
    return _one_error_line(capsys)


@pytest.mark.parametrize(
    "text, says",
    [
        ("{not json", "is not valid JSON"),
        ('{"n_points": 2}', "has no 'fingerprint'"),
        ('{"fingerprint": 12, "n_points": 2, "columns": []}', "'fingerprint' must be a string"),
        ('[1, 2]', "must hold a JSON object"),
    ],
)
def test_tampered_spec_json(sweep_dir, capsys, text, says):
    spec, out = sweep_dir
    (out / "spec.json").write_text(text)
    err = _sweep_again(spec, out, capsys)
    assert "spec.json" in err and says in err
    with pytest.raises(ValueError, match="spec.json"):
        load_results(out)


def test_spec_json_with_bad_columns(sweep_dir, capsys):
    spec, out = sweep_dir
    meta = json.loads((out / "spec.json").read_text())
    meta["columns"] = [["V2.x", "complex"]]
    (out / "spec.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"spec\.json.*'columns'"):
        load_results(out)


def test_non_integer_cell_names_file_line_and_column(sweep_dir, capsys):
    spec, out = sweep_dir
    lines = (out / "results.csv").read_text().splitlines(keepends=True)
    lines[2] = lines[2].rsplit(",", 1)[0] + ",one\n"
    (out / "results.csv").write_text("".join(lines))
    err = _sweep_again(spec, out, capsys)
    assert "results.csv: line 3, column point: 'one' is not an integer" in err
    with pytest.raises(ValueError, match=r"results\.csv: line 3, column point: 'one' is not an integer"):
        load_results(out)


def test_short_compare_row_names_file_and_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)
    argv = ["compare", "--host-models", "stackelberg", "--scenes", "random:2", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    assert main(argv) == 0
    lines = (tmp_path / "compare.csv").read_text().splitlines(keepends=True)
    lines[2] = ",".join(lines[2].split(",")[:5]) + "\n"
    (tmp_path / "compare.csv").write_text("".join(lines))
    assert main(argv) == 2
    err = _one_error_line(capsys)
    assert "compare.csv: line 3 has 5 fields, expected" in err


def test_bad_compare_cell_names_file_line_and_column(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)
    argv = ["compare", "--host-models", "stackelberg", "--scenes", "random:1", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    assert main(argv) == 0
    lines = (tmp_path / "compare.csv").read_text().splitlines(keepends=True)
    cells = lines[1].split(",")
    cells[list(cmp.COLUMNS).index("steps")] = "ten"
    lines[1] = ",".join(cells)
    (tmp_path / "compare.csv").write_text("".join(lines))
    assert main(argv) == 2
    assert "compare.csv: line 2, column steps: 'ten' is not an integer" in _one_error_line(capsys)


def _full_disk(monkeypatch):
    """The disk fills up when the first row is appended (the header and spec.json were written)."""
    real = os.write

    def write(fd, data):
        if os.readlink(f"/proc/self/fd/{fd}").endswith((".csv")):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(sweep_store, "os", types.SimpleNamespace(**{**vars(os), "write": write}))


def test_disk_full_during_a_sweep(tmp_path, monkeypatch, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    _full_disk(monkeypatch)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]) == 2
    err = _one_error_line(capsys)
    assert "results.csv" in err and "No space left on device" in err


def test_disk_full_during_a_comparison(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)
    _full_disk(monkeypatch)
    argv = ["compare", "--host-models", "stackelberg", "--scenes", "random:1", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    assert main(argv) == 2
    err = _one_error_line(capsys)
    assert "compare.csv" in err and "No space left on device" in err


def test_one_cell_parser_for_both_files():
    assert cmp.parse_cell is sweep_store.parse_cell
    assert sweep_store.parse_cell("", int, "f", 2, "c") is None and sweep_store.parse_cell("true", bool, "f", 2, "c") is True
    with pytest.raises(ValueError, match="f: line 2, column c: 'yes' is not true or false"):
        sweep_store.parse_cell("yes", bool, "f", 2, "c")


def test_results_file_that_is_not_text_is_one_line(sweep_dir, capsys):
    spec, out = sweep_dir
    raw = (out / "results.csv").read_bytes()
    (out / "results.csv").write_bytes(raw[:-5] + b"\xff\xfe" + raw[-5:])
    err = _sweep_again(spec, out, capsys)
    assert f"results.csv: byte {len(raw) - 5} is not UTF-8 text; the file is damaged" in err


def test_tampered_compare_spec_json(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cmp, "run_compare_point", fake_compare_row)
    argv = ["compare", "--host-models", "stackelberg", "--scenes", "random:1", "--out", str(tmp_path), "--workers", "1", "--quiet"]
    assert main(argv) == 0
    (tmp_path / "spec.json").write_text('{"fingerprint": "x", "host_models": "stackelberg"}')
    assert main(argv) == 2
    assert "spec.json: 'host_models' must be a list" in _one_error_line(capsys)
