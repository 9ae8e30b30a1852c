"""Top-down rendering of the env: :func:`render_frame` (an RGB array drawn with Pillow), a matplotlib
window for ``render_mode="human"``, and :class:`RenderMixin` (``render()`` / ``close()`` of raw_env).

What a frame shows
------------------
* The road (lane 1 = leftmost = top of the image, as in the paper; +Y points up, i.e. to the left
  of the direction of travel), lane marks, and every vehicle as its rotated footprint, in its
  identity colour (:func:`vehicle_colour`: the host blue, V1 orange, V2 green, ..., the same
  colours as the figures) or, with ``colour_by="style"``, in its style colour
  (:data:`STYLE_COLOURS`). Labels above the vehicles give their names.
* The host's announced lane change: a yellow bar on that side of the host.
* The host's planned MPC path (``plan_states``, rows [v, phi, X, Y]): a cyan polyline with dots
  (:data:`PLAN_COLOUR`) and the time ahead at whole seconds, drawn under the vehicles; a vehicle
  whose present footprint the path runs through gets outlines where it will be at those seconds
  (constant speed), so a plan through the car ahead's present position does not read as a
  collision: that car has moved on by the time the host gets there.
* A HUD band on top: time, the host's decision (alpha -1 = change left, 0 = keep, +1 = change
  right), its a_x and announcement and the plan's source; each vehicle's name, style (abbreviated)
  and speed.
* A distance scale in the bottom verge.
* Optionally the potential field of eq. (31) seen by the host (obstacle vehicles + road), as a
  magenta tint whose opacity grows with P.

The view follows the host: ``span_m`` metres of road are visible, ``behind_fraction`` of them
behind the host. All options are fields of :class:`RenderOptions`, reachable from
``raw_env(render_options={...})``.

This module lives with the environment (``render()`` is part of the env's API, as in highway-env's
``envs/common/graphics.py``); :mod:`stackelberg_env.viz.render` is the older path of the same names.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any, Mapping

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from stackelberg_env.envs.render_road import RoadView, draw_road, draw_road_marks, view_margins
from stackelberg_env.sim.world import World

__all__ = [
    "render_frame",
    "RenderOptions",
    "HumanWindow",
    "RenderMixin",
    "STYLE_COLOURS",
    "HOST_COLOUR",
    "PLAN_COLOUR",
    "IDENTITY_COLOURS",
    "vehicle_colour",
]

STYLE_COLOURS = {"aggressive": (220, 50, 47), "normal": (240, 170, 0), "cautious": (60, 170, 80)}
HOST_COLOUR = (40, 110, 230)
PLAN_COLOUR = (0, 230, 255)
# Colour of V1, V2, ... (tab10 without its blue, which is the host's): one colour per vehicle in
# every frame and figure.
IDENTITY_COLOURS = (
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (188, 189, 34),
    (23, 190, 207),
    (127, 127, 127),
)
_ROAD = (70, 70, 74)
_GRASS = (40, 90, 40)
_MARK = (235, 235, 235)
_HUD_BG = (24, 24, 28)
_HUD_TEXT = (240, 240, 240)
_SIGNAL = (250, 220, 40)
_FIELD_TINT = np.array([255, 60, 200], dtype=float)
_DECISIONS = {-1: "change left", 0: "keep lane", 1: "change right"}
HUD_HEIGHT = 44  # px of the text band on top (two rows of 15 px text)


def vehicle_colour(name: str, index: int) -> tuple[int, int, int]:
    """Identity colour (RGB 0-255) of a vehicle: the host (``index`` 0) blue; ``V<k>`` the k-th colour
    of :data:`IDENTITY_COLOURS`; any other name the colour of its scenario position ``index``."""
    if index == 0:
        return HOST_COLOUR
    m = re.fullmatch(r"V(\d+)", name)
    k = int(m.group(1)) if m and int(m.group(1)) >= 1 else index
    return IDENTITY_COLOURS[(k - 1) % len(IDENTITY_COLOURS)]


@dataclass(frozen=True)
class RenderOptions:
    """How :func:`render_frame` draws a frame.

    width : image width [px], 200-4000 (default 1280: with ``span_m`` 90 m, 14 px per m, a
        two-lane frame 1280 x 230 px in which names and the HUD read at full size)
    span_m : visible length of road [m], 10-2000 (default 90: 72 m ahead of the host, more than
        its plan's 3 s at 20 m/s)
    behind_fraction : share of ``span_m`` shown behind the host, in [0, 1) (default 0.2)
    margin_m : verge drawn above and below the road [m], 0-50
    hud : draw the text band (time, decision, speeds) on top
    labels : draw each vehicle's name above it
    plan : draw the host's planned path when one is given
    field : tint the road with the potential field of eq. (31) (slower: about a few ms a frame)
    scale_bar : draw a distance scale in the bottom verge
    colour_by : "identity" (one colour per vehicle, as in the figures) or "style"
    """

    width: int = 1280
    span_m: float = 90.0
    behind_fraction: float = 0.2
    margin_m: float = 3.0
    hud: bool = True
    labels: bool = True
    plan: bool = True
    field: bool = False
    scale_bar: bool = True
    colour_by: str = "identity"

    def __post_init__(self) -> None:
        if isinstance(self.width, bool) or not isinstance(self.width, (int, np.integer)) or not 200 <= self.width <= 4000:
            raise ValueError(f"render option width must be an integer in [200, 4000] px, got {self.width!r}")
        checks = (("span_m", 10.0, 2000.0, True), ("behind_fraction", 0.0, 1.0, False), ("margin_m", 0.0, 50.0, True))
        for name, lo, hi, hi_inclusive in checks:
            value = getattr(self, name)
            ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool) and np.isfinite(value)
            ok = ok and lo <= value and (value <= hi if hi_inclusive else value < hi)
            if not ok:
                bracket = "]" if hi_inclusive else ")"
                raise ValueError(f"render option {name} must be a number in [{lo:g}, {hi:g}{bracket}, got {value!r}")
        for name in ("hud", "labels", "plan", "field", "scale_bar"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ValueError(f"render option {name} must be True or False, got {getattr(self, name)!r}")
        if self.colour_by not in ("identity", "style"):
            raise ValueError(f"render option colour_by must be 'identity' or 'style', got {self.colour_by!r}")

    @classmethod
    def from_mapping(cls, options: "Mapping[str, Any] | RenderOptions | None") -> "RenderOptions":
        """Options from a mapping (unknown keys are refused, naming the allowed ones)."""
        if options is None:
            return cls()
        if isinstance(options, RenderOptions):
            return options
        if not isinstance(options, Mapping):
            raise ValueError(f"render_options must be a mapping or RenderOptions, got {type(options).__name__}")
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(options) - set(allowed))
        if unknown:
            raise ValueError(f"render_options has unknown keys {unknown}; allowed: {allowed}")
        return cls(**dict(options))


@lru_cache(maxsize=8)
def _font(size: int) -> ImageFont.ImageFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _nice_length(target: float) -> float:
    """A round length (1, 2, 5 x 10^k m) close to ``target`` [m]."""
    exp = np.floor(np.log10(max(target, 1e-9)))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10**exp >= target * 0.7:
            return float(m * 10**exp)
    return float(10 ** (exp + 1))


def _field_tint(world: World, x_left: float, scale: float, top_px: int, height: int, width: int, road_top_m: float) -> np.ndarray:
    """(height, width) opacity in [0, 0.65] of the eq. (31) field over the drawing area."""
    from planners.potential_field import VehicleFieldSource, combined_potential

    step = 4
    cols = (np.arange(0, width, step) + 0.5 * step) / scale + x_left
    rows = road_top_m - (np.arange(0, height, step) + 0.5 * step) / scale
    X, Y = np.meshgrid(cols, rows)
    src = None
    if world.n > 1:
        src = VehicleFieldSource(world.x[1:], world.y[1:], world.v[1:], tuple(s.field for s in world.styles[1:]))
    p = combined_potential(X, Y, src, world.road)
    alpha = 0.65 * np.clip(p / 1.2, 0.0, 1.0)
    return np.repeat(np.repeat(alpha, step, axis=0), step, axis=1)[:height, :width]


@dataclass(frozen=True)
class _Canvas:
    """One frame being drawn: the Pillow drawer and the world-to-pixel map."""

    draw: Any
    opt: "RenderOptions"
    width: int
    height: int
    hud_h: int
    scale: float  # px per m
    x_left: float  # X [m] at the left edge
    road_top_m: float  # Y [m] at the top row of the scene
    small: Any
    view: Any = None  # a render_road.RoadView on a road with a geometry (curves, lane ends), else None

    def to_px(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Pixels of road points (X, Y) = (s, d); through the road's view when it has a geometry."""
        if self.view is not None:
            x, y = self.view.local(x, y)
        return self.to_local_px(x, y)

    def to_local_px(self, u: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Pixels of frame points (u, w) [m] (the road's own coordinates on a straight road)."""
        return np.stack([(np.asarray(u) - self.x_left) * self.scale, self.hud_h + (self.road_top_m - np.asarray(w)) * self.scale], axis=-1)


def _draw_lanes(cv: _Canvas, world: World) -> None:
    for k in range(world.road.n_lanes + 1):
        row = cv.hud_h + (cv.road_top_m - k * world.road.lane_width) * cv.scale
        if k in (0, world.road.n_lanes):
            cv.draw.line([(0, row), (cv.width, row)], fill=_MARK, width=2)
        else:
            start = np.floor(cv.x_left / 12.0) * 12.0
            for x0 in np.arange(start, cv.x_left + cv.opt.span_m + 12.0, 12.0):
                p = cv.to_px(np.array([x0, x0 + 6.0]), np.array([0.0, 0.0]))
                cv.draw.line([(p[0, 0], row), (p[1, 0], row)], fill=_MARK, width=1)


def _draw_vehicles(cv: _Canvas, world: World, intention: tuple[int, ...]) -> None:
    for i in range(world.n):
        c, s = np.cos(world.phi[i]), np.sin(world.phi[i])
        hl, hw = 0.5 * world.length[i], 0.5 * world.width[i]
        local = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]])
        corners = local @ np.array([[c, -s], [s, c]]).T + np.array([world.x[i], world.y[i]])
        if cv.opt.colour_by == "style" and i > 0:
            colour = STYLE_COLOURS.get(world.styles[i].name, (150, 150, 150))
        else:
            colour = vehicle_colour(world.names[i], i)
        poly = cv.to_px(corners[:, 0], corners[:, 1])
        cv.draw.polygon([tuple(p) for p in poly], fill=colour, outline=(15, 15, 15))
        if cv.opt.labels:
            cx, cy = poly[:, 0].mean(), poly[:, 1].min()
            if -20 < cx < cv.width + 20:
                cv.draw.text((cx, cy - 1), world.names[i], fill=_HUD_TEXT, font=cv.small, anchor="md")
    for side in intention:
        bar_y = world.y[0] - side * 0.5 * world.width[0]
        px = cv.to_px(np.array([world.x[0] - 1.0, world.x[0] + 1.0]), np.array([bar_y, bar_y]))
        cv.draw.line([tuple(px[0]), tuple(px[1])], fill=_SIGNAL, width=3)


