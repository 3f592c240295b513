"""Build a ``launch.LaunchDescription`` from the graph declaration.

Used by ``launch/sim.launch.py`` and ``launch/hardware.launch.py`` on a ROS 2
installation; imports launch and launch_ros, which are not on PyPI, only when
called.
"""

from __future__ import annotations

import dataclasses

from .graph import GraphOptions, hardware_graph, simulation_graph


def generate(kind: str):
    """LaunchDescription with one DeclareLaunchArgument per graph option."""
    from ament_index_python.packages import get_package_share_directory
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    from .launcher import parse_launch_arguments

    defaults = GraphOptions()
    names = [f.name for f in dataclasses.fields(GraphOptions) if f.name != 'extra']
    declared = [DeclareLaunchArgument(n, default_value=_text(getattr(defaults, n))) for n in names]

    def setup(context):
        opts = parse_launch_arguments(
            [f'{n}:={LaunchConfiguration(n).perform(context)}' for n in names])
        build = simulation_graph if kind == 'sim' else hardware_graph
        actions = []
        for spec in build(opts, get_package_share_directory):
            node = Node(package=spec.package, executable=spec.executable, name=spec.name,
                        namespace=opts.namespace, output='screen',
                        parameters=[*spec.param_files, spec.parameters],
                        remappings=spec.remappings, arguments=spec.arguments)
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
