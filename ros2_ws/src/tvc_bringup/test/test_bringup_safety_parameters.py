"""Run-time changes (issue 12, item 6): no safety parameter of any node of the graphs is dynamic.

The walk is driven from the graphs and the node specs: every node either graph
starts (over the launch options that change which nodes run), every parameter
of its spec, classified by :attr:`tvc_model.param_spec.Param.is_safety` (its
name, or ``safety=True``).  A ``ros2 param set`` (the SetParameters service
called from another node) of a safety parameter, of a gain beyond its
envelope and of ``use_sim_time`` is refused with its reason.
"""

from __future__ import annotations

import itertools

import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters

from tvc_bringup.graph import NODE_SPECS, ROS_PARAMETERS, GraphOptions, hardware_graph, simulation_graph
from tvc_control.controller_node import ControllerNode
from tvc_control.controller_params import LIVE_GAIN_FACTOR
from tvc_control.controllers import CONTROLLER_GAINS
from tvc_control.planner_node import PlannerNode
from tvc_model.param_spec import Param
from tvc_testing.fixtures import spin_until


def _share(package: str) -> str:
    return f'/nonexistent/{package}'       # no config overrides: the specs' own parameters


def _graph_nodes() -> set[tuple[str, str]]:
    """(graph, node name) of every node either graph starts, over the options that add or swap nodes."""
    out = set()
    for source, shadow, live, record in itertools.product(('estimator', 'encoders'), (False, True),
                                                          (False, True), (False, True)):
        for kind, build in (('hardware', hardware_graph), ('sim', simulation_graph)):
            opts = GraphOptions(attitude_source=source, shadow_estimator=shadow, live=live, record=record,
                                bag='out/x' if record else '')
            out |= {(kind, n.name) for n in build(opts, _share)}
    return out


def test_no_safety_parameter_of_any_graph_node_is_dynamic():
    nodes = _graph_nodes()
    assert {'daq_bridge', 'controller', 'planner', 'trajectory', 'encoders', 'estimator', 'rig_markers',
            'live_server', 'recorder'} <= {n for g, n in nodes if g == 'hardware'}
    safety = {(n, p.name): p for _, n in nodes for p in NODE_SPECS[n] if p.is_safety}
    dynamic = sorted(f'{n}.{name}' for (n, name), p in safety.items() if p.dynamic)
    assert not dynamic, f'safety parameters that may change at run time: {dynamic}'
    # what item 6 names is classified as such: limits, timeouts, stale periods, port, clock source,
    # watchdog periods, the period commands are timed by
    for name in ('daq_bridge.port', 'daq_bridge.baud', 'daq_bridge.command_watchdog_periods',
                 'daq_bridge.max_command_age', 'controller.stale_periods', 'controller.setpoint_stale_periods',
                 'controller.output_limit', 'controller.pi.windup_limit', 'controller.excitation.guard',
                 'controller.controller', 'planner.period', 'plant.command_timeout', 'plant.watchdog_periods',
                 'trajectory.stroke_margin', 'controller.platform_file'):
        node, param = name.split('.', 1)
        assert (node, param) in safety, name
    assert all(Param(name, False, 'rclpy').is_safety for name in ROS_PARAMETERS)   # use_sim_time: the clock


def test_what_stays_dynamic_is_a_gain_in_its_envelope_or_shapes_the_motion():
    """Gains (kp, ki, kv) change only inside [0, 3 x default], the amplitude only up to 15 deg."""
    for _, n in _graph_nodes():
        for p in NODE_SPECS[n]:
            if p.dynamic and p.name.rsplit('.', 1)[-1] in ('kp', 'ki', 'kv') or p.name == 'amplitude':
                assert p.live is not None, f'{n}.{p.name}'


def _set_remote(node_factory, executor, target: str, name: str, value) -> tuple[bool, str]:
    """``ros2 param set /<target> name value``: the SetParameters service, called from another node."""
    probe = node_factory('param_client')
    client = probe.create_client(SetParameters, f'/{target}/set_parameters')
    assert spin_until(executor, client.service_is_ready, timeout=10.0)
    if isinstance(value, bool):
        v = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    elif isinstance(value, int):
        v = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    else:
        v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
    future = client.call_async(SetParameters.Request(parameters=[ParameterMsg(name=name, value=v)]))
    assert spin_until(executor, future.done, timeout=10.0)
    result = future.result().results[0]
    return result.successful, result.reason


@pytest.mark.parametrize('name, value, why', [
    ('output_limit', 100.0, 'read-only'),
    ('stale_periods', 10000, 'read-only'),
    ('pi.windup_limit', 1.0e6, 'read-only'),
    ('use_sim_time', True, 'clock source is read-only'),
    ('p.kp', 1.0e8, 'run-time envelope'),
])
def test_a_remote_change_of_a_safety_parameter_is_refused_with_its_reason(node_factory, executor,
                                                                          name, value, why):
    node = node_factory(ControllerNode)
    before = node.get_parameter(name).value
    ok, reason = _set_remote(node_factory, executor, 'controller', name, value)
    assert not ok and why in reason, reason
    assert node.get_parameter(name).value == before
    assert node._gate.controller.kp == CONTROLLER_GAINS['p']['kp'] and node._gate.stale_periods == 5


def test_a_remote_change_inside_the_envelope_is_accepted(node_factory, executor):
    node = node_factory(ControllerNode)
    kp = LIVE_GAIN_FACTOR * CONTROLLER_GAINS['p']['kp']
    ok, reason = _set_remote(node_factory, executor, 'controller', 'p.kp', kp)
    assert ok, reason
    assert node._gate.controller.kp == kp


def test_a_remote_change_of_the_planner_period_is_refused(node_factory, executor):
    node = node_factory(PlannerNode)
    ok, reason = _set_remote(node_factory, executor, 'planner', 'period', 0.001)
    assert not ok and 'read-only' in reason
    assert node.core.period == node.get_parameter('period').value == NODE_SPECS['planner']['period'].default
