"""The MCAP writer's chunk indexes, packed into one bytearray: 57 bytes a chunk, not 0.4 kB.

Why this exists: `mcap`'s Writer keeps a `ChunkIndex` object for every chunk it writes until
`finish()` puts them in the summary. A station closes about two chunks a wall second, so over
a 2-hour run those objects alone would grow its RSS by some 6 MB, with no bound.
`pack_chunk_indexes` swaps the writer's list for a `PackedChunkIndexes`, which stores each
index as one fixed-size row and gives `ChunkIndex` objects back, one at a time, when the
summary is written. The file is byte for byte the same.

It reaches into the Writer's private list (`_Writer__chunk_indices`, mcap 1.x): when that is
not there (another mcap), it leaves the writer alone and says so by returning False, and
tests/log/test_recorder.py's per-chunk memory test fails.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator

from mcap.records import ChunkIndex
from mcap.writer import Writer

_ATTR = "_Writer__chunk_indices"
# message_start_time, message_end_time, chunk_start_offset, chunk_length, message_index_length,
# compressed_size, uncompressed_size, then the compression's number in `_compressions`
_ROW = struct.Struct("<7QB")


class PackedChunkIndexes:
    """What the Writer does with its chunk index list (append, iterate, len), in 57 B a row.

    Only indexes without message index offsets fit (the recorder writes no message indexes).
    """

    def __init__(self) -> None:
        self._rows = bytearray()
        self._compressions: list[str] = []

    def append(self, index: ChunkIndex) -> None:
        if index.message_index_offsets:
            raise ValueError("a packed chunk index cannot hold message index offsets")
        if index.compression not in self._compressions:
            self._compressions.append(index.compression)
        self._rows += _ROW.pack(
            index.message_start_time,
            index.message_end_time,
            index.chunk_start_offset,
            index.chunk_length,
            index.message_index_length,
            index.compressed_size,
            index.uncompressed_size,
            self._compressions.index(index.compression),
        )

    def __len__(self) -> int:
        return len(self._rows) // _ROW.size

    def __iter__(self) -> Iterator[ChunkIndex]:
        for (
            start,
            end,
            offset,
            length,
            mi_length,
            compressed,
            uncompressed,
            code,
        ) in _ROW.iter_unpack(self._rows):
            yield ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=offset,
                chunk_length=length,
                message_index_offsets={},
                message_index_length=mi_length,
                compression=self._compressions[code],
                compressed_size=compressed,
                uncompressed_size=uncompressed,
            )

    @property
    def nbytes(self) -> int:
        return len(self._rows)


def pack_chunk_indexes(writer: Writer) -> bool:
    """Give a Writer that has written no chunk yet packed chunk indexes; False if it cannot."""
    current = getattr(writer, _ATTR, None)
    if not isinstance(current, list) or current:
        return False
    setattr(writer, _ATTR, PackedChunkIndexes())
    return True
