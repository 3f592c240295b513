"""The plant's parameter spec: documented and declared as specified."""

from tvc_model.params import load_platform
from tvc_sim.plant_node import PlantNode
from tvc_sim.plant_params import plant_spec
from tvc_testing.params import declared_gaps, spec_gaps


def test_every_parameter_is_documented_and_declared_as_specified(node_factory):
    spec = plant_spec(load_platform())
    assert spec_gaps(spec, free_text=['start_subscribers', 'start_publishers', 'start_node_subscriptions',
                                      'platform_file', 'auth.key_dir']) == []
    assert declared_gaps(node_factory(PlantNode), spec) == []
    assert spec['period'].default == load_platform().daq.period
