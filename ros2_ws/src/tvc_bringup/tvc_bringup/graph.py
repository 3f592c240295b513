"""The node graph of the TVC platform, declared once.

Both the ROS launch files (``launch/sim.launch.py``, ``launch/hardware.launch.py``)
and the launcher that works without ros2cli (``tvc_bringup.launcher``) build
their processes from these declarations, so names, parameters and remaps
are the same whichever way the graph is started.

Simulated and real hardware differ by one node: ``tvc_sim plant`` or
``tvc_daq_bridge serial`` publish the same hardware-side topics and take the
same ``valves/command``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tvc_bags.bag_params import RECORDER_SPEC
from tvc_control.controller_params import controller_spec
from tvc_control.planner_params import planner_spec
from tvc_control.trajectory_params import trajectory_spec
from tvc_daq_bridge.serial_params import SERIAL_SPEC
from tvc_estimation.estimator_params import ENCODERS_SPEC, ESTIMATOR_SPEC
from tvc_model.kinematics import DEFAULT_JOINT
from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import DEFAULT_LOAD, load_platform
from tvc_runtime.cpu_latency import CPU_LATENCY_ENV
from tvc_runtime.priority import IDLE, NICE_ENV
from tvc_sim.plant_params import plant_spec
from tvc_viz.specs import LIVE, MARKERS, MARKERS_TOPIC

_PLATFORM = load_platform()
_CONTROLLER, _TRAJECTORY, _PLANT = controller_spec(_PLATFORM), trajectory_spec(_PLATFORM), plant_spec(_PLATFORM)
#: The parameters of each node of the graphs (by node name), for ``node.param:=value`` overrides.
NODE_SPECS: dict[str, ParamSpec] = {s.node: s for s in (
    _CONTROLLER, _TRAJECTORY, planner_spec(_PLATFORM), ESTIMATOR_SPEC, ENCODERS_SPEC, _PLANT, SERIAL_SPEC,
    RECORDER_SPEC, MARKERS, LIVE)}
#: Parameters every node has (rclpy's own), besides its spec's.
ROS_PARAMETERS = ('use_sim_time',)
ATTITUDE_SOURCES = ('estimator', 'encoders')
SOURCE_INPUT = {'encoders': 'gimbal/joint_states', 'estimator': 'imu/lower/data_raw'}   # attitude source's input
GRAPHS = ('sim', 'hardware')
#: DDS discovery of the hardware graph: its own machine only, or (opted in) the whole subnet.
DISCOVERY = ('localhost', 'subnet')
#: ``auth``: authenticated attitude, demands and commands in the hardware graph only (default), in both, in neither.
AUTH_CHOICES = ('hardware', 'on', 'off')
#: Where the graph reads its keys from (``tools/ros2run tvc_bringup keys create`` writes them).
DEFAULT_KEY_DIR = '~/.config/tvc/keys'
#: The nodes that sign or verify (given ``auth.key_dir`` when auth is on).
AUTH_NODES = ('estimator', 'encoders', 'controller', 'planner', 'plant', 'daq_bridge')
#: Niceness of the rig markers, off the control loop (:mod:`tvc_runtime.priority`) in
#: real time: on two cores it yields to the loop's five nodes, and at 50 Hz still keeps up.  Not in lock-step,
#: where the loop runs as fast as the cores allow: there the markers would fall behind and lose sets.
OFF_LOOP_NICE = 10
#: Priority of the live server in real time: the idle class (:data:`tvc_runtime.priority.IDLE`), which runs only
#: on a core the loop leaves free and which the loop's threads preempt at once.  Its lag costs only the view (no
#: record depends on it); on a saturated machine the view stalls rather than delay the loop.
VIEWER_PRIORITY = IDLE
#: ``cpu_latency``: hold a CPU wake-up latency request while the graph runs (on) or not (off).
CPU_LATENCY_CHOICES = ('on', 'off')
#: The bound requested, us (:mod:`tvc_runtime.cpu_latency`): 0, cores that poll instead of sleeping.
CPU_LATENCY_US = 0


@dataclass
class NodeSpec:
    """One process of the graph, as ``ros2 run package executable --ros-args ...``."""

    package: str
    executable: str
    name: str
    parameters: dict[str, Any] = field(default_factory=dict)
    param_files: list[str] = field(default_factory=list)
    remappings: list[tuple[str, str]] = field(default_factory=list)
    arguments: list[str] = field(default_factory=list)
    required: bool = False   # the graph ends when a required node exits
    environment: dict[str, str | None] = field(default_factory=dict)   # for this process (None: unset)
    nice: int | str = 0      # CPU priority of the process (tvc_runtime.priority's NICE_ENV); 0: the default
    cpu_latency_us: int | None = None   # the CPU latency request the process holds (CPU_LATENCY_ENV); None: none

    def process_environment(self) -> dict[str, str | None]:
        """:attr:`environment` plus the priority and latency request, as the process is started with (None: unset)."""
        return {**self.environment, **({NICE_ENV: str(self.nice)} if self.nice else {}),
                **({CPU_LATENCY_ENV: str(self.cpu_latency_us)} if self.cpu_latency_us is not None else {})}

    def enclave(self, namespace: str) -> str:
        """The node's SROS2 enclave, ``/<namespace>/<name>`` (security/policy.xml; ignored without security)."""
        return '/'.join(['', *filter(None, [namespace.strip('/'), self.name])])

    def ros_arguments(self, namespace: str) -> list[str]:
        """The command-line arguments ``ros2 run`` / launch_ros would pass."""
        args = list(self.arguments) + ['--ros-args', '-r', f'__node:={self.name}']
        if namespace:
            args += ['-r', f'__ns:=/{namespace.strip("/")}']
        args += ['--enclave', self.enclave(namespace)]
        for f in self.param_files:
            args += ['--params-file', f]
        for key, value in self.parameters.items():
            args += ['-p', f'{key}:={_param_text(value)}']
        for src, dst in self.remappings:
            args += ['-r', f'{src}:={dst}']
        return args


