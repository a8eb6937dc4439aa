"""Packed chunk indexes: the file is byte for byte what the stock mcap Writer writes, and a
chunk index survives the packing whatever its values."""

from __future__ import annotations

import io

import pytest
from hypothesis import given
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.records import ChunkIndex
from mcap.writer import CompressionType, Writer

from gcs_rv.log.chunk_indexes import PackedChunkIndexes, pack_chunk_indexes
from gcs_rv.log.recorder import INDEXES


def _write(packed: bool, compression: CompressionType) -> bytes:
    buf = io.BytesIO()
    writer = Writer(buf, chunk_size=200, compression=compression, index_types=INDEXES)
    if packed:
        assert pack_chunk_indexes(writer)
    writer.start(library="test")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channels = [writer.register_channel(f"/t{i}", "json", schema) for i in range(3)]
    for i in range(300):
        data = b'{"i": %d, "pad": "%s"}' % (i, b"x" * (i % 17))
        writer.add_message(channels[i % 3], log_time=i * 1000, data=data, publish_time=i)
    writer.finish()  # type: ignore[no-untyped-call]
    return buf.getvalue()


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.NONE])
def test_a_packed_writer_writes_the_same_file_as_the_stock_one(
    compression: CompressionType,
) -> None:
    stock, packed = _write(False, compression), _write(True, compression)
    assert packed == stock
    summary = make_reader(io.BytesIO(packed)).get_summary()
    assert summary is not None and len(summary.chunk_indexes) > 20


def test_a_writer_that_has_written_a_chunk_is_left_alone() -> None:
    buf = io.BytesIO()
    writer = Writer(buf, chunk_size=1, index_types=INDEXES)
    writer.start(library="test")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channel = writer.register_channel("/t", "json", schema)
    writer.add_message(channel, log_time=0, data=b"{}", publish_time=0)
    assert not pack_chunk_indexes(writer)  # one index already in the stock list
    writer.finish()  # type: ignore[no-untyped-call]
    assert make_reader(io.BytesIO(buf.getvalue())).get_summary() is not None


def test_an_index_with_message_index_offsets_is_refused() -> None:
    index = ChunkIndex(0, 0, "", 0, 0, 0, {1: 10}, 0, 0)
    with pytest.raises(ValueError, match="message index offsets"):
        PackedChunkIndexes().append(index)


_u64 = st.integers(min_value=0, max_value=2**64 - 1)


@given(
    rows=st.lists(
        st.tuples(_u64, _u64, _u64, _u64, _u64, _u64, _u64, st.sampled_from(["", "zstd", "lz4"])),
        max_size=30,
    )
)
def test_every_index_comes_back_as_it_went_in(
    rows: list[tuple[int, int, int, int, int, int, int, str]],
) -> None:
    indexes = [
        ChunkIndex(
            message_start_time=a,
            message_end_time=b,
            chunk_start_offset=c,
            chunk_length=d,
            message_index_offsets={},
            message_index_length=e,
            compression=comp,
            compressed_size=f,
            uncompressed_size=g,
        )
        for a, b, c, d, e, f, g, comp in rows
    ]
    packed = PackedChunkIndexes()
    for index in indexes:
        packed.append(index)
    assert len(packed) == len(indexes)
    assert list(packed) == indexes
    assert packed.nbytes == 57 * len(indexes)
