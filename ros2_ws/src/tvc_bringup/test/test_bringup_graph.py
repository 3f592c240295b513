"""The graph declaration and the launch-argument parser shared by launch files and the launcher."""

import pytest

from tvc_bringup.graph import (CPU_LATENCY_US, OFF_LOOP_NICE, VIEWER_PRIORITY, GraphOptions, NodeSpec, hardware_graph,
                              simulation_graph)
from tvc_bringup.launcher import parse_launch_arguments
from tvc_runtime.cpu_latency import CPU_LATENCY_ENV
from tvc_runtime.priority import IDLE, NICE_ENV


def fake_share(package):
    return f'/nonexistent/share/{package}'


def by_name(nodes):
    return {n.name: n for n in nodes}


def test_defaults_are_the_demo_graph():
    nodes = by_name(simulation_graph(GraphOptions(), fake_share))
    assert set(nodes) == {'plant', 'estimator', 'trajectory', 'controller', 'planner', 'rig_markers'}
    assert nodes['plant'].parameters['mode'] == 'lockstep'
    assert nodes['plant'].required
    # Every node but the clock source runs on sim time in lock-step.
    assert 'use_sim_time' not in nodes['plant'].parameters
    assert all(n.parameters['use_sim_time'] for k, n in nodes.items() if k != 'plant')


def test_realtime_graph_uses_wall_time():
    nodes = simulation_graph(parse_launch_arguments(['mode:=realtime', 'duration:=0']), fake_share)
    assert not any(n.parameters.get('use_sim_time') for n in nodes)
    assert not any(n.required for n in nodes)


@pytest.mark.parametrize('build, args, realtime', [(simulation_graph, ['mode:=realtime'], True),
                                                   (hardware_graph, [], True),
                                                   # lock-step: the markers must keep up with a loop at full speed
                                                   (simulation_graph, ['mode:=lockstep'], False)])
def test_only_the_nodes_off_the_loop_run_at_a_lower_priority_in_real_time(build, args, realtime):
    nodes = by_name(build(parse_launch_arguments(['live:=true', *args]), fake_share))
    lower = {'rig_markers': OFF_LOOP_NICE, 'live_server': VIEWER_PRIORITY}
    assert set(lower) < set(nodes) and 0 < OFF_LOOP_NICE <= 19 and VIEWER_PRIORITY == IDLE
    for name, spec in nodes.items():
        expected = lower.get(name, 0) if realtime else 0
        assert spec.nice == expected
        assert spec.process_environment().get(NICE_ENV) == (str(expected) if expected else None)
        # the discovery settings stay beside it
        assert spec.environment.items() <= spec.process_environment().items()


@pytest.mark.parametrize('build, args, pacer', [(simulation_graph, ['mode:=realtime'], 'plant'),
                                                (simulation_graph, ['mode:=lockstep'], 'plant'),
                                                (hardware_graph, [], 'daq_bridge')])
def test_the_node_that_paces_the_loop_holds_the_cpu_latency_request_unless_off(build, args, pacer):
    for latency, expected in (([], CPU_LATENCY_US), (['cpu_latency:=off'], None)):
        nodes = by_name(build(parse_launch_arguments(['live:=true', 'record:=true', 'bag:=/tmp/b', *args,
                                                      *latency]), fake_share))
        for name, spec in nodes.items():
            want = expected if name == pacer else None
            assert spec.cpu_latency_us == want, name
            assert spec.process_environment().get(CPU_LATENCY_ENV) == (None if want is None else str(want))
    assert CPU_LATENCY_US == 0
    with pytest.raises(ValueError, match="cpu_latency='fast'"):
        parse_launch_arguments(['cpu_latency:=fast'])


def test_hardware_graph_swaps_plant_for_bridge():
    opts = parse_launch_arguments(['joint:=gimbaled', 'attitude_source:=encoders', 'port:=/dev/ttyUSB3'])
    nodes = by_name(hardware_graph(opts, fake_share))
    assert 'plant' not in nodes
    assert nodes['daq_bridge'].parameters['port'] == '/dev/ttyUSB3'
    assert nodes['encoders'].executable == 'encoders'
    sim = by_name(simulation_graph(parse_launch_arguments(['joint:=gimbaled', 'attitude_source:=encoders']),
                                   fake_share))
    # Same control nodes, same remaps: swapping is one node.
    for name in ('encoders', 'trajectory', 'controller', 'planner'):
        assert nodes[name].remappings == sim[name].remappings
        assert nodes[name].executable == sim[name].executable