def _draw_plan(cv: _Canvas, plan_states: np.ndarray, plan_dt: float) -> None:
    """The host's planned path, drawn under the vehicles (it never paints over a car's body), with
    a dot every step of ``plan_dt`` [s] and the time ahead ("+1 s", ...) at whole seconds."""
    states = np.asarray(plan_states, dtype=float)
    ok = np.isfinite(states[:, 2]) & np.isfinite(states[:, 3])
    pts = [tuple(p) for p in cv.to_px(states[ok, 2], states[ok, 3])]
    if len(pts) > 1:
        cv.draw.line(pts, fill=PLAN_COLOUR, width=3)
    for p in pts[:: max(1, len(pts) // 10)]:
        cv.draw.ellipse([p[0] - 3, p[1] - 3, p[0] + 3, p[1] + 3], fill=PLAN_COLOUR)
    steps = np.flatnonzero(ok)
    per_second = max(1, int(round(1.0 / plan_dt)))
    for k, p in zip(steps, pts):
        if k and k % per_second == 0:
            cv.draw.text((p[0], p[1] + 4), f"+{k * plan_dt:.0f} s", fill=PLAN_COLOUR, font=cv.small, anchor="ma")


def _in_the_way(world: World, plan_states: np.ndarray) -> list[int]:
    """The vehicles whose present footprint the host's planned path runs through (read alone, the
    path would look like a collision with them)."""
    states = np.asarray(plan_states, dtype=float)
    px, py = states[:, 2], states[:, 3]
    hit = []
    for i in range(1, world.n):
        near_x = np.abs(px - world.x[i]) <= 0.5 * (world.length[i] + world.length[0])
        near_y = np.abs(py - world.y[i]) <= 0.5 * (world.width[i] + world.width[0])
        if np.any(near_x & near_y):
            hit.append(i)
    return hit


def _draw_ghosts(cv: _Canvas, world: World, plan_states: np.ndarray, plan_dt: float) -> None:
    """For every vehicle the plan runs through (:func:`_in_the_way`), its outline where it will be
    at each whole second of the plan ("+1 s", ..., at its present speed and heading), to be read
    against the plan's own "+1 s" marks: the car ahead has moved on by the time the host gets there."""
    horizon = (len(plan_states) - 1) * plan_dt
    for i in _in_the_way(world, plan_states):
        colour = vehicle_colour(world.names[i], i)
        hl, hw = 0.5 * world.length[i], 0.5 * world.width[i]
        for sec in range(1, int(horizon + 1e-9) + 1):
            dx, dy = world.v[i] * sec * np.cos(world.phi[i]), world.v[i] * sec * np.sin(world.phi[i])
            corners = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]]) + np.array([world.x[i] + dx, world.y[i] + dy])
            poly = cv.to_px(corners[:, 0], corners[:, 1])
            cv.draw.polygon([tuple(p) for p in poly], outline=colour, width=2)
            cv.draw.text((poly[:, 0].mean(), poly[:, 1].min() - 1), f"{world.names[i]} +{sec} s", fill=colour, font=cv.small, anchor="md")


