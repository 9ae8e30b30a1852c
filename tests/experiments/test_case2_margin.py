"""examples/case2_margin.py: each kind of Case 2 aggressive run is told apart from its trajectory."""

from __future__ import annotations

import pytest

from stackelberg_env.scenarios import case2
from stackelberg_env.strict_json import loads_strict
from tests.example_modules import load_example


def _example():
    return load_example("case2_margin.py")


@pytest.mark.parametrize(
    "values, kind, sign",
    [
        ({}, "hold", 1),  # the paper's start: the host passes V1 and stays in lane 1
        # V1 slower (14 m/s) and V3 faster: V1 falls back quickly, the host returns in front of it
        ({"HV.speed": 19.4, "V1.x": 50.5, "V1.speed": 14.05, "V2.x": 0.5, "V2.speed": 12.1, "V3.x": 101.3, "V3.speed": 15.6}, "returned_ahead", 1),
        # V1 faster than V3: the host never gets past V1 and returns behind it
        ({"HV.speed": 19.8, "V1.x": 51.8, "V1.speed": 15.6, "V2.x": -5.1, "V2.speed": 12.6, "V3.x": 99.9, "V3.speed": 14.2}, "returned_behind", -1),
    ],
)
@pytest.mark.slow
def test_run_kinds(values, kind, sign):
    row = _example().run_point(case2("aggressive"), values)
    assert row["kind"] == kind
    assert row["gap_m"] is not None and row["gap_m"] * sign > 0


def test_json_is_strict_and_says_what_wrote_it(tmp_path, monkeypatch):
    spec = tmp_path / "one.toml"
    spec.write_text('base = "case2"\nduration_s = 8.0\n[grid]\n"V1.style" = ["aggressive"]\n')
    out = tmp_path / "out.json"
    monkeypatch.setattr("sys.argv", ["case2_margin.py", "--spec", str(spec), "--json", str(out)])
    _example().main()
    data = loads_strict(out.read_text())
    assert data["produced_by"].endswith("examples/case2_margin.py")
    assert data["counts"] == {"hold": 1}  # 8 s: the host has changed to lane 1 and not come back
    assert data["rows"][0]["point"] == {"V1.style": "aggressive"}