def test_ros_arguments_match_ros2_run_syntax():
    spec = NodeSpec('tvc_control', 'controller', 'controller', {'kp': 1.5e5, 'use_sim_time': True,
                                                               'controller': 'pi'},
                    ['/cfg/controller.yaml'], [('attitude', 'attitude/encoders')])
    assert spec.ros_arguments('tvc') == [
        '--ros-args', '-r', '__node:=controller', '-r', '__ns:=/tvc', '--enclave', '/tvc/controller',
        '--params-file', '/cfg/controller.yaml',
        '-p', 'kp:=150000.0', '-p', 'use_sim_time:=true', '-p', 'controller:=pi',
        '-r', 'attitude:=attitude/encoders']


def test_launch_arguments_are_typed_and_validated():
    opts = parse_launch_arguments(['seed:=7', 'duration:=2.5', 'record:=true', 'bag:=/tmp/x',
                                   'controller.p.kp:=200000', 'joint:=homokinetic'])
    assert (opts.seed, opts.duration, opts.record) == (7, 2.5, True)
    assert opts.extra == {'controller': {'p.kp': 200000}}
    nodes = by_name(simulation_graph(opts, fake_share))
    assert nodes['controller'].parameters['p.kp'] == 2e5     # the spec's float
    assert isinstance(nodes['controller'].parameters['p.kp'], float)
    assert nodes['recorder'].arguments == ['-a', '-o', '/tmp/x']
    # the lock-step plant holds set 0 until the whole loop and the recorder are connected,
    # and the controller waits for each attitude's setpoint
    assert nodes['plant'].parameters['start_subscribers'] == ['imu/lower/data_raw', 'attitude', 'valves/demand']
    # ... and the recorder subscribes every topic of the run (homokinetic: no encoders; estimator: imu/data)
    # (and the rig markers their inputs, so that set 0 is drawn)
    assert nodes['plant'].parameters['start_node_subscriptions'] == [
        'rig_markers sim/ground_truth', 'rig_markers attitude/setpoint'] + [
        f'recorder {t}' for t in ('imu/lower/data_raw', 'imu/upper/data_raw', 'actuators/state', 'sim/ground_truth',
                                  'attitude', 'attitude/setpoint', 'valves/demand', 'valves/command',
                                  'rig/markers', 'imu/data')]
    assert nodes['plant'].parameters['start_publishers'] == ['valves/command', 'attitude/setpoint']
    # recorder, estimator, trajectory (one subscription: its clock and its tick), controller, planner, markers
    assert nodes['plant'].parameters['start_clock_subscribers'] == 6
    assert nodes['controller'].parameters['await_setpoint'] is True
    assert '-p' in (args := nodes['plant'].ros_arguments('tvc'))
    assert 'start_subscribers:=[imu/lower/data_raw, attitude, valves/demand]' in args
    assert 'start_node_subscriptions:=[rig_markers sim/ground_truth, rig_markers attitude/setpoint, ' \
           'recorder imu/lower/data_raw, recorder imu/upper/data_raw, ' \
           'recorder actuators/state, recorder sim/ground_truth, recorder attitude, recorder attitude/setpoint, ' \
           'recorder valves/demand, recorder valves/command, recorder rig/markers, recorder imu/data]' in args
    shadow = by_name(simulation_graph(parse_launch_arguments(
        ['joint:=gimbaled', 'attitude_source:=encoders', 'shadow_estimator:=true']), fake_share))
    assert shadow['plant'].parameters['start_node_subscriptions'] == [
        'estimator imu/lower/data_raw', 'rig_markers sim/ground_truth', 'rig_markers attitude/setpoint']
    rt_args = ['mode:=realtime', 'joint:=gimbaled', 'attitude_source:=encoders']
    rt = by_name(simulation_graph(parse_launch_arguments(rt_args),
                                  fake_share))
    assert 'start_subscribers' not in rt['plant'].parameters and 'await_setpoint' not in rt['controller'].parameters


def test_live_serves_both_graphs_and_markers_follow_the_attitude_source():
    sim = by_name(simulation_graph(parse_launch_arguments(['live:=true']), fake_share))
    assert sim['live_server'].executable == 'live' and sim['live_server'].parameters['use_sim_time']
    assert sim['rig_markers'].parameters['source'] == 'ground_truth'
    assert sim['rig_markers'].parameters['await_setpoint'] is True
    assert sim['rig_markers'].parameters['draw_delay'] == 0.0        # lock-step: drawn on arrival
    assert 'live_server' not in by_name(simulation_graph(GraphOptions(), fake_share))
    hw = by_name(hardware_graph(parse_launch_arguments(['joint:=gimbaled', 'attitude_source:=encoders',
                                                        'live:=true']), fake_share))
    assert hw['rig_markers'].parameters['source'] == 'attitude'     # no ground truth on the rig
    assert 'await_setpoint' not in hw['rig_markers'].parameters and not hw['live_server'].parameters['use_sim_time']
    assert 'draw_delay' not in hw['rig_markers'].parameters          # real time: the node's delay
    assert hw['rig_markers'].parameters['joint'] == 'gimbaled'


