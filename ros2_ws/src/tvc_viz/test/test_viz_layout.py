"""The Foxglove layout in docs/ and the matplotlib rendering of the markers."""

import json
import re
from pathlib import Path

import numpy as np

from tvc_model.params import load_platform
from tvc_viz.layout import layout_json
from tvc_viz.marker_array import to_marker
from tvc_viz.rig_model import RigModel, RigState
from tvc_viz.render import draw
from tvc_viz.specs import MARKERS_TOPIC

DOCS = Path(__file__).resolve().parents[4] / 'docs'


def test_committed_layout_is_the_generated_one():
    assert (DOCS / 'foxglove_layout.json').read_text() == layout_json('tvc')


def test_layout_shows_only_topics_the_graph_publishes():
    text = layout_json('tvc')
    # topics of the graph's contract (README, "The node graph"), and the markers
    published = {f'/tvc/{t}' for t in ('attitude', 'attitude/setpoint', 'valves/demand', 'actuators/state',
                                        MARKERS_TOPIC)} | {'/diagnostics'}
    used = set(re.findall(r'"(/[a-z_/]+?)(?:\.[a-z_\[\]0-9.]+)?"', text))
    assert used and used <= published, used - published
    panels = [p['panelType'] for p in _panels(json.loads(text)['content'])]
    assert sorted(panels) == ['DiagnosticsSummary', 'Plot', 'Plot', 'Plot', 'ThreeDee']


def _panels(node):
    if node['type'] == 'panel':
        yield node
    for item in node.get('items', []):
        yield from _panels(item['content'])


def test_render_draws_every_marker(tmp_path):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from visualization_msgs.msg import Marker
    model = RigModel(load_platform(), 'homokinetic')
    prims = model.primitives(RigState(np.array([0.1, 0.0]), np.array([500.0, -500.0]), np.zeros(2), np.zeros(2),
                                      np.array([0.05, -0.05]), (0.1, 0.3)))
    markers = [to_marker(p, Marker().header) for p in prims]
    fig = plt.figure()
    ax = fig.add_subplot(projection='3d')
    draw(ax, markers)
    assert len(ax.collections) + len(ax.lines) + len(ax.texts) >= len(markers)
    fig.savefig(tmp_path / 'rig.png', dpi=40)
    plt.close(fig)
    assert (tmp_path / 'rig.png').stat().st_size > 2_000
