"""The serial bridge's parameter spec: documented and declared as specified."""

from tvc_daq_bridge.serial_node import SerialBridgeNode
from tvc_daq_bridge.serial_params import SERIAL_SPEC
from tvc_testing.params import declared_gaps, spec_gaps


def test_every_parameter_is_documented_and_declared_as_specified(node_factory):
    gains = [n for n in SERIAL_SPEC.names() if n.endswith('_gain')]
    assert spec_gaps(SERIAL_SPEC, free_text=['port', 'platform_file', 'imu_lower_frame', 'imu_upper_frame',
                                            'auth.key_dir'], unitless=gains) == []
    assert declared_gaps(node_factory(SerialBridgeNode), SERIAL_SPEC) == []