def _param_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_param_text(v) for v in value) + ']'
    return str(value)


@dataclass
class GraphOptions:
    """The choices a user makes when starting the graph (launch arguments, :data:`ARGUMENTS`).

    Defaults that set a node parameter are that parameter's default in the
    node's spec; ``seed`` and ``duration`` are the graph's own (a finite
    lock-step run, the seed of the reference bags).
    """

    joint: str = DEFAULT_JOINT
    load: str = DEFAULT_LOAD
    trajectory: str = _TRAJECTORY['trajectory'].default
    controller: str = _CONTROLLER['controller'].default
    attitude_source: str = ATTITUDE_SOURCES[0]
    estimator: str = ESTIMATOR_SPEC['filter'].default
    mode: str = _PLANT['mode'].default
    fluid: str = _PLANT['fluid'].default
    seed: int = 1
    duration: float = 6.0          # sim s of the run (lock-step); 0 = until stopped
    namespace: str = 'tvc'
    shadow_estimator: bool = False  # also run the IMU filter on attitude/estimate (sec. 5.4.1 validation)
    record: bool = False
    bag: str = ''                  # output of the recorder when record is on
    port: str = SERIAL_SPEC['port'].default     # hardware only
    discovery: str = DISCOVERY[0]  # hardware only: DDS discovery range (ROS_AUTOMATIC_DISCOVERY_RANGE)
    static_peers: str = ''         # hardware only: ';'-separated hosts discovered besides (ROS_STATIC_PEERS)
    live: bool = False             # serve the graph read-only to Foxglove (tvc_viz live, ws://127.0.0.1:8765)
    config_dir: str = ''           # directory of per-node YAML files ('' = packaged)
    auth: str = AUTH_CHOICES[0]    # which graphs sign and verify (AUTH_CHOICES)
    key_dir: str = DEFAULT_KEY_DIR  # the graph's keys, when auth is on
    cpu_latency: str = CPU_LATENCY_CHOICES[0]   # the loop's pacing node holds a CPU wake-up latency request
    extra: dict[str, dict[str, Any]] = field(default_factory=dict)   # node name -> parameter overrides

    def validate(self) -> None:
        """Raise ValueError naming the first invalid option."""
        for name, arg in ARGUMENTS.items():
            if arg.choices and getattr(self, name) not in arg.choices:
                raise ValueError(f'{name}={getattr(self, name)!r}: expected one of {arg.choices}')
        if self.duration < 0:
            raise ValueError(f'duration={self.duration}: must be >= 0')
        if self.record and not self.bag:
            raise ValueError('record=true needs bag=<output path>')
        if any(c.isspace() for c in self.static_peers):
            raise ValueError(f'static_peers={self.static_peers!r}: hosts separated by ";", no spaces')
        if self.joint == 'homokinetic' and self.attitude_source == 'encoders':
            raise ValueError('the homokinetic platform has no encoders (sec. 5.4): use attitude_source=estimator')


