"""Parameter specifications of the tvc_viz nodes (ROS-free; declared by the nodes with ``declare_spec``)."""

from __future__ import annotations

from tvc_model.kinematics import DEFAULT_JOINT, JOINTS
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import DEFAULT_LOAD, PLATFORM_FILE, load_platform

from .rig_model import COLOR_BY

SOURCES = ('ground_truth', 'attitude')
MARKERS_TOPIC = 'rig/markers'
LOADS = tuple(load_platform().loads)

MARKERS = ParamSpec('rig_markers', (
    PLATFORM_FILE,
    Param('joint', DEFAULT_JOINT, 'joint of the platform drawn', choices=JOINTS),
    Param('load', DEFAULT_LOAD, 'load drawn on the table', choices=LOADS),
    Param('source', 'ground_truth',
          'where the table attitude and actuator state come from: sim/ground_truth (the simulator), '
          'or attitude plus actuators/state (the real rig)', choices=SOURCES),
    Param('color_by', 'force',
          'actuator colour: force over the largest hydraulic push, or chamber pressure difference '
          'p_A - p_B over the supply pressure (blue pulls, red pushes)', choices=COLOR_BY, dynamic=True),
    Param('await_setpoint', False,
          'draw each set with the setpoint stamped for it (lock-step, where the trajectory stamps '
          'sim time), instead of the newest setpoint (real time)'),
    Param('frame_id', 'base_link', 'fixed base frame F of the markers (REP-103: x forward, z up)'),
    Param('draw_delay', 0.01,
          'wall time from a set\'s arrival to its drawing, so that the drawing (about a millisecond of '
          'CPU) runs after the control loop has answered the set rather than beside it on the same '
          'cores (the loop answers within a few ms; 0.01 s is half the DAQ period); 0 draws on arrival '
          '(lock-step, where the plant does not wait for the picture)', unit='s', lo=0.0, hi=1.0),
))

LIVE = ParamSpec('live_server', (
    Param('host', '127.0.0.1',
          'address the Foxglove WebSocket server binds to (127.0.0.1: this machine only; 0.0.0.0 '
          'exposes the read-only view to the network)'),
    Param('port', 8765, 'TCP port of the server (0 = any free port, logged)', lo=0, hi=65535),
    Param('topics', [''],
          'topics served (relative names resolve in the node namespace); empty = every topic of the '
          'namespace and /diagnostics'),
    Param('discovery_period', 1.0, 'how often new topics are looked for', unit='s', lo=0.05, hi=60.0),
    Param('forward_period', 0.05,
          'wall time between two forwards of the watched topics\' queued messages (one executor wake '
          'and one write per client for all of them; the view lags by at most this; every message is '
          'forwarded whatever the period)', unit='s', lo=0.005, hi=1.0),
    Param('message_backlog', 1024, 'outgoing messages buffered per client (the oldest is dropped)',
          lo=1, hi=1000000),
))
