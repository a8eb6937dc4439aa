"""Rewrite a recorded log with some messages changed or left out (for tests of --rerun)."""

from __future__ import annotations

import io
from collections.abc import Callable

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
from mcap.writer import Writer

from gcs_rv.log.reader import LogReader

# (topic, sequence, data) -> new data, or None to leave the message out
Edit = Callable[[str, int, bytes], bytes | None]


def edited(data: bytes, edit: Edit) -> bytes:
    out = io.BytesIO()
    writer = Writer(out)
    topics: dict[int, str] = {}
    schema_ids: dict[int, int] = {0: 0}
    channel_ids: dict[int, int] = {}
    with LogReader(io.BytesIO(data)) as reader:
        for r in reader.records():
            if isinstance(r, Header):
                writer.start(r.profile, r.library)
            elif isinstance(r, Schema) and r.id not in schema_ids:
                schema_ids[r.id] = writer.register_schema(r.name, r.encoding, r.data)
            elif isinstance(r, Channel) and r.id not in channel_ids:
                channel_ids[r.id] = writer.register_channel(
                    r.topic, r.message_encoding, schema_ids[r.schema_id], dict(r.metadata)
                )
                topics[r.id] = r.topic
            elif isinstance(r, Message):
                new = edit(topics[r.channel_id], r.sequence, r.data)
                if new is not None:
                    writer.add_message(
                        channel_ids[r.channel_id], r.log_time, new, r.publish_time, r.sequence
                    )
            elif isinstance(r, Attachment):
                writer.add_attachment(r.create_time, r.log_time, r.name, r.media_type, r.data)
            elif isinstance(r, Metadata):
                writer.add_metadata(r.name, dict(r.metadata))
    writer.finish()  # type: ignore[no-untyped-call]
    return out.getvalue()