def _draw_scale_bar(cv: _Canvas) -> None:
    length_m = _nice_length(cv.opt.span_m / 6.0)
    x0, y0 = 10, cv.height - max(4, int(cv.opt.margin_m * cv.scale * 0.35))
    cv.draw.line([(x0, y0), (x0 + length_m * cv.scale, y0)], fill=_MARK, width=2)
    for xe in (x0, x0 + length_m * cv.scale):
        cv.draw.line([(xe, y0 - 4), (xe, y0 + 1)], fill=_MARK, width=2)
    cv.draw.text((x0 + length_m * cv.scale + 6, y0), f"{length_m:g} m", fill=_MARK, font=cv.small, anchor="lm")


def _draw_hud(cv: _Canvas, world: World, intention: tuple[int, ...], decision, host_a_x, plan_source) -> None:
    draw = cv.draw
    draw.rectangle([0, 0, cv.width, cv.hud_h - 1], fill=_HUD_BG)
    parts = [f"t = {world.t:5.1f} s"]
    if decision is not None:
        parts.append(f"host decision: alpha {int(decision):+d} ({_DECISIONS.get(int(decision), '?')})")
    if host_a_x is not None:
        parts.append(f"a_x {host_a_x:+.1f} m/s^2")
    sides = ", ".join({-1: "left", 1: "right"}[s] for s in intention) or "none"
    parts.append(f"announces: {sides}")
    if plan_source is not None:
        parts.append(f"plan: {plan_source}")
    font = _font(15)
    draw.text((6, 3), "   ".join(parts), fill=_HUD_TEXT, font=font)
    note = "cyan: host's plan (+1 s ...); outlines: a car in its way at +1 s ..."
    limit = cv.width - (draw.textlength(note, font=cv.small) + 18 if cv.opt.plan else 0)
    x = 6.0
    for i in range(world.n):
        style = "" if i == 0 else f" {world.styles[i].name[:4]}."  # e.g. "aggr.": which style is which car
        text = f"{world.names[i]}{style} {world.v[i]:.1f} m/s"
        w_text = draw.textlength(text, font=font)
        if x + w_text + 14 > limit:
            draw.text((x, 23), "...", fill=_HUD_TEXT, font=font)
            break
        draw.rectangle([x, 27, x + 10, 37], fill=vehicle_colour(world.names[i], i))
        draw.text((x + 13, 23), text, fill=_HUD_TEXT, font=font)
        x += w_text + 26
    draw.text((cv.width - 6, 3), "lane 1 = top (leftmost)", fill=(170, 170, 170), font=cv.small, anchor="ra")
    if cv.opt.plan:
        draw.text((cv.width - 6, 24), note, fill=(170, 170, 170), font=cv.small, anchor="ra")


