"""Videos: GIFs with several frames, the episode recorder, refusals."""

import sys

import numpy as np
import pytest
from PIL import Image

import stackelberg_env as se
from stackelberg_env.viz.render import HOST_COLOUR, PLAN_COLOUR
from stackelberg_env.viz.video import FrameRecorder, record_episode, save_video


def _frames(n=3, shape=(20, 30, 3)):
    return [np.full(shape, 40 * k, dtype=np.uint8) for k in range(n)]


def test_gif_has_every_frame(tmp_path):
    p = save_video(_frames(4), tmp_path / "a.gif", fps=5)
    with Image.open(p) as im:
        assert im.n_frames == 4
        assert im.info["duration"] == 200


@pytest.mark.parametrize(
    "frames, path, match",
    [(_frames(), "a.avi", "must end in"), ([], "a.gif", "at least one"), ([np.zeros((5, 5), np.uint8)], "a.gif", "uint8"),
     ([np.zeros((5, 5, 3), np.uint8), np.zeros((6, 5, 3), np.uint8)], "a.gif", "one size")],
)
def test_bad_videos_are_refused(tmp_path, frames, path, match):
    with pytest.raises(ValueError, match=match):
        save_video(frames, tmp_path / path)


def test_mp4_without_imageio_says_what_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio", None)  # import imageio -> ImportError
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    with pytest.raises(ValueError, match="imageio"):
        save_video(_frames(), tmp_path / "a.mp4")


def test_record_episode_gives_run_episodes_trajectory_and_frames_with_the_plan():
    tr, frames = record_episode("case1", {"V2": "normal"}, every=10, max_steps=40)
    ref = se.run_episode("case1", {"V2": "normal"}, max_steps=40)
    np.testing.assert_array_equal(tr.x, ref.x)
    np.testing.assert_array_equal(tr.y, ref.y)
    assert tr.plan_source == ref.plan_source
    assert len(frames) == 4 + 1  # cycles 0, 10, 20, 30 and the final state
    for f in frames[:-1]:
        assert (f == np.array(HOST_COLOUR, np.uint8)).all(axis=-1).sum() > 50
        assert (f == np.array(PLAN_COLOUR, np.uint8)).all(axis=-1).sum() > 30


def _brake(obs):
    return np.full((np.asarray(obs).shape[0], 1) if np.asarray(obs).ndim == 2 else (1,), -1.0, dtype=np.float32)


def test_record_episode_with_a_plugged_in_follower_matches_run_episode():
    tr, _ = record_episode("case1", follower_policies={"V2": _brake}, every=50, max_steps=30)
    ref = se.run_episode("case1", follower_policies={"V2": _brake}, max_steps=30)
    np.testing.assert_array_equal(tr.x, ref.x)
    np.testing.assert_array_equal(tr.a_x, ref.a_x)
    assert tr.predicted_responses == ref.predicted_responses


def test_frame_recorder_on_a_wrapped_loop(tmp_path):
    env = se.StackelbergWrapper(se.env(scenario="case1", render_mode="rgb_array", max_steps=6))
    env.reset(seed=0)
    rec = FrameRecorder(env, every=2)
    for agent in env.agent_iter():
        _, _, term, trunc, _ = env.last()
        env.step(None if term or trunc else env.unwrapped.encode_follower_action(0.0))
        rec.capture()
    assert len(rec.frames) >= 3
    p = rec.save(tmp_path / "w.gif")
    with Image.open(p) as im:
        assert im.n_frames == len(rec.frames)
    with pytest.raises(ValueError, match="rgb_array"):
        FrameRecorder(se.raw_env())


def _mean_policy(obs):
    obs = np.asarray(obs, dtype=np.float64)
    a = np.clip(-3.0 * np.mean(obs, axis=-1, keepdims=True), -4.0, 3.0)
    return a.astype(np.float32) if obs.ndim == 2 else a.reshape(1).astype(np.float32)


def test_record_episode_anticipates_with_the_envs_observation_layout():
    # a policy whose action depends on what it sees: the host's counterfactual queries must use the
    # env's observation layout (occupancy grid here), as run_episode does
    kw = dict(follower_policies={"V2": _mean_policy}, max_steps=25, observation="occupancy_grid")
    tr, _ = record_episode("case1", every=50, **kw)
    ref = se.run_episode("case1", **kw)
    np.testing.assert_array_equal(tr.x, ref.x)
    assert tr.predicted_responses == ref.predicted_responses