def _argument(name: str, text: str, graphs: tuple[str, ...] = GRAPHS, choices: tuple[str, ...] = (),
              param: Param | None = None) -> 'Argument':
    if param is not None:       # the node parameter it sets: its description (with unit) and choices
        text, choices = f'{text}: {param.description}' + (f' [{param.unit}]' if param.unit else ''), param.choices
    return Argument(name, text, graphs, tuple(choices))


def arguments(graph: str) -> list['Argument']:
    """The launch arguments graph ``graph`` (``sim`` or ``hardware``) uses, in declaration order."""
    if graph not in GRAPHS:
        raise ValueError(f'unknown graph {graph!r}: expected one of {GRAPHS}')
    return [a for a in ARGUMENTS.values() if graph in a.graphs]


@dataclass(frozen=True)
class Argument:
    """A launch argument: the graphs (``sim``, ``hardware``) that use it, its description, its choices.

    The description leaves the choices out: ``DeclareLaunchArgument`` appends them.
    """

    name: str
    description: str
    graphs: tuple[str, ...]
    choices: tuple[str, ...] = ()


#: Every launch argument, described from the node parameter it sets (one field of GraphOptions each).
ARGUMENTS = {a.name: a for a in [
    _argument('joint', 'every node', param=_CONTROLLER['joint']),
    _argument('load', 'plant and controller (its gravity compensation)', param=_PLANT['load']),
    _argument('trajectory', 'trajectory node', param=_TRAJECTORY['trajectory']),
    _argument('controller', 'controller node', param=_CONTROLLER['controller']),
    _argument('attitude_source', 'attitude feedback of the controller: the IMU filter (estimator) or '
              'the gimbal encoders (gimbaled only)', choices=ATTITUDE_SOURCES),
    _argument('estimator', 'estimator node', param=ESTIMATOR_SPEC['filter']),
    _argument('mode', 'plant', ('sim',), param=_PLANT['mode']),
    _argument('fluid', 'plant', ('sim',), param=_PLANT['fluid']),
    _argument('seed', 'plant: seed of the sensor noise and biases (the reference bags: 1)', ('sim',)),
    _argument('duration', 'sim s of the run, then the graph ends (lock-step); 0 = until stopped', ('sim',)),
    _argument('namespace', 'namespace of every node and topic'),
    _argument('shadow_estimator', 'also run the IMU filter on attitude/estimate beside the encoders '
              '(sec. 5.4.1 validation)'),
    _argument('record', 'record every topic of the run to bag (from set 0 in lock-step)'),
    _argument('bag', 'output directory of the recording (record:=true)'),
    _argument('port', 'serial bridge', ('hardware',), param=SERIAL_SPEC['port']),
    _argument('discovery', 'DDS discovery of the graph: localhost (the default: only processes on this '
              'machine discover the graph) or subnet (opt in: every machine on the subnet can, and can '
              'publish to it; see the README\'s threat model)', ('hardware',), choices=DISCOVERY),
    _argument('static_peers', "hosts discovered besides localhost, ';'-separated (ROS_STATIC_PEERS; "
              "'': none)", ('hardware',)),
    _argument('live', 'serve the graph read-only to Foxglove (tvc_viz live server, ws://127.0.0.1:8765)'),
    _argument('config_dir', "directory of per-node parameter override files <node>.yaml ('': each "
              "package's config/)"),
    _argument('auth', 'authenticated attitude, valves/demand and valves/command (HMAC-SHA256 tags, '
              'README): in the hardware graph only, in every graph, or off', choices=AUTH_CHOICES),
    _argument('key_dir', 'directory of the keys when auth is on (tools/ros2run tvc_bringup keys create DIR)'),
    _argument('cpu_latency', f'the node that paces the loop (plant, serial bridge) holds a PM QoS request that '
              f'every core wake within {CPU_LATENCY_US} us (/dev/cpu_dma_latency, as cyclictest does: faster '
              'wake-ups, more power; needs the right to open it, README)', choices=CPU_LATENCY_CHOICES),
]}


