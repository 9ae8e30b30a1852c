import math

import pytest

from styles import PRESETS, DrivingStyle, FieldShape, Weights, get_style, register_style, resolve_style, style_names


@pytest.mark.parametrize(
    "name, expected",
    [("aggressive", (0.10, 0.10, 0.80)), ("normal", (0.50, 0.30, 0.20)), ("cautious", (0.70, 0.20, 0.10))],
)
def test_table_ii_presets(name, expected):
    w = get_style(name).weights
    assert (w.safety, w.comfort, w.efficiency) == pytest.approx(expected)


def test_lookup_is_case_insensitive_and_lists_presets():
    assert get_style("Aggressive") is PRESETS["aggressive"]
    assert {"aggressive", "normal", "cautious"} <= set(style_names())


def test_fig6_field_extent_ordering():
    a, n, c = (get_style(s).field for s in ("aggressive", "normal", "cautious"))
    assert a.rho_x > n.rho_x > c.rho_x
    assert a.rho_y == n.rho_y == c.rho_y


def test_unknown_style_names_the_allowed_values():
    with pytest.raises(ValueError, match="style must be one of"):
        get_style("reckless")


@pytest.mark.parametrize(
    "weights, field",
    [
        ((-0.1, 0.6, 0.5), "safety"),
        ((0.5, 0.5, 0.5), "sum to 1"),
        ((math.nan, 0.5, 0.5), "safety"),
        ((0.5, math.inf, 0.5), "comfort"),
    ],
)
def test_bad_weights_name_the_field(weights, field):
    with pytest.raises(ValueError, match=field):
        Weights(*weights)


@pytest.mark.parametrize("name", ["amplitude", "rho_x", "rho_y", "shape_b"])
def test_bad_field_shape_names_the_field(name):
    kwargs = dict(amplitude=1.0, rho_x=5.0, rho_y=1.0)
    kwargs[name] = -1.0
    with pytest.raises(ValueError, match=f"FieldShape.{name}"):
        FieldShape(**kwargs)


def test_user_style_registration_and_resolution():
    mine = DrivingStyle("timid_test", Weights(0.9, 0.05, 0.05), FieldShape(1.0, 4.0, 1.0))
    register_style(mine)
    assert get_style("timid_test") == mine
    assert resolve_style(mine) is mine
    assert resolve_style("timid_test") == mine
    with pytest.raises(ValueError, match="already registered"):
        register_style(mine)
    with pytest.raises(ValueError, match="preset"):
        register_style(DrivingStyle("normal", Weights(1.0, 0.0, 0.0)))


def test_with_weights_makes_a_validated_copy():
    s = get_style("normal").with_weights(0.2, 0.2, 0.6)
    assert s.weights.efficiency == pytest.approx(0.6)
    with pytest.raises(ValueError):
        get_style("normal").with_weights(0.2, 0.2, 0.2)
