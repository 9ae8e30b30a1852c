"""The host is chosen by the layers that play it, not by raw_env; one cycle loop plays it everywhere."""

import numpy as np
import pytest

import stackelberg_env as se
from stackelberg_env.envs import cycle
from stackelberg_env.envs.cycle import CycleLoop
from stackelberg_env.envs.gym_follower import FollowerEnv
from stackelberg_env.envs.host_spec import HostSpec
from stackelberg_env.rollout.episode import play_episode

HOST_KEYWORDS = [("host_model", "nash"), ("host_options", {"k": 3}), ("infer_styles", True), ("inference", None)]


@pytest.mark.parametrize("keyword, value", HOST_KEYWORDS)
def test_raw_env_refuses_the_host_keywords_and_names_where_they_go(keyword, value):
    with pytest.raises(TypeError, match=rf"{keyword}.*StackelbergWrapper\(env, \.\.\.\).*run_episode"):
        se.raw_env(scenario="case1", **{keyword: value})


def test_raw_env_keeps_no_host_model():
    e = se.raw_env(scenario="case1")
    assert not any(hasattr(e, name) for name in ("host_model", "host_options", "infer_styles", "inference"))


def test_every_entry_point_still_takes_the_host_keywords():
    nash = se.StackelbergWrapper(se.env(scenario="case1", host_model="nash")).planner.decision_model
    assert nash is se.StackelbergWrapper(se.raw_env(scenario="case1"), host_model="nash").planner.decision_model
    assert nash is se.parallel_env(scenario="case1", host_model="nash").host_wrapper.planner.decision_model
    assert nash is FollowerEnv("case1", "V2", host_model="nash")._env.planner.decision_model
    default = se.StackelbergWrapper(se.env(scenario="case1")).planner.decision_model
    assert default is not nash
    inferring = se.StackelbergWrapper(se.env(scenario="case1", infer_styles=True)).planner
    assert hasattr(inferring, "beliefs") and not hasattr(se.StackelbergWrapper(se.env(scenario="case1")).planner, "beliefs")


def test_a_wrapper_keyword_replaces_that_of_env():
    w = se.StackelbergWrapper(se.env(scenario="case1", host_model="nash", host_options={}), host_model="stackelberg")
    assert w.host == HostSpec("stackelberg", {}, False, None)


@pytest.mark.parametrize(
    "kwargs, message",
    [({"infer_styles": "yes"}, "infer_styles must be True or False"), ({"host_options": 3}, "host_options must be a mapping")],
)
def test_host_keywords_are_checked(kwargs, message):
    with pytest.raises(ValueError, match=message):
        se.env(scenario="case1", **kwargs)
    with pytest.raises(ValueError, match=message):
        se.run_episode("case1", max_steps=1, **kwargs)


def _count_host_turns(monkeypatch) -> list:
    calls = []
    original = CycleLoop.host_turn

    def counted(self):
        calls.append(self.raw.steps)
        return original(self)

    monkeypatch.setattr(cycle.CycleLoop, "host_turn", counted)
    return calls


def test_play_episode_and_the_wrapper_run_the_same_cycle_loop(monkeypatch):
    """Both play the host through CycleLoop.host_turn, once per cycle, and reach the same decisions."""
    calls = _count_host_turns(monkeypatch)
    kwargs = dict(scenario="case1", styles={"V2": "normal"}, max_steps=30)
    tr = play_episode(se.raw_env(**kwargs), seed=0)
    assert calls == list(range(30)) and set(tr.alpha.tolist()) == {-1, 0}
    calls.clear()
    w = se.StackelbergWrapper(se.env(**kwargs))
    w.reset(seed=0)
    steps, follower = [w.last_host_step], se.StyleFollowerPolicy(w.unwrapped.game)
    for agent in w.agent_iter():
        _, _, term, trunc, _ = w.last()
        raw = w.unwrapped
        w.step(None if term or trunc else raw.encode_follower_action(follower.act(raw.world, raw.index_of(agent), raw.committed)))
        if w.last_host_step is not steps[-1]:
            steps.append(w.last_host_step)
    assert calls == list(range(30))
    assert [s.decision.alpha for s in steps] == tr.alpha.tolist()
    assert [s.command.a_y for s in steps] == tr.host_a_y.tolist()


def test_the_hooks_come_in_protocol_order():
    env = se.raw_env(scenario="case1", max_steps=2)
    env.reset(seed=0)
    host = HostSpec().make(env.game, env.mpc_config)
    host.reset()
    events = []
    loop = CycleLoop(
        env, host, on_decision=lambda step: events.append(("decided", env.steps)),
        on_committed=lambda step, cycle: events.append(("committed", cycle, env.agent_selection)),
        on_cycle_end=lambda: events.append(("cycle_end", env.steps)),
    )
    loop.run(lambda agent: np.zeros(1, dtype=np.float32))
    assert events == [
        ("decided", 0), ("committed", 0, "vehicle_1"), ("cycle_end", 1),
        ("decided", 1), ("committed", 1, "vehicle_1"), ("cycle_end", 2),
    ]


def test_host_info_reads_the_model_extras_from_attributes_or_details():
    from types import SimpleNamespace

    from stackelberg_env.envs.host_info import _model_info

    assert _model_info(SimpleNamespace(solution="security", k=3)) == {"solution": "security", "k": 3}
    assert _model_info(SimpleNamespace(details={"solution": "pure_nash", "k": 2})) == {"solution": "pure_nash", "k": 2}
    assert _model_info(SimpleNamespace(details={})) == {}
