"""The SROS2 access policy of the graphs: which node may publish and subscribe which topic (no ROS import).

On a full ROS 2 installation whose Fast DDS has the security plugins (the
distribution's binary packages; the PyPI wheels' has none), ``ros2 security
generate_artifacts -p policy.xml`` turns this policy into each node's signed
DDS permissions, so the middleware itself refuses a publisher or a
subscription the policy does not allow, above all a stranger's
``valves/command`` (only the planner may publish it).

The policy is generated from the topic contract :data:`TOPIC_CONTRACT` (what
each executable publishes and subscribes, by relative name as the node code
creates them) applied to every node of both graphs (:mod:`tvc_bringup.graph`,
its remappings and its clock source included), over the launch options that
add, swap or remap nodes.  ``test_bringup_access_policy.py`` checks the
contract against the endpoints the nodes actually create, and the shipped
``security/policy.xml`` against :func:`policy_xml`.

Besides its topics, each node's profile allows what every rclpy node has (the
``/rosout`` log, publishing ``/parameter_events``, serving its parameter and type
description services; the lifecycle services and ``~/transition_event`` of the
bridge).  No enclave may *request* a parameter or lifecycle service: changes
at run time (``ros2 param set``, a lifecycle transition) need an operator
enclave added on purpose.  The recorder and the live server subscribe what
they find (``record -a``, the viewer's choice): their profiles allow every
topic the graph's nodes may publish (the live server: those it serves).
A node's :class:`tvc_runtime.topic_tap.TopicTap` is a hidden node of the
same process, so of the same participant and enclave: its subscriptions are
its owner's (the controller reads ``attitude/setpoint`` through one).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from dataclasses import dataclass
from typing import Iterable, Sequence
from xml.sax.saxutils import escape

from .graph import GraphOptions, NodeSpec, hardware_graph, simulation_graph

POLICY_VERSION = '0.2.0'
HARDWARE_SIDE = ('imu/lower/data_raw', 'imu/upper/data_raw', 'gimbal/joint_states', 'actuators/state')
DIAGNOSTICS, CLOCK, ROSOUT, PARAMETER_EVENTS = '/diagnostics', '/clock', '/rosout', '/parameter_events'
#: Services every rclpy node serves (``~/`` is the node's own name).
NODE_SERVICES = ('~/describe_parameters', '~/get_parameter_types', '~/get_parameters', '~/list_parameters',
                 '~/set_parameters', '~/set_parameters_atomically', '~/get_type_description')
#: What a lifecycle node serves and publishes besides.
LIFECYCLE_SERVICES = ('~/change_state', '~/get_available_states', '~/get_available_transitions', '~/get_state',
                      '~/get_transition_graph')
LIFECYCLE_TOPICS = ('~/transition_event',)
#: Nodes that subscribe what they discover: every topic the graph's nodes publish (live: those it serves).
DISCOVERING = ('recorder', 'live_server')


@dataclass(frozen=True)
class Endpoints:
    """Topics an executable publishes and subscribes, as the node code names them (relative or absolute)."""

    publish: tuple[str, ...] = ()
    subscribe: tuple[str, ...] = ()
    lifecycle: bool = False


#: (package, executable) -> its topics; the clock (``/clock`` under sim time) is added from the graph.
TOPIC_CONTRACT: dict[tuple[str, str], Endpoints] = {
    ('tvc_sim', 'plant'): Endpoints(HARDWARE_SIDE + ('sim/ground_truth', DIAGNOSTICS), ('valves/command',)),
    ('tvc_daq_bridge', 'serial'): Endpoints(HARDWARE_SIDE + (DIAGNOSTICS,), ('valves/command',), lifecycle=True),
    ('tvc_estimation', 'complementary'): Endpoints(('attitude', 'imu/data', DIAGNOSTICS), ('imu/lower/data_raw',)),
    ('tvc_estimation', 'encoders'): Endpoints(('attitude', DIAGNOSTICS), ('gimbal/joint_states',)),
    ('tvc_control', 'trajectory'): Endpoints(('attitude/setpoint',)),
    ('tvc_control', 'controller'): Endpoints(('valves/demand', DIAGNOSTICS), ('attitude', 'attitude/setpoint')),
    ('tvc_control', 'planner'): Endpoints(('valves/command', DIAGNOSTICS), ('valves/demand',)),
    ('tvc_viz', 'markers'): Endpoints(('rig/markers', DIAGNOSTICS),
                                      ('sim/ground_truth', 'attitude', 'actuators/state', 'attitude/setpoint')),
    ('tvc_viz', 'live'): Endpoints(),
    ('tvc_bags', 'record'): Endpoints(),
}


@dataclass
class Profile:
    """What one node (one enclave) may do: fully qualified topic names, service names (``~/`` kept)."""

    node: str
    publish: set[str]
    subscribe: set[str]
    services: set[str]


def _qualified(topic: str, namespace: str, node: str) -> str:
    """``topic`` as the node resolves it in ``/namespace``."""
    if topic.startswith('/'):
        return topic
    if topic.startswith('~/'):
        return f'/{namespace}/{node}/{topic[2:]}'
    return f'/{namespace}/{topic}'


def _remapped(topic: str, spec: NodeSpec) -> str:
    return dict(spec.remappings).get(topic, topic)


def graph_variants(namespace: str = 'tvc') -> list[list[NodeSpec]]:
    """The node lists of both graphs over the options that add, swap or remap nodes or change their clock."""
    out = []
    for source, shadow, live, record, mode in itertools.product(('estimator', 'encoders'), (False, True),
                                                                (False, True), (False, True),
                                                                ('lockstep', 'realtime')):
        opts = dict(attitude_source=source, shadow_estimator=shadow, live=live, record=record,
                    bag='bag' if record else '', namespace=namespace)
        out.append(simulation_graph(GraphOptions(mode=mode, **opts), _no_config))
        if mode == 'realtime':
            out.append(hardware_graph(GraphOptions(**opts), _no_config))
    return out


def _no_config(package: str) -> str:
    return f'/nonexistent/{package}'      # the policy does not depend on override files


def profiles(namespace: str = 'tvc') -> dict[str, Profile]:
    """Every node's profile, by node name (the union over :func:`graph_variants`)."""
    out: dict[str, Profile] = {}
    for nodes in graph_variants(namespace):
        for spec in nodes:
            contract = TOPIC_CONTRACT[(spec.package, spec.executable)]
            p = out.setdefault(spec.name, Profile(spec.name, set(), set(), set(NODE_SERVICES)))
            q = lambda t: _qualified(_remapped(t, spec), namespace, spec.name)   # noqa: E731
            p.publish |= {q(t) for t in contract.publish} | {ROSOUT, PARAMETER_EVENTS}
            p.subscribe |= {q(t) for t in contract.subscribe}     # (an rclpy node does not read /parameter_events)
            if spec.parameters.get('use_sim_time'):          # its time source (and the trajectory's tick)
                p.subscribe.add(CLOCK)
            if spec.executable == 'plant' and spec.parameters.get('mode') == 'lockstep':
                p.publish.add(CLOCK)
            if contract.lifecycle:
                p.services |= set(LIFECYCLE_SERVICES)
                p.publish |= {q(t) for t in LIFECYCLE_TOPICS}
    published = set().union(*(p.publish for p in out.values()))
    for name in DISCOVERING:
        if name in out:
            if name == 'live_server':      # what tvc_viz live serves: the namespace and /diagnostics
                seen = {t for t in published if t.startswith(f'/{namespace}/') or t == DIAGNOSTICS}
            else:                          # record -a: every topic
                seen = published
            out[name].subscribe |= seen
    return out