def _config(opts: GraphOptions, package: str, name: str, share: callable) -> list[str]:
    base = Path(opts.config_dir) if opts.config_dir else Path(share(package)) / 'config'
    f = base / f'{name}.yaml'
    return [str(f)] if f.exists() else []


def control_nodes(opts: GraphOptions, share: callable) -> list[NodeSpec]:
    """Everything but the hardware side: attitude source, trajectory, controller, planner."""
    sim_time = {'use_sim_time': opts.mode == 'lockstep'}
    nodes = []
    if opts.attitude_source == 'estimator':
        nodes.append(NodeSpec('tvc_estimation', 'complementary', 'estimator',
                              {**sim_time, 'joint': opts.joint, 'filter': opts.estimator},
                              _config(opts, 'tvc_estimation', 'estimator', share)))
    else:
        nodes.append(NodeSpec('tvc_estimation', 'encoders', 'encoders', {**sim_time, 'joint': opts.joint},
                              _config(opts, 'tvc_estimation', 'encoders', share)))
        if opts.shadow_estimator:
            nodes.append(NodeSpec('tvc_estimation', 'complementary', 'estimator',
                                  {**sim_time, 'joint': opts.joint, 'filter': opts.estimator},
                                  _config(opts, 'tvc_estimation', 'estimator', share),
                                  remappings=[('attitude', 'attitude/estimate'),
                                              ('imu/data', 'imu/estimate')]))
    nodes += [
        NodeSpec('tvc_control', 'trajectory', 'trajectory',
                 # in lock-step, sim time starts at 0 with the run: rest from there
                 {**sim_time, 'trajectory': opts.trajectory, 'joint': opts.joint,
                  **({'start_time': 0.0} if opts.mode == 'lockstep' else {})},
                 _config(opts, 'tvc_control', 'trajectory', share)),
        NodeSpec('tvc_control', 'controller', 'controller',
                 # in lock-step, each attitude waits for its setpoint: a run independent of scheduling
                 {**sim_time, 'controller': opts.controller, 'joint': opts.joint, 'load': opts.load,
                  **({'await_setpoint': True} if opts.mode == 'lockstep' else {})},
                 _config(opts, 'tvc_control', 'controller', share)),
        NodeSpec('tvc_control', 'planner', 'planner', dict(sim_time),
                 _config(opts, 'tvc_control', 'planner', share)),
    ]
    return nodes


def _apply_auth(nodes: list[NodeSpec], opts: GraphOptions, graph: str) -> list[NodeSpec]:
    """Point every signing and verifying node at the key directory when ``auth`` is on for ``graph``.

    The controller accepts attitudes from the attitude source only; the other receivers' accepted
    senders are their spec defaults (planner: controller; plant and bridge: planner).
    """
    if opts.auth == 'off' or (opts.auth == 'hardware' and graph != 'hardware'):
        return nodes
    key_dir = os.path.abspath(os.path.expanduser(opts.key_dir))
    for n in nodes:
        if n.name in AUTH_NODES:
            n.parameters['auth.key_dir'] = key_dir
        if n.name == 'controller':
            n.parameters['auth.accept'] = opts.attitude_source
    return nodes