def render_frame(
    world: World,
    plan_states: np.ndarray | None = None,
    intention: tuple[int, ...] = (),
    options: "RenderOptions | Mapping[str, Any] | None" = None,
    decision: int | None = None,
    host_a_x: float | None = None,
    plan_source: str | None = None,
    plan_dt: float = 0.1,
) -> np.ndarray:
    """A uint8 (H, W, 3) top-down image of ``world`` (see the module docstring for what it shows).

    plan_states : the host's plan, rows [v, phi, X, Y] (m/s, rad, m, m) one ``plan_dt`` [s] apart
        (the MPC's sampling time), or None
    intention : the sides the host announces (-1 left, +1 right)
    options : :class:`RenderOptions` or a mapping of its fields
    decision, host_a_x, plan_source : the host's current decision alpha, a_x [m/s^2] and where its
        plan came from, written in the HUD when given
    """
    opt = RenderOptions.from_mapping(options)
    geometry = world.road.geometry
    if geometry is not None:
        return _render_on_geometry(world, plan_states, intention, opt, decision, host_a_x, plan_source, plan_dt)
    scale = opt.width / opt.span_m  # px per m
    road_w = world.road.width
    hud_h = HUD_HEIGHT if opt.hud else 0
    scene_h = int(np.ceil((road_w + 2 * opt.margin_m) * scale))
    height, width = hud_h + scene_h, opt.width
    x_left = float(world.x[0]) - opt.span_m * opt.behind_fraction
    road_top_m = road_w + opt.margin_m
    base = np.empty((height, width, 3), dtype=np.uint8)
    base[:] = _GRASS
    top, bottom = hud_h + int(round(opt.margin_m * scale)), hud_h + int(round((opt.margin_m + road_w) * scale))
    base[top:bottom] = _ROAD
    if opt.field:
        a = _field_tint(world, x_left, scale, hud_h, scene_h, width, road_top_m)[top - hud_h : bottom - hud_h, :, None]
        road = base[top:bottom].astype(float)  # the verges stay green: the tint shows the field on the road
        base[top:bottom] = np.round(road * (1.0 - a) + _FIELD_TINT * a).astype(np.uint8)
    img = Image.fromarray(base)
    cv = _Canvas(ImageDraw.Draw(img), opt, width, height, hud_h, scale, x_left, road_top_m, _font(13))
    _draw_lanes(cv, world)
    return _finish_frame(cv, img, world, plan_states, intention, decision, host_a_x, plan_source, plan_dt)