def _topics(rule: str, topics: Iterable[str], indent: str) -> list[str]:
    topics = sorted(topics)
    if not topics:
        return []
    return [f'{indent}<topics {rule}="ALLOW">'] + [f'{indent}  <topic>{escape(t)}</topic>' for t in topics] + \
        [f'{indent}</topics>']


def policy_xml(namespace: str = 'tvc') -> str:
    """The policy in sros2's format (``policy.xsd`` 0.2.0): one enclave ``/<namespace>/<node>`` per node.

    Topic names are fully qualified (an absolute name in a profile is the
    same in every namespace); regenerate for another namespace.
    """
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<!-- Generated by `ros2 run tvc_bringup policy` from tvc_bringup.access_policy.TOPIC_CONTRACT '
             'and the graph declaration; do not edit. -->',
             f'<policy version="{POLICY_VERSION}">', '  <enclaves>']
    for name, p in sorted(profiles(namespace).items()):
        i = '          '
        enclave = NodeSpec('', '', name).enclave(namespace)      # the --enclave the graph gives the node
        lines += [f'    <enclave path="{enclave}">', '      <profiles>',
                  f'        <profile ns="/{namespace}" node="{name}">',
                  *_topics('publish', p.publish, i), *_topics('subscribe', p.subscribe, i),
                  f'{i}<services reply="ALLOW">', *(f'{i}  <service>{s}</service>' for s in sorted(p.services)),
                  f'{i}</services>', '        </profile>', '      </profiles>', '    </enclave>']
    lines += ['  </enclaves>', '</policy>', '']
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='ros2 run tvc_bringup policy',
                                     description='Write the SROS2 access policy of the TVC graphs.')
    parser.add_argument('-o', '--output', help='output file (default: standard output)')
    parser.add_argument('--namespace', default=GraphOptions().namespace, help='namespace of the graph')
    args = parser.parse_args(argv)
    text = policy_xml(args.namespace.strip('/'))
    if args.output:
        with open(args.output, 'w', encoding='utf-8') as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
