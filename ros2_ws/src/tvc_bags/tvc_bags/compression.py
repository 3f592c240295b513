"""Chunk compression back-ends for the ``mcap`` library.

``mcap`` compresses and decompresses zstd chunks through the ``zstandard``
package, which the workspace's pinned environment does not carry; it does carry
``backports.zstd`` (the Python 3.14 ``compression.zstd`` API, pulled in by
rosbags).  :func:`ensure_zstd` gives ``mcap`` a zstandard-compatible adapter over
that module when ``zstandard`` is missing, so zstd bags (rosbag2's own bags are
zstd-compressed) can be read and written either way.  lz4 needs nothing: ``lz4``
is installed.
"""

from __future__ import annotations

import types

COMPRESSIONS = ('zstd', 'lz4', 'none')


def _zstd_module():
    try:
        from compression import zstd  # Python >= 3.14
    except ImportError:
        from backports import zstd
    return zstd


def ensure_zstd() -> str:
    """Make zstd chunks work in ``mcap``; returns the back-end used (``zstandard`` or ``zstd``)."""
    import mcap.stream_reader
    import mcap.writer
    if mcap.writer.zstandard is not None and mcap.stream_reader.zstandard is not None:
        return 'zstandard'
    zstd = _zstd_module()
    adapter = types.SimpleNamespace(
        compress=lambda data: zstd.compress(data),
        # zstandard.decompress(data, max_output_size): the size is a hint for frames
        # without a content size; zstd.decompress sizes its output itself.
        decompress=lambda data, max_output_size=0: zstd.decompress(data),
    )
    for module in (mcap.writer, mcap.stream_reader):
        if module.zstandard is None:
            module.zstandard = adapter
    return 'zstd'


def compression_type(name: str):
    """``mcap.writer.CompressionType`` for ``zstd``, ``lz4`` or ``none``."""
    from mcap.writer import CompressionType
    try:
        return {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE, '': CompressionType.NONE}[name.lower()]
    except KeyError:
        raise ValueError(f'unknown compression {name!r}; expected one of {COMPRESSIONS}') from None