def recorded_topics(opts: GraphOptions) -> list[str]:
    """The topics the simulation graph publishes under its namespace (what its bag must hold from the start)."""
    sensors = ['imu/lower/data_raw', 'imu/upper/data_raw', 'actuators/state', 'sim/ground_truth']
    if opts.joint == 'gimbaled':
        sensors.append('gimbal/joint_states')
    estimates = ['attitude/estimate', 'imu/estimate'] if opts.shadow_estimator else []
    filtered = ['imu/data'] if opts.attitude_source == 'estimator' else []
    return sensors + ['attitude', 'attitude/setpoint', 'valves/demand', 'valves/command', MARKERS_TOPIC] + \
        filtered + estimates


def view_nodes(opts: GraphOptions, source: str) -> list[NodeSpec]:
    """The rig markers (drawn from ``source``: ``ground_truth`` or ``attitude``) and, when ``live``, the live server."""
    sim_time = {'use_sim_time': opts.mode == 'lockstep'}
    realtime = opts.mode == 'realtime'
    nice = OFF_LOOP_NICE if realtime else 0
    nodes = [NodeSpec('tvc_viz', 'markers', 'rig_markers',
                      {**sim_time, 'joint': opts.joint, 'load': opts.load, 'source': source,
                       # in lock-step each set is drawn with its own setpoint: bags independent of scheduling;
                       # and on arrival: the plant does not wait for the picture, nothing competes
                       **({'await_setpoint': True, 'draw_delay': 0.0} if opts.mode == 'lockstep' else {})},
                      nice=nice)]
    if opts.live:
        nodes.append(NodeSpec('tvc_viz', 'live', 'live_server', dict(sim_time),
                              nice=VIEWER_PRIORITY if realtime else 0))
    return nodes


def recorder_node(opts: GraphOptions) -> list[NodeSpec]:
    if not opts.record:
        return []
    return [NodeSpec('tvc_bags', 'record', 'recorder', {'use_sim_time': opts.mode == 'lockstep'},
                     arguments=['-a', '-o', opts.bag])]


def _latency_request(opts: GraphOptions) -> int | None:
    """The CPU latency request of the loop's pacing node, us (None: ``cpu_latency=off``)."""
    return CPU_LATENCY_US if opts.cpu_latency == 'on' else None


def simulation_graph(opts: GraphOptions, share: callable) -> list[NodeSpec]:
    """Plant simulator plus the control graph.

    Parameters
    ----------
    opts : GraphOptions
        Validated choices.
    share : callable
        ``share(package) -> str``, the package's share directory (ament index).
    """
    opts.validate()
    plant = NodeSpec('tvc_sim', 'plant', 'plant',
                     {'joint': opts.joint, 'load': opts.load, 'fluid': opts.fluid, 'seed': opts.seed,
                      'mode': opts.mode, 'duration': float(opts.duration)},
                     _config(opts, 'tvc_sim', 'plant', share), required=opts.duration > 0,
                     cpu_latency_us=_latency_request(opts))
    # The recorder starts first so that it has discovered the topics before step 0.
    others = recorder_node(opts) + control_nodes(opts, share) + view_nodes(opts, 'ground_truth')
    if opts.mode == 'lockstep':
        # set 0 waits for the whole loop, so that a run does not depend on process start-up order:
        # the attitude source, controller and planner listening, the trajectory and planner talking
        plant.parameters['start_subscribers'] = [SOURCE_INPUT[opts.attitude_source], 'attitude', 'valves/demand']
        # the shadow estimator (outside the loop) estimates from set 0 on; the bag holds every topic from set 0 on
        # the rig markers draw set 0 too
        waits = ([f'estimator {SOURCE_INPUT["estimator"]}'] if opts.shadow_estimator else []) + \
            ['rig_markers sim/ground_truth', 'rig_markers attitude/setpoint'] + \
            ([f'recorder {t}' for t in recorded_topics(opts)] if opts.record else [])
        if waits:      # (an empty list would reach the plant as a parameter of no type)
            plant.parameters['start_node_subscriptions'] = waits
        plant.parameters['start_publishers'] = ['valves/command', 'attitude/setpoint']
        # every sim-time node subscribes /clock once (the trajectory ticks on the subscription that
        # also sets its clock): none may miss the /clock of set 0
        plant.parameters['start_clock_subscribers'] = sum(bool(n.parameters.get('use_sim_time')) for n in others)
    nodes = others + [plant]
    return _apply_overrides(_apply_auth(nodes, opts, 'sim'), opts)


