"""The estimation nodes' parameter specs: documented and declared as specified."""

import pytest

from tvc_estimation.encoder_node import EncoderNode
from tvc_estimation.estimator_node import EstimatorNode
from tvc_estimation.estimator_params import ENCODERS_SPEC, ESTIMATOR_SPEC
from tvc_testing.params import declared_gaps, spec_gaps


@pytest.mark.parametrize('node_class, spec, unitless', [
    (EstimatorNode, ESTIMATOR_SPEC, ['weight', 'gap_periods']), (EncoderNode, ENCODERS_SPEC, [])],
    ids=['estimator', 'encoders'])
def test_every_parameter_is_documented_and_declared_as_specified(node_factory, node_class, spec, unitless):
    assert spec_gaps(spec, free_text=['fixed_frame', 'auth.key_dir', 'platform_file'], unitless=unitless) == []
    assert declared_gaps(node_factory(node_class), spec) == []