@pytest.mark.parametrize('args,match', [
    (['joint:=ball'], "joint='ball'"),
    (['seed:=many'], 'seed:=many: expected int'),
    (['colour:=red'], "unknown launch argument 'colour'"),
    (['record:=true'], 'record=true needs bag'),
    (['joint:=homokinetic', 'attitude_source:=encoders'], 'no encoders'),
    (['duration:=-1'], 'duration'),
    (['joint'], 'expected name:=value'),
])
def test_bad_launch_arguments(args, match):
    with pytest.raises(ValueError, match=match):
        parse_launch_arguments(args)


def test_override_of_unknown_node():
    with pytest.raises(ValueError, match="unknown node 'planer'"):
        simulation_graph(parse_launch_arguments(['planer.period:=0.01']), fake_share)


@pytest.mark.parametrize('args,match', [
    (['controller.kp:=2e5'], "controller has no parameter 'kp'"),
    (['controller.p.kp:=-1'], r'p.kp: -1.0 is outside \[0, 1e\+08\]'),
    (['trajectory.trajectory:=spiral'], "'spiral' is not one of"),
])
def test_parameter_overrides_are_checked_against_the_node_spec(args, match):
    with pytest.raises(ValueError, match=match):
        simulation_graph(parse_launch_arguments(args), fake_share)


def test_graph_options_default_to_the_node_specs():
    """One default per fact: an option that sets a node parameter has that parameter's default and choices."""
    from tvc_bringup.graph import ARGUMENTS, NODE_SPECS
    from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
    from tvc_model.params import DEFAULT_LOAD
    d = GraphOptions()
    sets = {'joint': [('controller', 'joint'), ('trajectory', 'joint'), ('estimator', 'joint'), ('plant', 'joint')],
            'load': [('controller', 'load'), ('plant', 'load')], 'trajectory': [('trajectory', 'trajectory')],
            'controller': [('controller', 'controller')], 'estimator': [('estimator', 'filter')],
            'mode': [('plant', 'mode')], 'fluid': [('plant', 'fluid')], 'port': [('daq_bridge', 'port')]}
    for option, params in sets.items():
        for node, name in params:
            p = NODE_SPECS[node][name]
            assert getattr(d, option) == p.default, (option, node)
            assert ARGUMENTS[option].choices == p.choices, (option, node)
    assert (d.joint, d.load, ARGUMENTS['joint'].choices) == (DEFAULT_JOINT, DEFAULT_LOAD, JOINTS)
    nodes = by_name(simulation_graph(GraphOptions(), fake_share))
    for option, params in sets.items():
        for node, name in params:
            if node in nodes and name in nodes[node].parameters:
                assert nodes[node].parameters[name] == getattr(d, option)


def test_each_graph_takes_only_its_own_arguments():
    from tvc_bringup.graph import arguments
    sim, hw = ({a.name for a in arguments(k)} for k in ('sim', 'hardware'))
    assert sim - hw == {'mode', 'fluid', 'seed', 'duration'} and hw - sim == {'port', 'discovery', 'static_peers'}
    with pytest.raises(ValueError, match="unknown launch argument 'fluid' of the hardware graph"):
        parse_launch_arguments(['fluid:=compressible'], 'hardware')
    with pytest.raises(ValueError, match="unknown launch argument 'port' of the sim graph"):
        parse_launch_arguments(['port:=/dev/ttyUSB0'], 'sim')


def test_composed_runner_rejects_bad_arguments_and_uncomposable_nodes(capsys):
    from tvc_bringup import composed
    assert composed.main(['joint:=ball']) == 2
    assert "joint='ball'" in capsys.readouterr().err
    with pytest.raises(LookupError, match='tvc_daq_bridge serial cannot be composed'):
        composed.node_class(NodeSpec('tvc_daq_bridge', 'serial', 'daq_bridge'))
    # every node of every simulation graph has a class here (the recorder runs apart)
    for args in (['attitude_source:=estimator'], ['joint:=gimbaled', 'attitude_source:=encoders',
                                                  'shadow_estimator:=true', 'record:=true', 'bag:=/tmp/x']):
        for spec in simulation_graph(parse_launch_arguments(args), fake_share):
            if (spec.package, spec.executable) not in composed.SEPARATE:
                assert composed.node_class(spec).__name__.endswith('Node')
    # in real time the rig markers run apart (their callbacks off the loop's thread), in lock-step in turn with it
    assert composed.separate('realtime') - composed.separate('lockstep') == {('tvc_viz', 'markers')}
