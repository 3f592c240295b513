"""QoS profiles as rosbag2 stores them (``offered_qos_profiles``), without rclpy.

In memory a profile is a *normalized* dict: policies as rmw enum integers (the
same values as rclpy's policy enums), durations as int nanoseconds::

    {'history': 1, 'depth': 10, 'reliability': 1, 'durability': 2,
     'deadline': 0, 'lifespan': 0, 'liveliness': 1, 'liveliness_lease_duration': 0,
     'avoid_ros_namespace_conventions': False}

On disk, metadata version 9 (Jazzy) writes the policies as rmw's strings
(``keep_last``, ``reliable``, ...) and durations as ``{sec, nsec}``
(:func:`to_v9`); versions <= 8 wrote the integers.  :func:`parse_profiles`
reads both.
"""

from __future__ import annotations

from typing import Any, Iterable

import yaml

# rmw enum value -> rmw_qos_*_policy_to_str() name (None -> "unknown", as rosbag2 writes it).
HISTORY = {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'}
RELIABILITY = {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
               4: 'best_available'}
DURABILITY = {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
              4: 'best_available'}
LIVELINESS = {0: 'system_default', 1: 'automatic', 2: 'manual_by_node', 3: 'manual_by_topic',
              4: 'unknown', 5: 'best_available'}
_POLICIES = {'history': HISTORY, 'reliability': RELIABILITY, 'durability': DURABILITY,
             'liveliness': LIVELINESS}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
# RMW_DURATION_INFINITE is INT64_MAX ns; older rmw releases reported these instead
# (rosbag2_storage/qos.cpp maps them to infinite on read).
INFINITE_NS = 2 ** 63 - 1
_FOXY_INFINITES = {(0x7FFFFFFF, 0xFFFFFFFF), (0x7FFFFFFF, 0x7FFFFFFF), (9223372036, 854775807)}


def _duration(ns: int) -> dict[str, int]:
    return {'sec': int(ns) // 1_000_000_000, 'nsec': int(ns) % 1_000_000_000}


def duration_ns(d: dict[str, int]) -> int:
    """Nanoseconds of a ``{'sec', 'nsec'}`` entry, INT64_MAX for every spelling of infinite."""
    sec, nsec = int(d['sec']), int(d['nsec'])
    if (sec, nsec) in _FOXY_INFINITES:
        return INFINITE_NS
    return min(sec * 1_000_000_000 + nsec, INFINITE_NS)


def make_profile(history: int, depth: int, reliability: int, durability: int,
                 deadline_ns: int, lifespan_ns: int, liveliness: int,
                 liveliness_lease_ns: int, avoid_ros_namespace_conventions: bool) -> dict[str, Any]:
    """A version-9 profile dict from rmw enum values and durations (ns)."""
    return {
        'history': HISTORY.get(int(history), 'unknown'),
        'depth': int(depth),
        'reliability': RELIABILITY.get(int(reliability), 'unknown'),
        'durability': DURABILITY.get(int(durability), 'unknown'),
        'deadline': _duration(deadline_ns),
        'lifespan': _duration(lifespan_ns),
        'liveliness': LIVELINESS.get(int(liveliness), 'unknown'),
        'liveliness_lease_duration': _duration(liveliness_lease_ns),
        'avoid_ros_namespace_conventions': bool(avoid_ros_namespace_conventions),
    }


def profile_from_qos(qos: Any) -> dict[str, Any]:
    """Normalized profile of an rclpy ``QoSProfile`` (duck-typed: no rclpy import here)."""
    return {'history': int(qos.history), 'depth': int(qos.depth),
            'reliability': int(qos.reliability), 'durability': int(qos.durability),
            'deadline': min(int(qos.deadline.nanoseconds), INFINITE_NS),
            'lifespan': min(int(qos.lifespan.nanoseconds), INFINITE_NS),
            'liveliness': int(qos.liveliness),
            'liveliness_lease_duration': min(int(qos.liveliness_lease_duration.nanoseconds),
                                             INFINITE_NS),
            'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions)}


def to_v9(profile: dict[str, Any]) -> dict[str, Any]:
    """A normalized profile (see :func:`parse_profiles`) in the version-9 string form."""
    return make_profile(profile['history'], profile['depth'], profile['reliability'],
                        profile['durability'], profile['deadline'], profile['lifespan'],
                        profile['liveliness'], profile['liveliness_lease_duration'],
                        profile['avoid_ros_namespace_conventions'])


def dump_profiles(profiles: Iterable[dict[str, Any]]) -> str:
    """YAML text of normalized profiles, as in the MCAP channel metadata ``offered_qos_profiles``."""
    profiles = [to_v9(p) for p in profiles]
    if not profiles:
        return ''
    return yaml.safe_dump(profiles, sort_keys=False, default_flow_style=False).rstrip('\n')


def _policy_value(key: str, raw: Any) -> int:
    table = _POLICIES[key]
    if isinstance(raw, bool):
        raise ValueError(f'{key}: {raw!r} is not a QoS policy')
    if isinstance(raw, int):
        if raw not in table:
            raise ValueError(f'{key}: unknown policy value {raw}')
        return raw
    for value, name in table.items():
        if name == str(raw).lower():
            return value
    raise ValueError(f'{key}: unknown policy {raw!r}')


def parse_profiles(text_or_list: str | list | None) -> list[dict[str, Any]]:
    """Normalized (rmw enum ints, durations in ns) profiles of a v<=8 string or v9 list.

    Returns
    -------
    list of dict
        Keys as in the module docstring, policies as ints, durations as int ns.
    """
    if not text_or_list:
        return []
    items = yaml.safe_load(text_or_list) if isinstance(text_or_list, str) else text_or_list
    if not isinstance(items, list):
        raise ValueError('offered_qos_profiles: expected a list of profiles')
    out = []
    for item in items:
        p = {key: _policy_value(key, item[key]) for key in _POLICIES}
        p['depth'] = int(item['depth'])
        for key in _DURATIONS:
            p[key] = duration_ns(item[key])
        p['avoid_ros_namespace_conventions'] = bool(item['avoid_ros_namespace_conventions'])
        out.append(p)
    return out


def playback_profile(profiles: list[dict[str, Any]]) -> dict[str, Any]:
    """The QoS a player offers for a topic recorded with ``profiles`` (normalized).

    rosbag2's ``Rosbag2QoS::adapt_offer_to_recorded_offers``: when every recorded
    publisher offered the same compatibility-relevant policies (reliability,
    durability, deadline, liveliness, lease), offer that with the default history
    (keep last 10); otherwise (or with nothing recorded) the default reliable,
    volatile profile.  Policies the recording reports as unknown or system default
    are replaced by those defaults.
    """
    default = {'reliability': 1, 'durability': 2}
    if not profiles:
        return dict(default)
    keys = ('reliability', 'durability', 'deadline', 'liveliness', 'liveliness_lease_duration')
    first = profiles[0]
    if any(tuple(p[k] for k in keys) != tuple(first[k] for k in keys) for p in profiles[1:]):
        return dict(default)
    rel = first['reliability'] if first['reliability'] in (1, 2) else default['reliability']
    dur = first['durability'] if first['durability'] in (1, 2) else default['durability']
    return {'reliability': rel, 'durability': dur}
