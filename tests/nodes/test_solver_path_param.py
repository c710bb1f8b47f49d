"""``solver.path``: the predictor and the corrector run the decision path it names (the
reference by default, the compiled kernel on request, warmed before the first tick), a
value that is not a path is refused naming the key, and ``--help`` lists its values."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.kernel.predictor import KernelPotentialSolver
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.solver import PotentialSolver
from pcpg_planner.nodes import corrector_node, predictor_node
from pcpg_planner.nodes.params import SOLVER_SECTION, help_text
from pcpg_planner.nodes.warmup import kernel_note, warm_kernel

pytestmark = pytest.mark.ros

NODES = {"predictor": predictor_node.PredictorNode, "corrector": corrector_node.CorrectorNode}


@pytest.mark.parametrize("name", sorted(NODES))
@pytest.mark.parametrize("path", ["reference", "kernel", None])
def test_the_node_runs_the_path_it_is_given(context, name, path):
    overrides = [] if path is None else [Parameter("solver.path", value=path)]
    node = NODES[name](context=context, parameter_overrides=overrides)
    try:
        want = path or "reference"
        assert node.get_parameter("solver.path").value == want
        assert node.stage.options.path == want
        if name == "predictor":
            assert isinstance(node.stage.solver, KernelPotentialSolver) == (want == "kernel")
            assert isinstance(node.stage.solver, PotentialSolver) == (want != "kernel")
        else:
            module = node.stage.safe_response.__module__
            assert module.endswith("kernel.corrector" if want == "kernel" else "core.corrector")
        # not read-only: a managed node takes it while unconfigured or inactive (used
        # from its next configure); while active it is refused
        assert not node.describe_parameter("solver.path").read_only
        result = node.set_parameters([Parameter("solver.path", value="reference")])[0]
        assert not result.successful and "lifecycle state active" in result.reason
    finally:
        node.destroy_node()


@pytest.mark.parametrize(("overrides", "message"), [
    ({"solver.path": "fast"}, "'solver.path' = 'fast' is not allowed"),
    ({"solver.pth": "kernel"}, "solver.pth"),
])
def test_a_bad_solver_parameter_is_refused_naming_the_key(context, overrides, message):
    for cls in NODES.values():
        with pytest.raises(ConfigError, match=message):
            cls(context=context, parameter_overrides=[
                Parameter(k, value=v) for k, v in overrides.items()])


def test_help_lists_the_paths():
    text = help_text([SOLVER_SECTION], [])
    assert "  solver.path (str, default 'reference', unit -, one of reference, kernel)" in text


def test_the_kernel_is_warmed_only_on_its_path():
    assert warm_kernel(SolverOptions()) is None
    assert kernel_note(None) == ""
    seconds = warm_kernel(SolverOptions(path="kernel"))
    assert seconds is not None and seconds > 0.0
    assert f"{seconds:.1f} s" in kernel_note(seconds)
