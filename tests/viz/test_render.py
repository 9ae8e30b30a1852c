"""Frames of the renderer: not blank, the host and its plan drawn, the HUD, the options."""

import numpy as np
import pytest

import stackelberg_env as se
from stackelberg_env.scenarios import get_scenario
from stackelberg_env.sim.world import world_from_scenario
from stackelberg_env.viz.render import HOST_COLOUR, HUD_HEIGHT, PLAN_COLOUR, STYLE_COLOURS, RenderOptions, render_frame, vehicle_colour


def _count(frame, colour):
    return int((frame == np.array(colour, dtype=np.uint8)).all(axis=-1).sum())


@pytest.fixture(scope="module")
def world():
    return world_from_scenario(get_scenario("case3", {"V2": "aggressive", "V4": "normal"}))


def _straight_plan(world, length_m=30.0, n=31):
    x0, y0 = world.x[0], world.y[0]
    return np.column_stack([np.full(n, 20.0), np.zeros(n), np.linspace(x0, x0 + length_m, n), np.full(n, y0)])


def test_frame_is_not_blank_and_shows_each_vehicle_in_its_colour(world):
    frame = render_frame(world)
    assert frame.dtype == np.uint8 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10
    for i, name in enumerate(world.names):
        assert _count(frame, vehicle_colour(name, i)) > 50, name


def test_host_area_matches_its_footprint(world):
    # default options: 1280 px for 90 m -> 14.2 px/m; a 4.8 m x 1.8 m car covers about 1750 px
    frame = render_frame(world, options={"hud": False, "labels": False})
    expected = world.length[0] * world.width[0] * (1280 / 90.0) ** 2
    assert 0.75 * expected < _count(frame, HOST_COLOUR) < 1.1 * expected
    # half the span doubles the scale: four times the pixels
    zoomed = render_frame(world, options={"hud": False, "labels": False, "span_m": 45.0})
    assert 3.4 < _count(zoomed, HOST_COLOUR) / _count(frame, HOST_COLOUR) < 4.6


def test_plan_is_drawn_only_when_given_and_spans_its_length(world):
    assert _count(render_frame(world), PLAN_COLOUR) == 0
    frame = render_frame(world, plan_states=_straight_plan(world))
    plan_px = (frame == np.array(PLAN_COLOUR, dtype=np.uint8)).all(axis=-1)
    cols = np.flatnonzero(plan_px[np.argmax(plan_px.sum(axis=1))])  # the path's row (not its "+1 s" labels)
    assert cols.size > 0
    # 30 m of plan at 1280 / 90 px/m, drawn under the vehicles: visible from the host's front
    # (2.4 m) to the rear of V1 (30 m ahead in the same lane, 27.6 m): 25.2 m, about 358 px
    assert 340 <= cols.max() - cols.min() <= 375
    assert _count(render_frame(world, plan_states=_straight_plan(world), options={"plan": False}), PLAN_COLOUR) == 0


def test_hud_band_holds_text_and_can_be_switched_off(world):
    on = render_frame(world, decision=-1, host_a_x=0.5, plan_source="optimal")
    off = render_frame(world, options={"hud": False})
    assert on.shape[0] == off.shape[0] + HUD_HEIGHT
    band = on[:HUD_HEIGHT]
    text = (band.astype(int).sum(axis=-1) > 400).sum()  # light text on the dark band
    assert text > 200
    # the decision text changes the band, not the scene
    other = render_frame(world, decision=1, host_a_x=0.5, plan_source="optimal")
    assert not np.array_equal(other[:HUD_HEIGHT], band)
    np.testing.assert_array_equal(other[HUD_HEIGHT:], on[HUD_HEIGHT:])


def test_width_option_and_style_colours(world):
    frame = render_frame(world, options={"width": 480})
    assert frame.shape[1] == 480
    by_style = render_frame(world, options={"colour_by": "style"})
    assert _count(by_style, STYLE_COLOURS["aggressive"]) > 50  # V2
    assert _count(by_style, HOST_COLOUR) > 50


