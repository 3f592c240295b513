"""Parameters of the ``planner`` node (ROS-free): the one place their defaults are written.

The drive limits (stroke, speed, acceleration, reversal dwell, step angle and
rates) are platform parameters (``tvc_model`` platform.yaml, section
``valve``), not node parameters; the period defaults to the DAQ's, so the spec
is built for a platform (:func:`planner_spec`).
"""

from __future__ import annotations

from tvc_model.param_spec import Param, ParamSpec
from tvc_model.params import PLATFORM_FILE, Platform
from tvc_runtime.authentication import auth_params


def planner_spec(platform: Platform) -> ParamSpec:
    """The planner node's parameters for ``platform``."""
    return ParamSpec('planner', [
        PLATFORM_FILE,
        Param('period', platform.daq.period, 'control period; command.step = round(stamp / period) '
              '(default: 1 / platform daq.rate; it times every command: read-only at run time)', 's',
              lo=1e-4, hi=1.0, safety=True),
        *auth_params(sender='planner', accept='controller'),   # signs valves/command, checks valves/demand
    ])
