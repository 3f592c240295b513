"""Every package.xml declares what its package imports, and nothing else.

The Python imports of each package of the workspace (AST, function-level
imports included) are mapped onto package.xml keys: workspace and ROS packages
by name, third-party modules by :data:`THIRD_PARTY`, the standard library
ignored.  A package's modules and launch files give its ``exec_depend``\\ s; its
tests and benchmarks the ``test_depend``\\ s beyond those.  The one run-time
dependency that is no import: the packages whose executables the graph
launches (``NodeSpec('<package>', ...)`` in ``tvc_bringup/graph.py``).
"""

from __future__ import annotations

import ast
import os
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]
#: Python module -> package.xml key (rosdep key: the distribution's package, or ``-pip`` for PyPI).
THIRD_PARTY = {
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'serial': 'python3-serial', 'matplotlib': 'python3-matplotlib', 'pytest': 'python3-pytest',
    'hypothesis': 'python3-hypothesis', 'cobs': 'python3-cobs-pip', 'crc': 'python3-crc-pip',
    'mcap': 'python3-mcap-pip', 'mcap_ros2': 'python3-mcap-ros2-support-pip',
    'rosbags': 'python3-rosbags-pip', 'mpl_toolkits': 'python3-matplotlib',
    'foxglove': 'python3-foxglove-sdk-pip', 'websockets': 'python3-websockets', 'tqdm': 'python3-tqdm',
    'vqf': 'python3-vqf-pip',
}
#: ROS 2 packages imported by their own name.
ROS = {'rclpy', 'launch', 'launch_ros', 'ament_index_python', 'builtin_interfaces', 'rcl_interfaces',
       'rosgraph_msgs', 'std_msgs', 'std_srvs', 'sensor_msgs', 'geometry_msgs', 'diagnostic_msgs',
       'lifecycle_msgs', 'visualization_msgs'}
#: Lazy imports of a package that depends on the importer (declaring them would be a cycle):
#: the emulator's ``--firmware c`` loads tvc_daq_firmware, which builds on tvc_sim.
LAZY = {'tvc_sim': {'tvc_daq_firmware'}}
#: Test dependencies used at run time through another package, not imported by the tests:
#: the serial-loop test runs the emulator with ``--firmware c``.
INDIRECT_TEST = {'tvc_bringup': {'tvc_daq_firmware'}}
#: Packages whose package.xml another change owns, checked once that is merged.
DEFERRED: dict[str, str] = {}
PACKAGES = sorted(p.parent.name for p in SRC.glob('*/package.xml') if (p.parent / 'setup.py').exists())


def _imports(files) -> set[str]:
    """Top-level names of the absolute imports in ``files``."""
    out = set()
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Import):
                out |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                out.add(node.module.split('.')[0])
    return out


def _keys(package: str, modules: set[str]) -> set[str]:
    """package.xml keys of imported modules (the standard library and the package itself left out)."""
    keys = set()
    for m in modules - set(sys.stdlib_module_names) - {package, '__future__'}:
        if m.startswith('tvc_') or m in ROS:
            keys.add(m)
        else:
            assert m in THIRD_PARTY, f'{package} imports {m}: add its package.xml key to THIRD_PARTY'
            keys.add(THIRD_PARTY[m])
    return keys


def _declared(package: str) -> tuple[set[str], set[str]]:
    root = ET.parse(SRC / package / 'package.xml').getroot()
    run = {e.text.strip() for tag in ('exec_depend', 'depend') for e in root.iter(tag)}
    return run, {e.text.strip() for e in root.iter('test_depend')}


def _launched() -> set[str]:
    """Packages whose executables the graph declares (``NodeSpec('<package>', ...)``)."""
    tree = ast.parse((SRC / 'tvc_bringup' / 'tvc_bringup' / 'graph.py').read_text())
    return {n.args[0].value for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', None) == 'NodeSpec' and isinstance(n.args[0], ast.Constant)}


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_declares_exactly_what_the_package_imports(package):
    if package in DEFERRED:
        pytest.skip(DEFERRED[package])
    root = SRC / package
    code = [*(root / package).rglob('*.py'), *(root / 'launch').glob('*.py')]
    tests = [*(root / 'test').rglob('*.py'), *(root / 'bench').rglob('*.py')]
    run_needed = _keys(package, _imports(code)) - LAZY.get(package, set())
    local = {f.stem for f in tests}          # a bench or test module imported by a sibling
    test_needed = _keys(package, _imports(tests) - local) - run_needed
    launched = _launched() if package == 'tvc_bringup' else set()
    run, test = _declared(package)
    assert run_needed - run == set(), f'{package}: imported, not an exec_depend'
    assert run - run_needed - launched == set(), f'{package}: exec_depend never imported'
    assert test_needed - test - run == set(), f'{package}: imported by tests, not a test_depend'
    assert test - test_needed - INDIRECT_TEST.get(package, set()) == set(), \
        f'{package}: test_depend never imported by its tests'


def test_the_serial_bridge_builds_without_the_simulator(processes):
    """``colcon build --packages-up-to tvc_daq_bridge`` (the rig's computer) builds no tvc_sim (nor its C core)."""
    colcon = shutil.which('colcon') or pytest.skip('colcon is not installed')
    out = processes.run([colcon, '--log-base', os.devnull, 'list', '--packages-up-to', 'tvc_daq_bridge',
                         '--names-only', '--base-paths', str(SRC)], capture_output=True, text=True,
                        timeout=120, check=True).stdout.split()
    assert sorted(out) == ['tvc_daq_bridge', 'tvc_interfaces', 'tvc_model', 'tvc_runtime', 'tvc_testing']
