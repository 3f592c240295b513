"""The launch files' arguments and the launcher's command line (no launch run: launch is not on PyPI)."""

import runpy
from pathlib import Path

import pytest

from tvc_bringup import launcher
from tvc_bringup.graph import ARGUMENTS, GraphOptions, arguments
from tvc_bringup.launch_description import declared_arguments, launch_pairs

LAUNCH = Path(__file__).resolve().parents[1] / 'launch'


@pytest.mark.parametrize('kind', ['sim', 'hardware'])
def test_each_launch_file_declares_its_graphs_arguments_described(kind):
    declared = declared_arguments(kind)
    assert [a['name'] for a in declared] == [a.name for a in arguments(kind)]
    for a in declared:
        assert len(a['description']) > 20, a['name']
        if a['choices']:
            assert a['default_value'] in a['choices']
            assert 'one of' not in a['description']        # DeclareLaunchArgument appends the choices
    by_name = {a['name']: a for a in declared}
    assert by_name['joint']['default_value'] == GraphOptions().joint == 'gimbaled'
    assert ('port' in by_name) == (kind == 'hardware') and ('fluid' in by_name) == (kind == 'sim')
    # the launch file is a two-line wrapper of generate(kind)
    text = (LAUNCH / f'{kind}.launch.py').read_text()
    assert f"generate('{kind}')" in text and 'generate_launch_description' in runpy.run_path(
        str(LAUNCH / f'{kind}.launch.py'))


def test_launch_passes_node_parameter_overrides_like_the_launcher():
    config = {'joint': 'homokinetic', 'controller': 'pi', 'controller.pi.kp': '200000', 'port': '/dev/x'}
    pairs = launch_pairs('sim', config)
    assert 'controller.pi.kp:=200000' in pairs and 'port:=/dev/x' not in pairs
    via_launch = launcher.parse_launch_arguments(pairs, 'sim')
    via_launcher = launcher.parse_launch_arguments(
        ['joint:=homokinetic', 'controller:=pi', 'controller.pi.kp:=200000'], 'sim')
    assert via_launch == via_launcher and via_launch.extra == {'controller': {'pi.kp': 200000}}


def test_launcher_options_in_any_order(capsys):
    assert launcher.main(['sim', '--print', 'joint:=homokinetic', 'controller.p.kp:=150000']) == 0
    first = capsys.readouterr().out
    assert launcher.main(['sim', 'joint:=homokinetic', '--print', 'controller.p.kp:=150000']) == 0
    assert capsys.readouterr().out == first
    assert 'p.kp:=150000.0' in first and 'joint:=homokinetic' in first
    # the process's environment is part of its command line: the view's lower priority in real time
    assert launcher.main(['sim', '--print', 'mode:=realtime', 'live:=true']) == 0
    lines = capsys.readouterr().out.splitlines()
    for node, env in (('rig_markers', 'env TVC_NICE=10 '), ('live_server', 'env TVC_NICE=idle ')):
        found = [line for line in lines if f'__node:={node}' in line]
        assert len(found) == 1 and found[0].startswith(env), found
    assert launcher.main(['hardware', 'fluid:=compressible', '--print']) == 2
    assert "unknown launch argument 'fluid' of the hardware graph" in capsys.readouterr().err


def test_every_graph_option_is_a_launch_argument():
    import dataclasses
    assert [f.name for f in dataclasses.fields(GraphOptions) if f.name != 'extra'] == list(ARGUMENTS)


def _show_args(kind):
    """What ``ros2 launch tvc_bringup <kind>.launch.py --show-args`` prints for the declared arguments.

    The format of ros2launch's ``print_arguments_of_launch_description``, with the description
    ``DeclareLaunchArgument`` builds from ``choices`` ("<description>. Valid choices are: [...]")
    and the default as ``TextSubstitution.describe()`` gives it.
    """
    out = ["Arguments (pass arguments as '<name>:=<value>'):"]
    for a in declared_arguments(kind):
        text = a['description'] + (f". Valid choices are: {a['choices']}" if a['choices'] else '')
        out.append(f"\n    '{a['name']}':\n        " + '\n        '.join(text.splitlines())
                   + f"\n        (default: '{a['default_value']}')")
    return '\n'.join(out)


@pytest.mark.parametrize('kind', ['sim', 'hardware'])
def test_readme_shows_the_launch_arguments_as_ros2_launch_prints_them(kind):
    readme = (Path(__file__).resolve().parents[4] / 'README.md').read_text()
    block = f'$ ros2 launch tvc_bringup {kind}.launch.py --show-args\n{_show_args(kind)}\n```'
    assert block in readme, f'README is out of date; the {kind} block is:\n{block}'
