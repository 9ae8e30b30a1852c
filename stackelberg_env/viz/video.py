"""Videos of episodes: :func:`save_video` (GIF with Pillow, MP4 with imageio when it is installed),
:class:`FrameRecorder` (collect ``env.render()`` frames from any loop) and :func:`record_episode`
(one closed-loop episode, as :func:`~stackelberg_env.rollout.episode.run_episode` plays it, with a
frame per cycle showing the host's decision and planned path).

    from stackelberg_env.viz.video import record_episode, save_video
    tr, frames = record_episode("case1", {"V2": "normal"})
    save_video(frames, "case1.gif")
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["save_video", "check_video_path", "FrameRecorder", "record_episode", "record_env_episode", "VIDEO_SUFFIXES", "MIN_FPS", "MAX_FPS"]

VIDEO_SUFFIXES = (".gif", ".mp4")
MIN_FPS, MAX_FPS = 0.1, 100.0  # frames per second save_video writes


def _check_frames(frames: Sequence[np.ndarray]) -> list[np.ndarray]:
    frames = [np.asarray(f) for f in frames]
    if not frames:
        raise ValueError("save_video needs at least one frame, got none")
    shape = frames[0].shape
    for k, f in enumerate(frames):
        if f.dtype != np.uint8 or f.ndim != 3 or f.shape[2] != 3:
            raise ValueError(f"frame {k} must be a uint8 (H, W, 3) array, got {f.dtype} {f.shape}")
        if f.shape != shape:
            raise ValueError(f"frame {k} has shape {f.shape}, frame 0 has {shape}: all frames must have one size")
    return frames


def check_video_path(path: "str | Path") -> Path:
    """``path`` as a video file this machine can write: a known suffix, and for ``.mp4`` an
    importable imageio (checked before an episode is run, so a long run does not fail at the end)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"video file {p} must end in one of {list(VIDEO_SUFFIXES)}, got {suffix or 'no suffix'!r}")
    if suffix == ".mp4":
        try:
            import imageio.v2  # noqa: F401
        except ImportError:
            raise ValueError(f"writing {p} needs imageio with ffmpeg (pip install 'imageio[ffmpeg]'); or write a .gif") from None
    return p


def save_video(frames: Sequence[np.ndarray], path: "str | Path", fps: float = 10.0) -> Path:
    """Write ``frames`` (uint8 (H, W, 3) arrays) to ``path`` at ``fps`` frames per second [1/s].

    ``.gif``: Pillow (installed with matplotlib), looping. ``.mp4``: imageio with its ffmpeg plugin,
    if importable (``pip install imageio[ffmpeg]``); otherwise a ValueError says so.
    """
    p = check_video_path(path)
    suffix = p.suffix.lower()
    if not (isinstance(fps, (int, float)) and not isinstance(fps, bool) and MIN_FPS <= fps <= MAX_FPS):
        raise ValueError(f"fps must be a number in [{MIN_FPS:g}, {MAX_FPS:g}] frames per second, got {fps!r}")
    frames = _check_frames(frames)
    if suffix == ".gif":
        from PIL import Image

        # a fast palette per frame (the frames hold few colours); about 3x faster than Pillow's default
        images = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE) for f in frames]
        # GIF frame durations are whole milliseconds
        images[0].save(p, save_all=True, append_images=images[1:], duration=int(round(1000.0 / fps)), loop=0, optimize=False)
        return p
    import imageio.v2 as imageio

    try:
        imageio.mimwrite(p, frames, fps=fps, macro_block_size=1)
    except Exception as exc:  # imageio without its ffmpeg backend raises several kinds of errors
        raise ValueError(f"writing {p} failed ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}); install 'imageio[ffmpeg]' or write a .gif") from None
    return p


