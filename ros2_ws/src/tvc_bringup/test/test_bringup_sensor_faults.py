"""Broken sensors at the bridge, over a real pseudo-terminal: NaN on the topic, ERROR on /diagnostics,
a degraded attitude from the encoder node and a null demand from the controller."""

import dataclasses
import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState
from tvc_interfaces.msg import ActuatorState, Attitude, ValveDemand
from tvc_model.params import load_platform
from tvc_testing.fixtures import spin_until

from tvc_control.controller_node import ControllerNode
from tvc_daq_bridge.serial_node import SerialBridgeNode
from tvc_estimation.encoder_node import EncoderNode
from tvc_sim.daq_emulator import DaqEmulator

PLATFORM = load_platform()
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
INT32_MAX = (1 << 31) - 1


@pytest.fixture
def rig(tmp_path, node_factory):
    link = str(tmp_path / 'daq')
    emu = DaqEmulator(PLATFORM, link=link, seed=3, spool_encoders=True)
    tamper = {}
    frame = emu._frame
    emu._frame = lambda: dataclasses.replace(frame(), **tamper)      # the hostile DAQ's frames
    emu.start()
    bridge = node_factory(SerialBridgeNode, parameter_overrides=[
        Parameter('port', value=link), Parameter('diagnostics_period', value=0.2)])
    nodes = node_factory(EncoderNode), node_factory(ControllerNode)
    probe = node_factory('probe')
    got = {k: [] for k in ('joints', 'actuators', 'diag', 'attitude', 'demand')}
    probe.create_subscription(JointState, 'gimbal/joint_states', got['joints'].append, qos_profile_sensor_data)
    probe.create_subscription(ActuatorState, 'actuators/state', got['actuators'].append,
                              qos_profile_sensor_data)
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: got['diag'].extend(
        s for s in m.status if 'DAQ serial link' in s.name), RELIABLE)
    probe.create_subscription(Attitude, 'attitude', got['attitude'].append, 10)
    probe.create_subscription(ValveDemand, 'valves/demand', got['demand'].append, 10)
    assert bridge.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert bridge.trigger_activate() == TransitionCallbackReturn.SUCCESS
    yield emu, tamper, bridge, got
    bridge._stop_link()
    emu.stop()
    del nodes


def error_naming(got, channel):
    return lambda: any(s.level == DiagnosticStatus.ERROR and channel in s.message for s in got['diag'])


@pytest.mark.parametrize('counts', [INT32_MAX, 500])         # int32 max, and 90 deg (500 x 0.18 deg)
def test_implausible_encoder_is_nan_and_the_attitude_degraded(rig, executor, counts):
    emu, tamper, bridge, got = rig
    assert spin_until(executor, lambda: len(got['attitude']) >= 5, timeout=10.0)
    assert got['attitude'][-1].status == Attitude.STATUS_CALIBRATED
    tamper['encoders'] = (counts, 0)
    assert spin_until(executor, error_naming(got, 'gimbal_alpha'), timeout=10.0)
    # the joint states are best effort and may arrive after the diagnostics that name the fault
    assert spin_until(executor, lambda: any(math.isnan(m.position[0]) for m in got['joints']), timeout=10.0)
    assert not any(abs(m.position[0]) > 1.0 for m in got['joints'])      # never published as valid
    assert spin_until(executor, lambda: got['attitude'][-1].status == Attitude.STATUS_DEGRADED, timeout=5.0)
    assert math.isnan(got['attitude'][-1].alpha)
    assert spin_until(executor, lambda: got['demand'] and got['demand'][-1].status
                      == ValveDemand.STATUS_INVALID_INPUT, timeout=5.0)
    assert list(got['demand'][-1].output) == [0.0, 0.0]               # the controller demands null
    del tamper['encoders']                                             # plausible again: recovers
    assert spin_until(executor, lambda: got['attitude'][-1].status == Attitude.STATUS_CALIBRATED,
                      timeout=10.0)
    n = len(got['diag'])
    assert spin_until(executor, lambda: len(got['diag']) > n + 1, timeout=5.0)
    assert got['diag'][-1].level != DiagnosticStatus.ERROR
    assert {kv.key: kv.value for kv in got['diag'][-1].values}['faults.gimbal_alpha'] == '1'


def test_spool_at_int32_max_and_zero_adc_codes_are_named_faults(rig, executor):
    emu, tamper, bridge, got = rig
    assert spin_until(executor, lambda: len(got['actuators']) >= 5, timeout=10.0)
    tamper.update(spool=(INT32_MAX, 0), adc=(0,) * 8)
    assert spin_until(executor, lambda: error_naming(got, 'spool_ha1')()
                      and error_naming(got, 'pressure_supply')(), timeout=10.0)
    a = got['actuators'][-1]
    assert math.isnan(a.spool_angle[0]) and math.isnan(a.supply_pressure)
    assert all(math.isnan(x) for x in list(a.pressure_a) + list(a.pressure_b))
    assert not any(x < -1e5 for m in got['actuators'] for x in m.pressure_a)    # no -2.15 bar published