def _render_on_geometry(world: World, plan_states, intention, opt: "RenderOptions", decision, host_a_x, plan_source, plan_dt: float) -> np.ndarray:
    """:func:`render_frame` on a road with a geometry (:mod:`stackelberg_env.envs.render_road`): the
    plane turned to the host's road tangent, curves, lane ends and ramps drawn as they are."""
    geometry = world.road.geometry
    scale = opt.width / opt.span_m
    above, below = view_margins(geometry, opt.span_m, opt.behind_fraction)
    hud_h = HUD_HEIGHT if opt.hud else 0
    scene_h = int(np.ceil((world.road.width + 2 * opt.margin_m + above + below) * scale))
    height, width = hud_h + scene_h, opt.width
    x_left = float(world.x[0]) - opt.span_m * opt.behind_fraction
    road_top_m = world.road.width + opt.margin_m + above
    base = np.empty((height, width, 3), dtype=np.uint8)
    base[:] = _GRASS
    img = Image.fromarray(base)
    view = RoadView(geometry, float(world.x[0]))
    cv = _Canvas(ImageDraw.Draw(img), opt, width, height, hud_h, scale, x_left, road_top_m, _font(13), view)
    reach = opt.span_m + 2.0 * (above + below) + 20.0
    draw_road(cv, geometry, view, x_left - 20.0, x_left + reach)
    if opt.field:
        a = _field_tint_on_view(world, cv, scene_h)[:, :, None]
        arr = np.asarray(img, dtype=float)
        road = (np.abs(arr - np.array(_ROAD, dtype=float)).sum(axis=-1) < 1.0)[:, :, None]  # tint the road surface only
        img = Image.fromarray(np.where(road, np.round(arr * (1.0 - a) + _FIELD_TINT * a), arr).astype(np.uint8))
        cv = _Canvas(ImageDraw.Draw(img), opt, width, height, hud_h, scale, x_left, road_top_m, _font(13), view)
        draw_road_marks(cv, geometry, view, x_left - 20.0, x_left + reach)
    return _finish_frame(cv, img, world, plan_states, intention, decision, host_a_x, plan_source, plan_dt)


def _field_tint_on_view(world: World, cv: "_Canvas", scene_h: int) -> np.ndarray:
    """(height, width) opacity of the eq. (31) field over the whole frame, the pixels mapped back to
    road coordinates through the view (the HUD rows 0)."""
    from planners.potential_field import VehicleFieldSource, combined_potential

    step = 4
    u = (np.arange(0, cv.width, step) + 0.5 * step) / cv.scale + cv.x_left
    w = cv.road_top_m - (np.arange(0, scene_h, step) + 0.5 * step) / cv.scale
    U, W = np.meshgrid(u, w)
    s, d = cv.view.road(U, W)
    src = None
    if world.n > 1:
        src = VehicleFieldSource(world.x[1:], world.y[1:], world.v[1:], tuple(st.field for st in world.styles[1:]))
    alpha = 0.65 * np.clip(combined_potential(s, d, src, world.road) / 1.2, 0.0, 1.0)
    out = np.zeros((cv.height, cv.width))
    out[cv.hud_h :] = np.repeat(np.repeat(alpha, step, axis=0), step, axis=1)[:scene_h, : cv.width]
    return out


