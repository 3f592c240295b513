"""Discovery confinement of the hardware graph (issue 12, item 5).

The declaration: every process of the hardware graph gets the discovery
environment (localhost unless ``discovery:=subnet`` or ``static_peers:=``),
the simulation graph none; the launcher says which when it starts.

The measurement, with the PyPI rmw_fastrtps: a node of the hardware graph
(the planner, started by the launcher's ``Graph`` with the graph's
environment) is looked for by a participant confined to this machine's
non-loopback address (a Fast DDS profile binding its UDP to that address:
what a machine on the subnet sees) that names this host as its static peer.
With ``discovery:=localhost`` it does not find the node; with
``discovery:=subnet`` it does (the control), and a local process on the
default transports does in both.
"""

from __future__ import annotations

import socket
import sys
import textwrap

import pytest

from tvc_bringup.ament import share_directory
from tvc_bringup.graph import LOCALHOST_PROFILE, GraphOptions, discovery_message, hardware_graph, simulation_graph
from tvc_bringup.launcher import Graph, parse_launch_arguments
from tvc_runtime.authentication import create_keys
from tvc_testing.fixtures import next_domain_id, ros_env, spin_until


def _share(package: str) -> str:
    return f'/share/{package}'


def test_every_hardware_process_discovers_on_localhost_unless_opted_in():
    for opts in (GraphOptions(), GraphOptions(attitude_source='encoders', live=True)):
        for n in hardware_graph(opts, _share):
            assert n.environment == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'ROS_STATIC_PEERS': None,
                                     'ROS_LOCALHOST_ONLY': None,
                                     'FASTRTPS_DEFAULT_PROFILES_FILE': f'/share/tvc_bringup/{LOCALHOST_PROFILE}'}
    subnet = hardware_graph(parse_launch_arguments(['discovery:=subnet'], 'hardware'), _share)
    assert all(n.environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET' and
               'FASTRTPS_DEFAULT_PROFILES_FILE' not in n.environment for n in subnet)
    peers = hardware_graph(parse_launch_arguments(['static_peers:=10.0.0.7;rig-pc'], 'hardware'), _share)
    assert all(n.environment['ROS_STATIC_PEERS'] == '10.0.0.7;rig-pc' and
               n.environment['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST' for n in peers)
    assert not any(n.environment for n in simulation_graph(GraphOptions(), _share))
    with pytest.raises(ValueError, match="discovery='internet'"):
        parse_launch_arguments(['discovery:=internet'], 'hardware')
    with pytest.raises(ValueError, match='static_peers'):
        parse_launch_arguments(['static_peers:=a; b'], 'hardware')


def test_the_graph_says_who_can_discover_it():
    assert 'localhost only' in discovery_message(GraphOptions())
    assert 'SUBNET' in discovery_message(GraphOptions(discovery='subnet'))
    assert '10.0.0.7' in discovery_message(GraphOptions(static_peers='10.0.0.7'))


def _own_address() -> str | None:
    """This machine's address on its default route (no packet is sent), or None."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(('198.51.100.1', 9))
        except OSError:
            return None
        addr = s.getsockname()[0]
    return None if addr.startswith('127.') else addr


_OBSERVER = textwrap.dedent('''
    import sys, time
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    contexts = {}
    for domain in map(int, sys.argv[1:]):
        ctx = Context(); rclpy.init(context=ctx, domain_id=domain)
        contexts[domain] = Node('remote_observer', context=ctx)
    seen = {d: False for d in contexts}
    end = time.monotonic() + 20.0
    while time.monotonic() < end and not seen[int(sys.argv[2])]:      # until the opted-in graph is seen
        for d, n in contexts.items():
            seen[d] = seen[d] or 'planner' in n.get_node_names()
        time.sleep(0.1)
    time.sleep(2.0)                                                     # and as long again for the other
    for d, n in contexts.items():
        seen[d] = seen[d] or 'planner' in n.get_node_names()
    print(' '.join(f'{d}:{int(s)}' for d, s in seen.items()))
''')


def test_a_machine_on_the_subnet_that_names_this_host_cannot_discover_the_graph(tmp_path, processes):
    addr = _own_address()
    if addr is None:
        pytest.skip('no non-loopback IPv4 address to stand for a machine on the subnet')
    profile = tmp_path / 'remote.xml'
    profile.write_text(f'''<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors><transport_descriptor>
    <transport_id>subnet_udp</transport_id><type>UDPv4</type>
    <interfaceWhiteList><address>{addr}</address></interfaceWhiteList>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="remote" is_default_profile="true"><rtps>
    <userTransports><transport_id>subnet_udp</transport_id></userTransports>
    <useBuiltinTransports>false</useBuiltinTransports>
  </rtps></participant>
</profiles>
''')
    local_domain, subnet_domain = next_domain_id(), next_domain_id()
    create_keys(tmp_path / 'keys')        # the hardware graph's planner signs by default
    graphs = []
    for domain, args in ((local_domain, []), (subnet_domain, ['discovery:=subnet'])):
        opts = parse_launch_arguments([*args, f'key_dir:={tmp_path / "keys"}'], 'hardware')
        planner = [n for n in hardware_graph(opts, share_directory) if n.name == 'planner']
        graphs.append(Graph(planner, opts.namespace, env=ros_env(domain), echo=lambda line: None))
    try:
        for g in graphs:
            g.start()
        env = ros_env(local_domain)
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', ROS_STATIC_PEERS=addr,
                   FASTRTPS_DEFAULT_PROFILES_FILE=str(profile))
        out = processes.run([sys.executable, '-c', _OBSERVER, str(local_domain), str(subnet_domain)], env=env,
                            capture_output=True, text=True, timeout=60)
        seen = dict(item.split(':') for item in out.stdout.split())
        assert seen == {str(subnet_domain): '1', str(local_domain): '0'}, (out.stdout, out.stderr[-2000:])
    finally:
        for g in graphs:
            g.shutdown()


def test_a_local_process_still_discovers_the_confined_graph(ros_domain, node_factory, executor, tmp_path):
    create_keys(tmp_path / 'keys')
    opts = GraphOptions(key_dir=str(tmp_path / 'keys'))
    planner = [n for n in hardware_graph(opts, share_directory) if n.name == 'planner']
    graph = Graph(planner, opts.namespace, env=ros_env(ros_domain), echo=lambda line: None)
    try:
        graph.start()
        probe = node_factory('local_probe')
        assert spin_until(executor, lambda: 'planner' in probe.get_node_names(), timeout=20.0)
    finally:
        graph.shutdown()