def hardware_graph(opts: GraphOptions, share: callable) -> list[NodeSpec]:
    """The serial DAQ bridge in place of the plant: same topics, same remaps; discovery confined.

    Every process gets :func:`discovery_environment` (localhost only unless
    ``discovery=subnet``): a rig's valves must not be reachable from the
    building's network by default.
    """
    opts.validate()
    opts.mode = 'realtime'
    bridge = NodeSpec('tvc_daq_bridge', 'serial', 'daq_bridge', {'port': opts.port},
                      _config(opts, 'tvc_daq_bridge', 'serial', share), required=True,
                      cpu_latency_us=_latency_request(opts))
    nodes = recorder_node(opts) + control_nodes(opts, share) + view_nodes(opts, 'attitude') + [bridge]
    for n in nodes:                 # the whole graph discovers alike (localhost unless opted in)
        n.environment.update(discovery_environment(opts, share))
    return _apply_overrides(_apply_auth(nodes, opts, 'hardware'), opts)


#: The Fast DDS profile of ``discovery=localhost``: the participants' UDP transport on the loopback only.
LOCALHOST_PROFILE = 'security/fastdds_localhost.xml'


def discovery_environment(opts: GraphOptions, share: callable) -> dict[str, str | None]:
    """Environment of every process of the hardware graph (None: removed): who can discover it.

    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` and ``ROS_STATIC_PEERS`` are ROS 2
    Jazzy's discovery options (rmw_fastrtps honours them; the deprecated
    ``ROS_LOCALHOST_ONLY`` would override the range, so it is removed).  The
    LOCALHOST range only stops the graph looking beyond this machine; with no
    static peers, :data:`LOCALHOST_PROFILE` (``FASTRTPS_DEFAULT_PROFILES_FILE``)
    also binds its transport to the loopback, so that a machine naming this
    host as its static peer cannot join either.
    """
    env: dict[str, str | None] = {'ROS_AUTOMATIC_DISCOVERY_RANGE': opts.discovery.upper(),
                                  'ROS_STATIC_PEERS': opts.static_peers or None, 'ROS_LOCALHOST_ONLY': None}
    if opts.discovery == 'localhost' and not opts.static_peers:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(Path(share('tvc_bringup')) / LOCALHOST_PROFILE)
    return env


def discovery_message(opts: GraphOptions) -> str:
    """The line the hardware graph logs when it starts: who can discover it."""
    if opts.discovery == 'localhost' and not opts.static_peers:
        return ('discovery: localhost only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, UDP on the loopback '
                f'only: {LOCALHOST_PROFILE}); discovery:=subnet or static_peers:=HOST opens it')
    peers = f', static peers {opts.static_peers} (every interface)' if opts.static_peers else ''
    if opts.discovery == 'localhost':
        return f'discovery: localhost (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST){peers}: those hosts can join the graph'
    return (f'discovery: SUBNET (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET){peers}: every machine on the subnet '
            'can discover the graph and publish to it')


def _apply_overrides(nodes: list[NodeSpec], opts: GraphOptions) -> list[NodeSpec]:
    known = {n.name for n in nodes}
    unknown = sorted(set(opts.extra) - known)
    if unknown:
        raise ValueError(f'parameter overrides for unknown node {unknown[0]!r} (nodes: {sorted(known)})')
    for n in nodes:
        spec = NODE_SPECS[n.name]
        for name, value in opts.extra.get(n.name, {}).items():
            if name in ROS_PARAMETERS:
                n.parameters[name] = value
            elif name not in spec:
                raise ValueError(f'{n.name}.{name}: {n.name} has no parameter {name!r}')
            else:
                # ParamSpecError (a ValueError) names it; ranges from the packaged platform (a node
                # given another platform_file checks again against its own when it starts)
                n.parameters[name] = spec[name].check(value)
    return nodes
