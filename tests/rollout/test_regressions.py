"""Regression test of a flaw found while writing the direct tests (it failed before the fix):
``stackelberg_env.rollout.metrics.lane_changes`` for an aborted lane change.

The host crosses from lane 2 into lane 1 (Y = 7.0 at cycle 4) and comes back (cycle 6) without
ever reaching lane 1's centre line. ``lane_changes`` searches a change's start over the whole
episode before its crossing and its end over the whole episode after it, so
* the change back (1 -> 2) finds no cycle near lane 1's centre and starts at t = 0, before the
  first change began (0.1 s);
* the aborted change (2 -> 1) "ends" at the last cycle of the episode, after the change back.
Expected: a change's start is searched from the previous crossing on, its end up to the next one.
"""

from stackelberg_env.rollout.metrics import lane_changes

from tests.rollout.test_metrics import _host_only

ABORT_Y = [5.25, 5.25, 5.80, 6.60, 7.20, 7.30, 6.90, 6.20, 5.50, 5.25]
ABORT_LANE = [2, 2, 2, 2, 1, 1, 2, 2, 2, 2]


def test_an_aborted_change_and_the_change_back_do_not_overlap():
    first, back = lane_changes(_host_only(ABORT_Y, ABORT_LANE))
    assert (first.from_lane, first.to_lane, first.settled) == (2, 1, False)
    assert first.t_end <= 0.6 + 1e-9  # by the next crossing at cycle 6 (t = 0.6 s)
    assert back.t_start >= 0.4 - 1e-9  # not before the previous crossing at cycle 4 (t = 0.4 s)

