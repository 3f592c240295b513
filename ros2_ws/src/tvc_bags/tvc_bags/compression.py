"""Chunk compressions of the bags: the names users give and ``mcap``'s types.

``mcap`` compresses zstd chunks (rosbag2's default) through ``zstandard`` and
lz4 chunks through ``lz4``; both are pinned in tools/requirements.lock.
"""

from __future__ import annotations

COMPRESSIONS = ('zstd', 'lz4', 'none')


def compression_type(name: str):
    """``mcap.writer.CompressionType`` for ``zstd``, ``lz4`` or ``none``."""
    from mcap.writer import CompressionType
    try:
        return {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE, '': CompressionType.NONE}[name.lower()]
    except KeyError:
        raise ValueError(f'unknown compression {name!r}; expected one of {COMPRESSIONS}') from None
