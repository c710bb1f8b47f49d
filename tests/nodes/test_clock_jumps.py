"""Clock jumps on the nodes' clock (use_sim_time, a /clock the test publishes), lockstep
trigger: a backward jump, or a forward one beyond jump_threshold, resets the stages'
memories and lanes and the odometry inputs, so the ticks of the new timeline are planned
(without the reset the assembler would drop them as stale and the corrector's pairing
would ignore them); a forward step within the threshold keeps everything."""

from __future__ import annotations

import pytest
from rosgraph_msgs.msg import Clock

from pcpg_msgs_py import seconds_to_ns
from pcpg_msgs_py.stamps import ns_to_time

pytestmark = pytest.mark.ros

SIM = {"use_sim_time": True}
#: the graph's own clock topic (inside its namespace): a /clock of another test session
#: on the same domain must not move it
CLOCK_REMAP = {"/clock": "clock"}


def set_clock(g, pub, t: float) -> None:
    pub.publish(Clock(clock=ns_to_time(seconds_to_ns(t))))
    g.spin_until(lambda: all(n.get_clock().now().nanoseconds == seconds_to_ns(t)
                             for n in (g.predictor, g.corrector)), 10.0, f"the clock at {t}")


def remembers(g) -> bool:
    """Both stages carry a last tick and latched lanes."""
    return (g.predictor.stage.memory.stamp is not None and g.corrector.stage.memory.tick > 0
            and bool(g.predictor.stage.beliefs.lanes) and bool(g.corrector.stage.beliefs.lanes))


def forgot(g) -> bool:
    return (g.predictor.stage.memory.stamp is None and g.corrector.stage.memory.tick == 0
            and not g.predictor.stage.beliefs.lanes and not g.corrector.stage.beliefs.lanes)


def test_a_jump_resets_the_memories_and_the_new_timeline_is_planned(graph_factory):
    g = graph_factory(predictor=SIM, corrector=SIM, remaps=CLOCK_REMAP)
    pub = g.driver.create_publisher(Clock, "clock", 10)
    g.spin_until(lambda: pub.get_subscription_count() >= 2, 10.0, "the nodes' /clock readers")
    for k in (0, 1):
        set_clock(g, pub, g.stamp(k))
        command, status = g.tick(k, timeout=30.0)
        assert command is not None and status[0] != "ERROR", status
    assert remembers(g)

    set_clock(g, pub, g.stamp(1) + 1.0)  # forward, within jump_threshold (2 s): kept
    assert remembers(g)

    back = g.stamp(-10)  # 6 s back: a restarted log
    set_clock(g, pub, back)
    assert forgot(g)
    command, status = g.tick(-10, timeout=30.0)  # planned, not dropped as stale
    assert command is not None and status[0] != "ERROR" and status[2]["players"] == "2"
    assert "stale_stamp" not in str(status[2])
    assert g.corrector.stage.memory.stamp == back and remembers(g)

    set_clock(g, pub, back + 10.0)  # forward beyond the threshold: reset again
    assert forgot(g)
    command, status = g.tick(10, stamp=back + 10.0, timeout=30.0)
    assert command is not None and status[0] != "ERROR", status
