"""Ament-index look-ups without ros2cli: where a package's share and executables are.

The same resolution ``ros2 run`` performs: the first prefix on
AMENT_PREFIX_PATH that registers the package in
``share/ament_index/resource_index/packages`` owns it; its executables are
the files in ``lib/<package>``.
"""

from __future__ import annotations

import os
from pathlib import Path


class PackageNotFound(LookupError):
    """The package is not on AMENT_PREFIX_PATH (workspace not sourced?)."""


def package_prefix(package: str) -> Path:
    """Install prefix that provides ``package``."""
    for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if p and (Path(p) / 'share' / 'ament_index' / 'resource_index' / 'packages' / package).exists():
            return Path(p)
    raise PackageNotFound(f"package '{package}' not found on AMENT_PREFIX_PATH "
                          "(source tools/env.sh, or the workspace's install/setup.bash)")


def share_directory(package: str) -> str:
    """``<prefix>/share/<package>``."""
    return str(package_prefix(package) / 'share' / package)


def executables(package: str) -> dict[str, Path]:
    """Executable files in ``<prefix>/lib/<package>`` by name."""
    lib = package_prefix(package) / 'lib' / package
    if not lib.is_dir():
        return {}
    return {p.name: p for p in sorted(lib.iterdir()) if p.is_file() and os.access(p, os.X_OK)}


def find_executable(package: str, executable: str) -> Path:
    """Path of ``executable`` of ``package``; LookupError naming the choices otherwise."""
    exes = executables(package)
    if executable not in exes:
        raise LookupError(f"no executable '{executable}' in package '{package}' "
                          f"(available: {', '.join(exes) or 'none'})")
    return exes[executable]