def test_field_overlay_tints_the_road(world):
    plain = render_frame(world, options={"hud": False})
    tinted = render_frame(world, options={"hud": False, "field": True})
    assert plain.shape == tinted.shape
    changed = (plain != tinted).any(axis=-1)
    assert changed.mean() > 0.3


@pytest.mark.parametrize(
    "options, field",
    [({"width": 50}, "width"), ({"span_m": -1.0}, "span_m"), ({"behind_fraction": 1.0}, "behind_fraction"),
     ({"hud": "yes"}, "hud"), ({"colour_by": "speed"}, "colour_by"), ({"zoom": 2}, "zoom")],
)
def test_bad_options_are_refused_naming_the_field(options, field):
    with pytest.raises(ValueError, match=field):
        RenderOptions.from_mapping(options)
    with pytest.raises(ValueError, match=field):
        se.raw_env(render_mode="rgb_array", render_options=options)


def test_env_takes_render_options_from_its_constructor():
    e = se.raw_env(scenario="case1", render_mode="rgb_array", render_options={"width": 500, "hud": False})
    e.reset(seed=0)
    frame = e.render()
    assert frame.shape[1] == 500
    assert _count(frame, HOST_COLOUR) > 20


def test_wrapper_frames_show_the_hosts_plan_and_forget_it_on_reset():
    w = se.StackelbergWrapper(se.env(scenario="case1", styles={"V2": "normal"}, render_mode="rgb_array"))
    w.reset(seed=0)  # the wrapper has played the host's first turn
    frame = w.render()
    assert _count(frame, PLAN_COLOUR) > 30
    assert _count(frame, HOST_COLOUR) > 50
    raw = w.unwrapped
    raw.show_host_step(None)
    assert _count(raw.render(), PLAN_COLOUR) == 0
    # an explicit plan overrides
    assert _count(raw.render(plan_states=_straight_plan(raw.world)), PLAN_COLOUR) > 30


def test_a_plan_of_an_earlier_episode_is_not_drawn_after_a_reset():
    w = se.StackelbergWrapper(se.env(scenario="case1", render_mode="rgb_array"))
    w.reset(seed=0)
    for _ in range(30):
        agent = w.agent_selection
        w.step(None if (w.terminations[agent] or w.truncations[agent]) else w.unwrapped.encode_follower_action(0.0))
    raw = w.unwrapped
    assert raw.world.t > 1.0
    raw.reset(seed=0)  # the raw env alone: nobody told it about a new host step
    assert _count(raw.render(), PLAN_COLOUR) == 0


@pytest.mark.parametrize("side", [-1, 1])
def test_announcement_bar_is_on_the_announced_side(world, side):
    # +Y is left and is drawn up: a left announcement (-1) sits above the host's centre row
    frame = render_frame(world, intention=(side,), options={"hud": False, "labels": False})
    rows = np.flatnonzero((frame == np.array((250, 220, 40), dtype=np.uint8)).all(axis=-1).any(axis=1))
    assert rows.size > 0
    host_rows = np.flatnonzero((frame == np.array(HOST_COLOUR, dtype=np.uint8)).all(axis=-1).any(axis=1))
    centre = 0.5 * (host_rows.min() + host_rows.max())
    assert (rows.mean() < centre) == (side == -1)


def test_parallel_and_gymnasium_views_draw_the_plan_and_take_render_options():
    from stackelberg_env.envs.gym_follower import FollowerEnv
    from stackelberg_env.envs.parallel import parallel_env

    par = parallel_env(scenario="case1", render_mode="rgb_array", render_options={"width": 640})
    par.reset(seed=0)
    frame = par.render()
    assert frame.shape[1] == 640 and _count(frame, PLAN_COLOUR) > 20
    gym = FollowerEnv(scenario="case1", follower="V2", render_mode="rgb_array", render_options={"width": 640})
    gym.reset(seed=0)
    frame = gym.render()
    assert frame.shape[1] == 640 and _count(frame, PLAN_COLOUR) > 20


