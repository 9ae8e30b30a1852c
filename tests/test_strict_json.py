"""The strict JSON writer: no NaN or Infinity reaches a file, and files say what produced them."""

import json
import math

import numpy as np
import pytest

from stackelberg_env.strict_json import dumps, loads_strict, sanitize, write_json


def test_non_finite_floats_become_null():
    text = dumps({"a": float("nan"), "b": [np.inf, -np.inf, 1.5], "c": np.float64("nan"), "d": np.array([1.0, np.nan])})
    assert loads_strict(text) == {"a": None, "b": [None, None, 1.5], "c": None, "d": [1.0, None]}


def test_plain_json_writes_what_the_strict_parser_refuses():
    text = json.dumps({"x": math.nan})
    with pytest.raises(ValueError, match="NaN"):
        loads_strict(text)


def test_numpy_scalars_and_tuples():
    assert sanitize({"i": np.int64(3), "b": np.bool_(True), "t": (1, 2)}) == {"i": 3, "b": True, "t": [1, 2]}


def test_unknown_type_is_refused():
    with pytest.raises(TypeError, match="object"):
        dumps({"x": object()})


def test_write_json_names_its_producer(tmp_path):
    path = write_json(tmp_path / "x.json", {"v": float("inf")}, producer="unit test")
    data = loads_strict(path.read_text())
    assert data["v"] is None
    assert data["produced_by"].startswith("stackelberg-highway ") and data["produced_by"].endswith(": unit test")
