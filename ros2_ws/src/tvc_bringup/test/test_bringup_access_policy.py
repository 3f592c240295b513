"""The SROS2 access policy (issue 12, item 7) against the topic contract and the nodes themselves.

* the shipped ``security/policy.xml`` is what :func:`~tvc_bringup.access_policy.policy_xml` generates;
* its structure is that of sros2's ``policy.xsd`` 0.2.0 (checked with xml.etree: the schema is not
  shipped with the PyPI wheels; the file was validated against it once, see the README);
* only the planner may publish ``valves/command``, only the plant ``/clock``;
* every node of both graphs, created in-process with the graph's own arguments (names, namespace,
  parameters, remaps), creates exactly the topics its profile allows: nothing it needs is missing,
  nothing else is allowed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tvc_bringup.access_policy import (DIAGNOSTICS, DISCOVERING, LIFECYCLE_SERVICES, NODE_SERVICES,
                                       TOPIC_CONTRACT, graph_variants, policy_xml, profiles)
from tvc_runtime.authentication import create_keys
from tvc_runtime.tap_names import node_names
from tvc_testing.fixtures import spin_until

POLICY = Path(__file__).resolve().parents[1] / 'security' / 'policy.xml'
NS = 'tvc'


def test_the_shipped_policy_is_the_generated_one():
    assert POLICY.read_text() == policy_xml(NS), \
        'security/policy.xml is out of date: tools/ros2run tvc_bringup policy -o <it>'


def _allowed(root, rule: str) -> dict[str, set[str]]:
    """node -> topics its profile allows for ``rule`` (publish or subscribe)."""
    out: dict[str, set[str]] = {}
    for profile in root.iter('profile'):
        for topics in profile.findall('topics'):
            if topics.get(rule) == 'ALLOW':
                out.setdefault(profile.get('node'), set()).update(t.text for t in topics.findall('topic'))
    return out


def test_the_policy_has_the_structure_of_sros2_policy_xsd():
    root = ET.fromstring(POLICY.read_bytes())
    assert root.tag == 'policy' and root.attrib == {'version': '0.2.0'}
    assert [c.tag for c in root] == ['enclaves']
    enclaves = list(root[0])
    assert enclaves and all(e.tag == 'enclave' and set(e.attrib) == {'path'} for e in enclaves)
    rules = {'topics': ({'publish', 'subscribe'}, 'topic'), 'services': ({'reply', 'request'}, 'service')}
    for enclave in enclaves:
        assert [c.tag for c in enclave] == ['profiles']
        for profile in enclave[0]:
            assert profile.tag == 'profile' and set(profile.attrib) == {'ns', 'node'}
            assert enclave.get('path') == f"{profile.get('ns')}/{profile.get('node')}"
            for expressions in profile:
                attributes, child = rules[expressions.tag]
                assert expressions.attrib and set(expressions.attrib) <= attributes
                assert set(expressions.attrib.values()) <= {'ALLOW', 'DENY'}
                assert len(expressions) >= 1 and all(c.tag == child and c.text for c in expressions)


def test_only_the_planner_may_publish_the_valve_commands_and_nobody_requests_a_service():
    root = ET.fromstring(POLICY.read_bytes())
    publishers = _allowed(root, 'publish')
    assert {n for n, t in publishers.items() if f'/{NS}/valves/command' in t} == {'planner'}
    assert {n for n, t in publishers.items() if f'/{NS}/valves/demand' in t} == {'controller'}
    assert {n for n, t in publishers.items() if '/clock' in t} == {'plant'}
    assert {n for n, t in publishers.items() if f'/{NS}/attitude' in t} == {'estimator', 'encoders'}
    assert not any(s.get('request') for s in root.iter('services'))
    assert _allowed(root, 'subscribe')['daq_bridge'] == {f'/{NS}/valves/command'}


def test_the_discovering_nodes_may_subscribe_what_the_graph_publishes():
    p = profiles(NS)
    published = set().union(*(q.publish for q in p.values()))
    assert p['recorder'].subscribe >= published
    # what tvc_viz live serves (the namespace and /diagnostics), and its clock under sim time
    assert p['live_server'].subscribe == {t for t in published if t.startswith(f'/{NS}/') or t == DIAGNOSTICS} \
        | {'/clock'}
    assert set(DISCOVERING) <= set(p)


def _node_class(package: str, executable: str):
    if package == 'tvc_control':
        from tvc_control.controller_node import ControllerNode
        from tvc_control.planner_node import PlannerNode
        from tvc_control.trajectory_node import TrajectoryNode
        return {'controller': ControllerNode, 'planner': PlannerNode, 'trajectory': TrajectoryNode}[executable]
    if package == 'tvc_estimation':
        from tvc_estimation.encoder_node import EncoderNode
        from tvc_estimation.estimator_node import EstimatorNode
        return {'complementary': EstimatorNode, 'encoders': EncoderNode}[executable]
    if package == 'tvc_sim':
        from tvc_sim.plant_node import PlantNode
        return PlantNode
    if package == 'tvc_daq_bridge':
        from tvc_daq_bridge.serial_node import SerialBridgeNode
        return SerialBridgeNode
    from tvc_viz.markers_node import RigMarkersNode
    return RigMarkersNode


def _distinct_nodes():
    """One NodeSpec per distinct way a graph starts a node with static endpoints (name, remaps, clock, source)."""
    seen = {}
    for nodes in graph_variants(NS):
        for s in nodes:
            if s.name in DISCOVERING:
                continue
            key = (s.name, tuple(s.remappings), s.parameters.get('use_sim_time'), s.parameters.get('source'),
                   s.parameters.get('mode'), s.parameters.get('joint'))
            seen.setdefault(key, s)
    return list(seen.values())


def test_every_node_creates_exactly_the_topics_its_profile_allows(node_factory, executor, tmp_path):
    allowed = profiles(NS)
    keys = tmp_path / 'keys'
    create_keys(keys)                 # the hardware graph's nodes authenticate by default
    probe = node_factory('policy_probe')
    created: dict[str, tuple[set, set]] = {}
    for spec in _distinct_nodes():
        args = spec.ros_arguments(NS)
        ros_args = args[args.index('--ros-args'):]
        if spec.package == 'tvc_daq_bridge':
            ros_args += ['-p', 'port:=/nonexistent/tvc_daq', '-p', 'autostart:=false']
        if spec.parameters.get('auth.key_dir'):
            ros_args += ['-p', f'auth.key_dir:={keys}']
        node = node_factory(_node_class(spec.package, spec.executable), cli_args=ros_args,
                            use_global_arguments=False)
        if spec.package == 'tvc_daq_bridge':
            node.trigger_configure()             # its endpoints exist from `configure` on
        name = f'/{NS}/{spec.name}'

        def endpoints():
            # the node's own and its TopicTap's (a node of the same process, so of the same enclave)
            names = [n for n in node_names(spec.name) if n in probe.get_node_names()]
            pubs = {t for n in names for t, _ in probe.get_publisher_names_and_types_by_node(n, f'/{NS}')}
            subs = {t for n in names for t, _ in probe.get_subscriber_names_and_types_by_node(n, f'/{NS}')}
            return pubs, subs

        assert spin_until(executor, lambda: DIAGNOSTICS in endpoints()[0] or spec.executable == 'trajectory'
                          and endpoints()[0], timeout=10.0), name
        pubs, subs = created.setdefault(spec.name, (set(), set()))
        now = endpoints()
        pubs |= now[0]
        subs |= now[1]
        executor.remove_node(node)
        node.destroy_node()
    for name, (pubs, subs) in created.items():
        assert pubs == allowed[name].publish, (name, pubs ^ allowed[name].publish)
        assert subs == allowed[name].subscribe, (name, subs ^ allowed[name].subscribe)
    assert {s.name for s in _distinct_nodes()} == set(created)


def test_every_executable_of_the_graphs_has_a_contract_and_every_profile_its_services():
    used = {(s.package, s.executable) for nodes in graph_variants(NS) for s in nodes}
    assert used == set(TOPIC_CONTRACT)
    p = profiles(NS)
    assert all(p[n].services >= set(NODE_SERVICES) for n in p)
    assert {n for n in p if p[n].services >= set(LIFECYCLE_SERVICES)} == {'daq_bridge'}


@pytest.mark.parametrize('namespace', ['rig2'])
def test_another_namespace_gives_its_own_enclaves(namespace):
    root = ET.fromstring(policy_xml(namespace).encode())
    assert all(e.get('path').startswith(f'/{namespace}/') for e in root.iter('enclave'))
    assert f'/{namespace}/valves/command' in _allowed(root, 'publish')['planner']