class FrameRecorder:
    """Collects ``env.render()`` frames from any loop: call :meth:`capture` where you want a frame,
    then :meth:`save`. The env must have ``render_mode="rgb_array"``.

        rec = FrameRecorder(env)
        for agent in env.agent_iter():
            ...
            env.step(action)
            rec.capture()
        rec.save("episode.gif")
    """

    def __init__(self, env: Any, every: int = 1) -> None:
        mode = getattr(env, "render_mode", None)
        if mode != "rgb_array":
            raise ValueError(f"FrameRecorder needs an env with render_mode='rgb_array', got {mode!r}")
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise ValueError(f"every must be an integer >= 1 (keep one frame in every), got {every!r}")
        self.env = env
        self.every = every
        self.frames: list[np.ndarray] = []
        self._calls = 0

    def capture(self) -> None:
        """Render the env now (kept if this is the first of each ``every`` calls)."""
        if self._calls % self.every == 0:
            self.frames.append(self.env.render())
        self._calls += 1

    def save(self, path: "str | Path", fps: float | None = None) -> Path:
        """Write the frames (``fps`` default: the env's ``metadata["render_fps"]`` / ``every``)."""
        if fps is None:
            fps = float(getattr(self.env, "metadata", {}).get("render_fps", 10)) / self.every
        return save_video(self.frames, path, fps)


def record_episode(
    scenario: Any,
    styles: Mapping[str, Any] | None = None,
    follower_policies: Mapping[str, Any] | None = None,
    seed: int = 0,
    every: int = 1,
    render_options: Mapping[str, Any] | None = None,
    anticipate: bool = True,
    **env_kwargs: Any,
) -> tuple[Any, list[np.ndarray]]:
    """Run one episode as :func:`~stackelberg_env.rollout.episode.run_episode` does and render a frame
    at the start of every ``every``-th cycle, after the host has decided (so the frame shows its
    decision, announcement and plan). Returns ``(trajectory, frames)``.

    The arguments are those of ``run_episode`` (``env_kwargs``: game_config, mpc_config,
    max_steps, follower_actions, host_model, host_options, follower_model, infer_styles,
    inference, observation) plus ``every`` and ``render_options`` (see
    :class:`~stackelberg_env.viz.render.RenderOptions`). It plays the episode with run_episode's own
    loop (:func:`~stackelberg_env.rollout.episode.play_episode`), so the trajectory is the same.
    """
    from stackelberg_env.envs.aec import raw_env
    from stackelberg_env.envs.host_spec import HostSpec

    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every must be an integer >= 1 (one frame every that many cycles), got {every!r}")
    host, env_kwargs = HostSpec.split(env_kwargs)
    env = raw_env(scenario=scenario, styles=styles, render_mode="rgb_array", render_options=render_options, **env_kwargs)
    return record_env_episode(env, follower_policies, seed=seed, every=every, anticipate=anticipate, host=host)


def record_env_episode(
    env: Any, follower_policies: Mapping[str, Any] | None = None, seed: int = 0, every: int = 1, anticipate: bool = True, host: Any = None
) -> tuple[Any, list[np.ndarray]]:
    """:func:`record_episode` on an existing environment (``render_mode="rgb_array"``; ``host``: the
    host model, a :class:`~stackelberg_env.envs.host_spec.HostSpec`, default the Stackelberg leader).
    An exception carrying ``partial_trajectory`` (a failing policy's) gets the frames so far as ``partial_frames``."""
    from stackelberg_env.rollout.episode import play_episode

    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every must be an integer >= 1 (one frame every that many cycles), got {every!r}")
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError(f"record_env_episode needs an env with render_mode='rgb_array', got {getattr(env, 'render_mode', None)!r}")
    frames: list[np.ndarray] = []

    def frame(env, step, cycle: int) -> None:
        if cycle % every == 0:
            # the host's command is committed now: the frame shows it with the world it acts on
            env.show_host_step(step)
            frames.append(env.render())

    try:
        tr = play_episode(env, follower_policies, seed=seed, anticipate=anticipate, on_host_step=frame, host=host)
    except Exception as exc:
        if hasattr(exc, "partial_trajectory"):  # a failing plugged-in policy: the frames up to there
            exc.partial_frames = frames
        raise
    if env.world is not None:
        frames.append(env.render())  # the final state
    return tr, frames
