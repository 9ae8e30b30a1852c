import numpy as np
import pytest

from planners.potential_field import (
    RoadField,
    VehicleFieldSource,
    combined_potential,
    combined_potential_gradient,
    road_potential,
    road_potential_gradient,
    vehicle_potential,
    vehicle_potential_gradient,
)
from styles import get_style

NORMAL = get_style("normal").field


def test_field_finite_nonnegative_everywhere_including_own_centre():
    xs, ys = np.meshgrid(np.linspace(-40, 40, 161), np.linspace(-6, 6, 49))
    p = vehicle_potential(xs, ys, 0.0, 0.0, 15.0, NORMAL)
    assert np.all(np.isfinite(p)) and np.all(p >= 0)
    assert vehicle_potential(0.0, 0.0, 0.0, 0.0, 15.0, NORMAL) == pytest.approx(NORMAL.amplitude)
    gx, gy = vehicle_potential_gradient(0.0, 0.0, 0.0, 0.0, 15.0, NORMAL)
    assert gx == 0.0 and gy == 0.0


def test_symmetric_about_lateral_axis():
    x = np.linspace(-30, 30, 61)
    for dy in (0.5, 1.3, 3.0):
        np.testing.assert_allclose(vehicle_potential(x, dy, 0.0, 0.0, 12.0, NORMAL), vehicle_potential(x, -dy, 0.0, 0.0, 12.0, NORMAL))


def test_fig6_style_ordering_ahead_of_vehicle():
    vals = [float(vehicle_potential(8.0, 0.3, 0.0, 0.0, 15.0, get_style(s).field)) for s in ("aggressive", "normal", "cautious")]
    assert vals[0] > vals[1] > vals[2]


def test_speed_stretches_field_forward():
    ahead_slow = vehicle_potential(6.0, 0.0, 0.0, 0.0, 0.0, NORMAL)
    ahead_fast = vehicle_potential(6.0, 0.0, 0.0, 0.0, 25.0, NORMAL)
    behind_fast = vehicle_potential(-6.0, 0.0, 0.0, 0.0, 25.0, NORMAL)
    assert ahead_fast > ahead_slow > behind_fast


@pytest.mark.parametrize("point", [(3.0, 0.7), (-5.0, -1.1), (0.4, 2.0), (12.0, 0.05)])
def test_vehicle_gradient_matches_finite_differences(point):
    x, y = point
    h = 1e-6
    gx, gy = vehicle_potential_gradient(x, y, 0.0, 0.0, 14.0, NORMAL)
    fx = (vehicle_potential(x + h, y, 0, 0, 14.0, NORMAL) - vehicle_potential(x - h, y, 0, 0, 14.0, NORMAL)) / (2 * h)
    fy = (vehicle_potential(x, y + h, 0, 0, 14.0, NORMAL) - vehicle_potential(x, y - h, 0, 0, 14.0, NORMAL)) / (2 * h)
    assert gx == pytest.approx(float(fx), rel=1e-5, abs=1e-9)
    assert gy == pytest.approx(float(fy), rel=1e-5, abs=1e-9)


def test_road_field_largest_at_edges_and_gradient():
    road = RoadField(3)
    y = np.linspace(0, road.width, 301)
    p = road_potential(y, road)
    assert p[0] == pytest.approx(p.max()) or p[-1] == pytest.approx(p.max())
    mark = road_potential(road.lane_width, road)
    centre = road_potential(road.lane_center(2), road)
    assert p[0] > mark > centre
    for yy in (0.7, 2.0, 5.9, 9.1):
        h = 1e-6
        fd = (road_potential(yy + h, road) - road_potential(yy - h, road)) / (2 * h)
        assert road_potential_gradient(yy, road) == pytest.approx(float(fd), rel=1e-5)
    assert road_potential(-1.0, road) > p[0]  # keeps rising off the road


def test_combined_field_sums_and_gradients():
    road = RoadField(2)
    src = VehicleFieldSource(np.array([10.0, 30.0]), np.array([1.75, 5.25]), np.array([15.0, 12.0]), (NORMAL, get_style("aggressive").field))
    x, y = np.array([12.0, 25.0]), np.array([2.0, 5.0])
    expected = road_potential(y, road) + sum(
        vehicle_potential(x, y, src.x[i], src.y[i], src.v[i], s) for i, s in enumerate(src.shapes)
    )
    np.testing.assert_allclose(combined_potential(x, y, src, road), expected)
    gx, gy = combined_potential_gradient(x, y, src, road)
    h = 1e-6
    np.testing.assert_allclose(gx, (combined_potential(x + h, y, src, road) - combined_potential(x - h, y, src, road)) / (2 * h), rtol=1e-5)
    np.testing.assert_allclose(gy, (combined_potential(x, y + h, src, road) - combined_potential(x, y - h, src, road)) / (2 * h), rtol=1e-5)


@pytest.mark.parametrize("kwargs, field", [(dict(n_lanes=0), "n_lanes"), (dict(n_lanes=2, lane_width=-1.0), "lane_width"), (dict(n_lanes=2, edge_amplitude=0.01), "edge_amplitude")])
def test_bad_road_parameters(kwargs, field):
    with pytest.raises(ValueError, match=field):
        RoadField(**kwargs)


def test_the_field_kernels_import_nothing_of_the_reference_module():
    """potential_field calls planners.kernels (one direction): kernels.py imports no name of
    potential_field and reads no private field of its types; the reference packs what it needs."""
    import ast
    from pathlib import Path

    from planners import kernels, potential_field

    tree = ast.parse(Path(kernels.__file__).read_text(encoding="utf-8"))
    imported = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module]
    imported += [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    assert not [m for m in imported if "potential_field" in m], imported
    source = VehicleFieldSource(np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)), (NORMAL,))
    theirs = {name for name in [*vars(source), *vars(potential_field)] if name.startswith("_") and not name.startswith("__")}
    assert {"_consts", "_unit_b", "_S_EPS", "_road_lines"} <= theirs
    read = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)} | {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    assert not read & theirs, f"kernels.py reads {sorted(read & theirs)} of potential_field"
    assert "kernels" in {a.asname or a.name for n in ast.walk(ast.parse(Path(potential_field.__file__).read_text())) if isinstance(n, ast.ImportFrom) for a in n.names}


def test_the_field_entry_gives_the_same_bits_on_either_backend():
    from planners import kernels
    from planners.potential_field import combined_potential_and_gradient

    road = RoadField(n_lanes=3)
    rng = np.random.default_rng(3)
    x, y = rng.uniform(-30, 30, 12), rng.uniform(0, road.width, 12)
    shapes = (get_style("aggressive").field, get_style("cautious").field)
    vehicles = VehicleFieldSource(rng.uniform(-30, 30, (2, 12)), rng.uniform(0, road.width, (2, 12)), rng.uniform(5, 30, (2, 12)), shapes)
    for obstacles in (None, vehicles):
        with kernels.using("numpy"):
            reference = combined_potential_and_gradient(x, y, obstacles, road)
        with kernels.using("auto"):
            chosen = combined_potential_and_gradient(x, y, obstacles, road)
        for a, b in zip(chosen, reference):
            assert a.tobytes() == b.tobytes()