def test_hud_names_the_styles_and_the_scene_keeps_identity_colours():
    a = world_from_scenario(get_scenario("case1", {"V2": "aggressive"}))
    c = world_from_scenario(get_scenario("case1", {"V2": "cautious"}))
    fa, fc = render_frame(a), render_frame(c)
    assert not np.array_equal(fa[:HUD_HEIGHT], fc[:HUD_HEIGHT])  # the HUD says which style V2 has
    np.testing.assert_array_equal(fa[HUD_HEIGHT:], fc[HUD_HEIGHT:])  # the car keeps its colour whatever its style


def test_default_frame_is_a_size_that_reads(world):
    """Was 960 x 140 for two lanes (8 px per m, 11 px labels); now 1280 wide at 14 px per m."""
    two_lanes = world_from_scenario(get_scenario("case1"))
    frame = render_frame(two_lanes, decision=0, host_a_x=0.0, plan_source="optimal")
    assert frame.shape[1] >= 1280 and frame.shape[0] >= 220
    opt = RenderOptions()
    assert opt.width / opt.span_m >= 14.0
    # the host's plan (3 s at 20 m/s = 60 m) fits ahead of the host
    assert opt.span_m * (1.0 - opt.behind_fraction) >= 65.0


def _footprint_mask(frame_shape, world, i, opt, hud=0):
    """Pixels inside vehicle i's present footprint (phi = 0), in the renderer's world-to-pixel map."""
    scale = opt.width / opt.span_m
    x_left = world.x[0] - opt.span_m * opt.behind_fraction
    top = world.road.width + opt.margin_m
    cols = (np.arange(frame_shape[1]) + 0.5) / scale + x_left
    rows = top - (np.arange(frame_shape[0]) - hud + 0.5) / scale
    X, Y = np.meshgrid(cols, rows)
    inside = (np.abs(X - world.x[i]) < 0.5 * world.length[i] - 0.3) & (np.abs(Y - world.y[i]) < 0.5 * world.width[i] - 0.3)
    return inside


def test_a_plan_through_the_car_ahead_is_drawn_under_it_with_its_future_outlines():
    """A plan that runs through V1's present position: no plan pixel on V1's body (it used to be
    drawn over it), and V1's outline where it will be at +1 s, so it does not read as a collision."""
    from dataclasses import replace

    w = world_from_scenario(get_scenario("case1"))
    v1 = list(w.names).index("V1")
    colour = np.array(vehicle_colour("V1", v1), dtype=np.uint8)
    n = 31
    plan = np.column_stack([np.full(n, 20.0), np.zeros(n), np.linspace(w.x[0], w.x[v1] + 10.0, n), np.full(n, w.y[v1])])
    opt = RenderOptions(hud=False, labels=False)
    frame = render_frame(w, plan_states=plan, options=opt)
    body = frame[_footprint_mask(frame.shape, w, v1, opt)]
    assert not (body == np.array(PLAN_COLOUR, dtype=np.uint8)).all(axis=-1).any()  # the plan is under V1
    assert (body == colour).all(axis=-1).mean() > 0.95
    later = replace(w, x=w.x + np.where(np.arange(w.n) == v1, w.v, 0.0))  # V1 one second on
    inside = frame[_footprint_mask(frame.shape, later, v1, opt)]
    assert not (inside == colour).all(axis=-1).any()  # an outline, not a filled car
    scale = opt.width / opt.span_m
    col = int(round((later.x[v1] - 0.5 * w.length[v1] - (w.x[0] - opt.span_m * opt.behind_fraction)) * scale))
    row = int(round((w.road.width + opt.margin_m - w.y[v1]) * scale))
    assert (frame[row - 3:row + 4, col - 3:col + 4] == colour).all(axis=-1).any()  # its rear edge at +1 s
    # a plan that runs through nobody draws no outline: V1 is only its body
    short = render_frame(w, plan_states=_straight_plan(w, length_m=5.0, n=31), options=opt)
    plain = render_frame(w, options=opt)
    assert (short == colour).all(axis=-1).sum() == (plain == colour).all(axis=-1).sum()
