"""Build a ``launch.LaunchDescription`` from the graph declaration.

Used by ``launch/sim.launch.py`` and ``launch/hardware.launch.py`` on a ROS 2
installation; imports launch and launch_ros, which are not on PyPI, only in
:func:`generate`.  Each file declares only the arguments of its graph
(:func:`tvc_bringup.graph.arguments`), described from the node parameters
they set, and passes ``node.param:=value`` overrides on as the ``graph``
launcher does (:func:`tvc_bringup.launcher.parse_launch_arguments`).
"""

from __future__ import annotations

from typing import Any, Mapping

from .graph import GraphOptions, arguments, discovery_environment, discovery_message, hardware_graph, simulation_graph


def declared_arguments(kind: str) -> list[dict[str, Any]]:
    """The ``DeclareLaunchArgument`` keyword arguments of graph ``kind``, in order."""
    defaults = GraphOptions()
    return [{'name': a.name, 'default_value': _text(getattr(defaults, a.name)), 'description': a.description,
             'choices': list(a.choices) or None} for a in arguments(kind)]


def launch_pairs(kind: str, configurations: Mapping[str, str]) -> list[str]:
    """``name:=value`` pairs of a launch context for :func:`~tvc_bringup.launcher.parse_launch_arguments`.

    The declared arguments of ``kind`` and every ``node.param`` given on the
    ``ros2 launch`` command line (launch keeps undeclared ones too).
    """
    names = [a.name for a in arguments(kind)]
    return [f'{n}:={configurations[n]}' for n in names if n in configurations] + \
        [f'{k}:={v}' for k, v in configurations.items() if '.' in k]


def generate(kind: str):
    """LaunchDescription with one DeclareLaunchArgument per argument of graph ``kind``."""
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import (DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler,
                                SetEnvironmentVariable, UnsetEnvironmentVariable)
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown
    from launch_ros.actions import Node

    from .launcher import parse_launch_arguments

    declared = [DeclareLaunchArgument(**a) for a in declared_arguments(kind)]

    def setup(context):
        opts = parse_launch_arguments(launch_pairs(kind, context.launch_configurations), kind)
        build = simulation_graph if kind == 'sim' else hardware_graph
        actions = []
        if kind == 'hardware':      # every node of the graph discovers alike (before any is started)
            actions.append(LogInfo(msg=discovery_message(opts)))
            for name, value in discovery_environment(opts, get_package_share_directory).items():
                actions.append(UnsetEnvironmentVariable(name) if value is None else SetEnvironmentVariable(name, value))
        for spec in build(opts, get_package_share_directory):
            node = Node(package=spec.package, executable=spec.executable, name=spec.name,
                        namespace=opts.namespace, output='screen',
                        parameters=[*spec.param_files, spec.parameters],
                        remappings=spec.remappings, arguments=spec.arguments,
                        ros_arguments=['--enclave', spec.enclave(opts.namespace)],
                        # (the unset ones are unset for the whole launch above)
                        additional_env={k: v for k, v in spec.process_environment().items() if v is not None})
            actions.append(node)
            if spec.required:
                actions.append(RegisterEventHandler(OnProcessExit(
                    target_action=node, on_exit=[EmitEvent(event=Shutdown(reason=f'{spec.name} exited'))])))
        return actions

    return LaunchDescription([*declared, OpaqueFunction(function=setup)])


def _text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return str(value)
