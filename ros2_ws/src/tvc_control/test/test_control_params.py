"""The control nodes' parameter specs: documented, declared as specified, int-for-float from YAML."""

import pytest
from rclpy.parameter import Parameter

from tvc_control.controller_node import ControllerNode
from tvc_control.controller_params import controller_spec
from tvc_control.controllers import CONTROLLER_GAINS, GAIN_NAMES, KINDS
from tvc_control.planner_node import PlannerNode
from tvc_control.planner_params import planner_spec
from tvc_control.trajectory_node import TrajectoryNode
from tvc_control.trajectory_params import trajectory_spec
from tvc_model.params import load_platform
from tvc_testing.params import declared_gaps, spec_gaps

PLATFORM = load_platform()
CASES = [(ControllerNode, controller_spec(PLATFORM)), (TrajectoryNode, trajectory_spec(PLATFORM)),
         (PlannerNode, planner_spec(PLATFORM))]


@pytest.mark.parametrize('node_class, spec', CASES, ids=lambda c: getattr(c, 'node', None))
def test_every_parameter_is_documented_and_declared_as_specified(node_factory, node_class, spec):
    assert spec_gaps(spec, free_text=[n for n in ('platform_file', 'auth.key_dir') if n in spec]) == []
    assert declared_gaps(node_factory(node_class), spec) == []


def test_the_controller_spec_has_every_gain_of_every_kind_with_the_cores_default():
    spec = controller_spec(PLATFORM)
    assert spec['controller'].choices == KINDS
    for kind in KINDS:
        for gain in GAIN_NAMES[kind]:
            want = CONTROLLER_GAINS[kind].get(gain, PLATFORM.valve.output_full_scale)
            assert spec[f'{kind}.{gain}'].default == want


def test_an_integer_gain_in_a_yaml_file_starts_the_controller(ros_context, tmp_path):
    """``p.kp: 100000`` is an INTEGER in YAML; the DOUBLE parameter takes it (rclpy would refuse it)."""
    f = tmp_path / 'controller.yaml'
    f.write_text('/**/controller:\n  ros__parameters:\n    p:\n      kp: 150000\n    stale_periods: 4\n')
    from rclpy.context import Context
    import rclpy
    context = Context()
    rclpy.init(args=['x', '--ros-args', '--params-file', str(f)], context=context,
               domain_id=ros_context.get_domain_id())
    try:
        node = ControllerNode(context=context)
        assert node.get_parameter('p.kp').type_ == Parameter.Type.DOUBLE
        assert node.get_parameter('p.kp').value == 150000.0
        assert node._gate.controller.kp == 150000.0
        r = node.set_parameters([Parameter('p.kp', value=120000)])[0]   # at run time too
        assert r.successful and node._gate.controller.kp == 120000.0
        refused = node.set_parameters([Parameter('p.kp', value=-5)])[0]
        assert not refused.successful and 'range' in refused.reason
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
