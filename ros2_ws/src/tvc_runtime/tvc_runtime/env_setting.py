"""A process setting read from an environment variable: an integer in a range, or one of a few words.

The graph declaration hands a node process its priority and latency request
this way (:mod:`tvc_runtime.priority`, :mod:`tvc_runtime.cpu_latency`), and
:mod:`tvc_runtime.runner` reads them before rclpy starts.  Plain Python.
"""

from __future__ import annotations

from typing import Mapping


def integer_setting(environ: Mapping[str, str], name: str, hi: int, words: tuple[str, ...] = (),
                    unit: str = '') -> int | str | None:
    """The value of ``environ[name]``: None when unset or blank, one of ``words``, or an integer 0 to ``hi``.

    Raises
    ------
    ValueError
        On anything else, naming the variable and what it takes.
    """
    text = environ.get(name, '').strip()
    if not text:
        return None
    if text in words:
        return text
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= hi:
        expected = f'an integer 0 to {hi}' + (f' ({unit})' if unit else '') + \
            ''.join(f' or {w!r}' for w in words)
        raise ValueError(f'{name}={text!r}: expected {expected}')
    return value