def _finish_frame(cv: "_Canvas", img, world: World, plan_states, intention, decision, host_a_x, plan_source, plan_dt: float) -> np.ndarray:
    """Plan, vehicles, scale bar and HUD on a frame whose road is drawn."""
    opt = cv.opt
    if opt.plan and plan_states is not None and len(plan_states):
        _draw_ghosts(cv, world, plan_states, plan_dt)
        _draw_plan(cv, plan_states, plan_dt)
    _draw_vehicles(cv, world, intention)
    if opt.scale_bar and opt.margin_m * cv.scale >= 8:
        _draw_scale_bar(cv)
    if opt.hud:
        _draw_hud(cv, world, intention, decision, host_a_x, plan_source)
    return np.asarray(img, dtype=np.uint8).copy()


class HumanWindow:
    """A matplotlib window that shows successive frames."""

    def __init__(self, fps: int) -> None:
        import matplotlib.pyplot as plt

        self._plt = plt
        self._fps = fps
        self._fig, self._ax = plt.subplots(figsize=(12, 3))
        self._ax.set_axis_off()
        self._im = None
        plt.ion()

    def show(self, frame: np.ndarray) -> None:
        if self._im is None:
            self._im = self._ax.imshow(frame)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        self._plt.pause(1.0 / self._fps)

    def close(self) -> None:
        self._plt.close(self._fig)


class RenderMixin:
    """``render()`` / ``close()`` of the AEC environment: top-down frames of ``self.world``.

    Needs ``render_mode``, ``world``, ``metadata["render_fps"]`` and the committed command
    (``_command``) on the class it is mixed into; ``render_options`` (a :class:`RenderOptions`) is
    used when present. A loop that plays the host tells the renderer about the host's step with
    :meth:`show_host_step` (the Stackelberg wrapper does so each cycle); ``render(plan_states=...)``
    overrides the plan of a single frame.
    """

    _renderer: "HumanWindow | None" = None
    _render_host: "dict[str, Any] | None" = None

    def show_host_step(self, step: Any) -> None:
        """Remember the host's current step for the HUD and the plan overlay: anything with
        ``decision.alpha`` and ``plan.states`` (rows [v, phi, X, Y]) and ``plan.source``, e.g. a
        :class:`~stackelberg_env.agents.host.stackelberg.HostStep`; None forgets it."""
        if step is None:
            self._render_host = None
            return
        plan = getattr(step, "plan", None)
        decision = getattr(step, "decision", None)
        self._render_host = {
            "t": float(self.world.t) if getattr(self, "world", None) is not None else None,
            "plan_states": None if plan is None else getattr(plan, "states", None),
            "plan_source": None if plan is None else getattr(plan, "source", None),
            "decision": None if decision is None else int(decision.alpha),
        }

    def render(self, plan_states: np.ndarray | None = None) -> np.ndarray | None:
        """rgb_array: the frame (H, W, 3) uint8; human: shows it in a window; None without a render_mode.

        plan_states : the host's plan to draw (rows [v, phi, X, Y]); default: the plan of the last
            step given to :meth:`show_host_step`, if any
        """
        if self.render_mode is None:
            import gymnasium

            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self.world is None:
            raise RuntimeError("call reset() before render()")
        host = self._render_host or {}
        if host.get("t") is not None and self.world.t < host["t"] - 1e-9:
            host = {}  # a step of an earlier episode (the env was reset since)
        command = self._command
        frame = render_frame(
            self.world,
            plan_states=plan_states if plan_states is not None else host.get("plan_states"),
            intention=command.intention,
            options=getattr(self, "render_options", None),
            decision=host.get("decision"),
            host_a_x=command.a_x,
            plan_source=host.get("plan_source"),
            plan_dt=float(getattr(getattr(self, "mpc_config", None), "dt", 0.1)),
        )
        if self.render_mode == "rgb_array":
            return frame
        if self._renderer is None:
            self._renderer = HumanWindow(self.metadata["render_fps"])
        self._renderer.show(frame)
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
