"""Default node parameters: the package's own config/*.yaml (one source of truth)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory


def node_defaults(file_stem: str, node_name: str) -> dict[str, Any]:
    """``ros__parameters`` of ``node_name`` in the installed ``config/<file_stem>.yaml``.

    The file keys the node as ``/**/<node_name>`` so that, passed with
    ``--params-file``, it applies under any namespace (the launch's ``/tvc``).
    """
    path = Path(get_package_share_directory('tvc_estimation')) / 'config' / f'{file_stem}.yaml'
    with open(path, encoding='utf-8') as f:
        data = yaml.safe_load(f)
    try:
        return dict(data[f'/**/{node_name}']['ros__parameters'])
    except (KeyError, TypeError):
        raise ValueError(f'{path}: no /**/{node_name}.ros__parameters section') from None
