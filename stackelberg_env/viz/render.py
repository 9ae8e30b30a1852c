"""Top-down rendering: a numpy rasterizer for ``rgb_array`` and a matplotlib window for ``human``.

The view follows the host; the x-axis spans ``span_m`` metres of road.
Colours: host blue, aggressive red, normal amber, cautious green, any other
style grey; the host's planned path is drawn as white dots, an announced lane
change as a yellow bar on that side of the host.
"""

from __future__ import annotations

import numpy as np

from stackelberg_env.sim.world import World

__all__ = ["render_frame", "HumanWindow", "STYLE_COLOURS"]

STYLE_COLOURS = {"aggressive": (220, 50, 47), "normal": (240, 170, 0), "cautious": (60, 170, 80)}
_HOST = (40, 110, 230)
_ROAD = (70, 70, 74)
_GRASS = (40, 90, 40)
_MARK = (235, 235, 235)


def _fill_polygon(img: np.ndarray, poly_px: np.ndarray, colour: tuple[int, int, int]) -> None:
    h, w, _ = img.shape
    x0, y0 = np.floor(poly_px.min(axis=0)).astype(int)
    x1, y1 = np.ceil(poly_px.max(axis=0)).astype(int)
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w - 1), min(y1, h - 1)
    if x1 < x0 or y1 < y0:
        return
    xs, ys = np.meshgrid(np.arange(x0, x1 + 1) + 0.5, np.arange(y0, y1 + 1) + 0.5)
    inside = np.ones_like(xs, dtype=bool)
    n = len(poly_px)
    sign = None
    for k in range(n):
        ax, ay = poly_px[k]
        bx, by = poly_px[(k + 1) % n]
        cross = (bx - ax) * (ys - ay) - (by - ay) * (xs - ax)
        s = np.sign(np.sum((bx - ax) * (poly_px[:, 1] - ay) - (by - ay) * (poly_px[:, 0] - ax)))
        sign = s if s != 0 else (sign or 1.0)
        inside &= cross * sign >= 0
    img[y0 : y1 + 1, x0 : x1 + 1][inside] = colour


def render_frame(
    world: World,
    plan_states: np.ndarray | None = None,
    intention: tuple[int, ...] = (),
    width: int = 960,
    span_m: float = 120.0,
    margin_m: float = 3.0,
) -> np.ndarray:
    """A uint8 (H, W, 3) top-down image centred ahead of the host."""
    scale = width / span_m
    road_w = world.road.width
    height = int(np.ceil((road_w + 2 * margin_m) * scale))
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = _GRASS
    x_left = world.x[0] - span_m / 3.0

    def to_px(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.stack([(x - x_left) * scale, (road_w + margin_m - y) * scale], axis=-1)

    top, bottom = int(margin_m * scale), int((margin_m + road_w) * scale)
    img[top:bottom] = _ROAD
    for k in range(world.road.n_lanes + 1):
        row = int(round((road_w + margin_m - k * world.road.lane_width) * scale))
        row = min(max(row, 0), height - 1)
        if k in (0, world.road.n_lanes):
            img[max(row - 1, 0) : row + 1] = _MARK
        else:
            xs = np.arange(width)
            dash = (((xs / scale + x_left) % 12.0) < 6.0)
            img[row, dash] = _MARK
    for i in range(world.n):
        c, s = np.cos(world.phi[i]), np.sin(world.phi[i])
        hl, hw = 0.5 * world.length[i], 0.5 * world.width[i]
        local = np.array([[hl, hw], [hl, -hw], [-hl, -hw], [-hl, hw]])
        corners = local @ np.array([[c, -s], [s, c]]).T + np.array([world.x[i], world.y[i]])
        colour = _HOST if i == 0 else STYLE_COLOURS.get(world.styles[i].name, (150, 150, 150))
        _fill_polygon(img, to_px(corners[:, 0], corners[:, 1]), colour)
    for side in intention:
        bar_y = world.y[0] - side * 0.5 * world.width[0]
        px = to_px(np.array([world.x[0] - 1.0, world.x[0] + 1.0]), np.array([bar_y, bar_y]))
        r = int(np.clip(px[0, 1], 0, height - 1))
        img[max(r - 1, 0) : r + 2, int(max(px[0, 0], 0)) : int(min(px[1, 0], width))] = (250, 220, 40)
    if plan_states is not None and len(plan_states):
        pts = to_px(np.asarray(plan_states)[:, 2], np.asarray(plan_states)[:, 3]).astype(int)
        ok = (pts[:, 0] >= 0) & (pts[:, 0] < width) & (pts[:, 1] >= 0) & (pts[:, 1] < height)
        img[pts[ok, 1], pts[ok, 0]] = (255, 255, 255)
    return img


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
    (``_command``) on the class it is mixed into.
    """

    _renderer: "HumanWindow | None" = None

    def render(self, plan_states: np.ndarray | None = None) -> np.ndarray | None:
        """rgb_array: the frame (H, W, 3) uint8; human: shows it in a window; None without a render_mode."""
        if self.render_mode is None:
            import gymnasium

            gymnasium.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        frame = render_frame(self.world, plan_states=plan_states, intention=self._command.intention)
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
