"""Every parameter of the three nodes has a type and a range (or choices); each class of
bad parameter file (wrong type, out of range, unknown key or section) stops the node at
start with a message naming the key. tests/ros/test_executables.py covers planner.dt out
of range, planner.dtt unknown and scenario.speed out of range; these are the rest."""

from __future__ import annotations

import subprocess

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.context import Context
from rclpy.parameter import Parameter

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.nodes import corrector_node, predictor_node
from pcpg_planner.nodes.params import STACK_KEYS
from pcpg_sim.nodes import sim_node

from .conftest import executable

pytestmark = pytest.mark.ros

NODES = {"predictor": predictor_node.PredictorNode, "corrector": corrector_node.CorrectorNode,
         "sim": sim_node.SimNode}
FREE_TEXT = {"fault_injection"}  # test-only, checked by its own parser at start


@pytest.fixture
def context():
    ctx = Context()
    ctx.init(args=[])
    yield ctx
    ctx.try_shutdown()


def test_the_stack_keys_are_exactly_the_nodes_own_parameters():
    own = {p.info.name for mod in (predictor_node, corrector_node, sim_node)
           for p in mod.NODE_PARAMS}
    assert own == STACK_KEYS


@pytest.mark.parametrize("name", sorted(NODES))
def test_every_parameter_has_a_type_and_a_range(context, name):
    node = NODES[name](context=context)
    try:
        names = [n for n in node._parameters if n not in ("use_sim_time",
                                                           "start_type_description_service")
                 and not n.startswith("qos_overrides.")]  # rclpy's own (read-only)
        assert len(names) >= 20
        for key in names:
            desc = node.describe_parameter(key)
            assert desc.type != ParameterType.PARAMETER_NOT_SET, key
            assert "Unit:" in desc.description and "allowed:" in desc.description, key
            if desc.type == ParameterType.PARAMETER_DOUBLE:
                assert desc.floating_point_range, key
            elif desc.type == ParameterType.PARAMETER_INTEGER:
                assert desc.integer_range, key
            elif desc.type == ParameterType.PARAMETER_STRING and key not in FREE_TEXT:
                assert desc.additional_constraints.startswith("one of"), key
    finally:
        node.destroy_node()


@pytest.mark.parametrize(("name", "overrides", "message"), [
    ("predictor", {"max_age": -1.0}, "'max_age' = -1.0 is out of range"),
    ("corrector", {"prediction_timeout": 0.0}, "'prediction_timeout' = 0.0 is out of range"),
    ("corrector", {"max_age": "old"}, "'max_age' must be"),
    ("predictor", {"planner.horizon_steps": 2.5}, "'planner.horizon_steps' must be"),
    ("sim", {"lockstep": 1}, "'lockstep' must be"),
    ("predictor", {"methd": "pcpg"}, "Unknown parameter 'methd'"),
    ("corrector", {"planer.dt": 0.5}, "Unknown parameter 'planer.dt'"),
    ("sim", {"seeed": 3}, "Unknown parameter 'seeed'"),
    ("predictor", {"fault_injection": "boom@1"}, "'fault_injection' = 'boom@1' is not allowed"),
])
def test_a_bad_parameter_is_refused_naming_the_key(context, name, overrides, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        NODES[name](context=context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()])


@pytest.mark.parametrize(("exe", "text", "message"), [
    ("pcpg-corrector", "planner:\n      dt: fast", "'planner.dt' must be"),  # wrong type
    ("pcpg-predictor", "max_age: 99999.0", "'max_age' = 99999.0 is out of range"),
    ("pcpg-sim", "seeed: 3", "Unknown parameter 'seeed'"),  # unknown top-level key
])
def test_a_bad_params_file_stops_the_executable_naming_the_key(exe, text, message, tmp_path,
                                                               ros_env):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"/**:\n  ros__parameters:\n    {text}\n")
    out = subprocess.run([executable(exe), "--ros-args", "--params-file", str(bad)],
                         env=ros_env, check=False, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    assert message in out.stderr
    assert "Traceback" not in out.stderr
