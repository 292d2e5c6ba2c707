#!/usr/bin/env python3
"""Check an MCAP recording as the Foxglove app reads it, without the app.

    target/pyvenv/bin/python examples/python/check_mcap.py out/run.mcap     # make pyvenv first

``dsloc run --record F.mcap`` writes images, poses, transforms and laser profiles with
Foxglove's well-known protobuf schemas and everything else as JSON with a JSON schema. The
Foxglove app is a GUI; this script checks what it needs with other implementations of the MCAP
spec: the official ``mcap`` reader, ``mcap-protobuf-support`` and ``jsonschema`` (the versions
``make pyvenv`` pins). It checks, and fails on any breach of:

* the file: the summary and its CRC, and the index as Foxglove's indexed reader follows it
  (every chunk index leads to a chunk whose CRC holds, every message index entry to a message of
  its channel with its log time, and every message is reachable from them); the statistics'
  counts and times; then a second, linear read with every CRC checked must find the same
  messages. A file without a summary is read linearly, as Foxglove reads an unindexed file.
* every channel: it has a schema; protobuf messages come with a ``protobuf`` schema (a
  FileDescriptorSet that defines the schema's name), JSON messages with a ``jsonschema`` schema
  that is valid JSON Schema and that Foxglove's JSON-schema parser accepts (an object at the
  root, every property of a type it maps, ``oneOf`` only for numeric constants). Any other
  schema encoding fails: this script cannot check it.
* every message: protobuf decodes with mcap-protobuf-support's decoder (from the schema's
  FileDescriptorSet, as Foxglove decodes) and carries no field its schema lacks; JSON is UTF-8,
  parses strictly (no ``NaN``, as JavaScript's JSON.parse) and validates against its channel's
  schema.
* what Foxglove's panels need: ``foxglove.RawImage`` has a size, an encoding Foxglove displays,
  a step that holds a row and ``step × height`` bytes of data; ``foxglove.PoseInFrame`` and
  ``foxglove.FrameTransform`` have frame ids, finite values and unit quaternions; the transforms
  form one tree (no cycle, one parent per frame, one root) that holds the frames of the poses
  and point clouds; ``foxglove.PointCloud`` has a frame, x/y/z fields inside its point stride
  and data of whole points.

Prints a table, a row per topic: topic, schema, message encoding, message count, first and last
log time (seconds of the writer's clock; dsloc's is the device's monotonic clock). Each failure
is a line ``FAIL <topic> at log time <t>: <reason>`` (or without the time, for a channel, the
transforms or the file). Notes, which are not failures, tell what Foxglove opens but shows less
well: a file without an index, image frames outside the transform tree (fine for the Image
panel), log times in groups far apart (topics stamped on different clocks: Foxglove's timeline
spans the gap). Exit status 0 when every check holds, 1 when one fails, 2 when the file cannot
be read as MCAP at all.

This is not the Foxglove app, and the app was not run to write it: the checks follow the
open-source code of Foxglove Studio's MCAP reading (@mcap/core's indexed reader, parseChannel,
parseJsonSchema) and the documented needs of its panels.
"""

import argparse
import io
import json
import math
import struct
import sys
import zlib
from collections import Counter, defaultdict

try:
    import jsonschema
    from google.protobuf.message import DecodeError
    from google.protobuf.unknown_fields import UnknownFieldSet
    from mcap.data_stream import ReadDataStream
    from mcap.exceptions import McapError
    from mcap.opcode import Opcode
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.records import Channel, Chunk, Message, MessageIndex, Schema
    from mcap.stream_reader import MAGIC_SIZE, StreamReader, get_chunk_data_stream
    from mcap_protobuf.decoder import DecoderFactory
except ImportError as e:  # pragma: no cover - depends on the environment
    sys.exit(
        f"check_mcap: a package is missing ({e}): run `make pyvenv` and use "
        "target/pyvenv/bin/python"
    )

# Raw image encodings Foxglove displays, and the bytes of a row per pixel (NV12 and Bayer: the
# luma or mosaic plane). From Foxglove's RawImage reference and the Foxglove SDK's
# RawImageEncoding (foxglove crate 0.30, img2yuv/raw.rs), aliases included.
RAW_IMAGE_BYTES_PER_PIXEL = {
    "mono8": 1, "8UC1": 1, "mono16": 2, "16UC1": 2, "32FC1": 4,
    "rgb8": 3, "bgr8": 3, "8UC3": 3, "rgba8": 4, "bgra8": 4,
    "uyvy": 2, "yuv422": 2, "yuyv": 2, "yuv422_yuy2": 2, "nv12": 1,
    "bayer_bggr8": 1, "bayer_gbrg8": 1, "bayer_grbg8": 1, "bayer_rggb8": 1,
}
# foxglove.PackedElementField.NumericType: value -> bytes (0 is UNKNOWN).
NUMERIC_TYPE_SIZE = {1: 1, 2: 1, 3: 2, 4: 2, 5: 4, 6: 4, 7: 4, 8: 8}
# Failures printed per topic; the rest are counted.
FAILURES_SHOWN_PER_TOPIC = 5
FOOTER_RECORD_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary_start, offset_start, crc
DATA_END_RECORD_SIZE = 1 + 8 + 4
# Log times further apart than this, with nothing between, make a note (check_timeline).
TIMELINE_GAP_NS = 60 * 1_000_000_000


def why(e):
    """An exception as a reason (some of the readers' have no message)."""
    return str(e) or type(e).__name__


def seconds(ns):
    """A log time in ns as exact seconds, ``12.000000345``."""
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


class Report:
    """The failures found, printed as they come (the first few per topic), and the notes."""

    def __init__(self):
        self.count = 0
        self.per_topic = Counter()
        self.notes = []

    def fail(self, topic, reason, log_time=None):
        self.count += 1
        self.per_topic[topic] += 1
        if self.per_topic[topic] <= FAILURES_SHOWN_PER_TOPIC:
            at = "" if log_time is None else f" at log time {seconds(log_time)}"
            print(f"FAIL {topic}{at}: {reason}", flush=True)

    def summarize_hidden(self):
        for topic, n in sorted(self.per_topic.items()):
            if n > FAILURES_SHOWN_PER_TOPIC:
                print(f"FAIL {topic}: ... and {n - FAILURES_SHOWN_PER_TOPIC} more failures")


def message_key(m):
    """What identifies a message when two reads of the file are compared."""
    return (m.channel_id, m.sequence, m.log_time, m.publish_time, len(m.data), zlib.crc32(m.data))


# --- The file: summary, index, and a linear read --------------------------------------------


def read_record(f, offset):
    """The opcode and content of the record at ``offset``."""
    f.seek(offset)
    head = f.read(9)
    if len(head) != 9:
        raise McapError(f"no record at offset {offset}: the file ends there")
    opcode, length = struct.unpack("<BQ", head)
    content = f.read(length)
    if len(content) != length:
        raise McapError(f"the record at offset {offset} runs past the end of the file")
    return opcode, content


def check_summary_crc(f, report):
    """The footer's summary CRC and the DataEnd record before the summary, as Foxglove checks."""
    f.seek(0, io.SEEK_END)
    size = f.tell()
    footer_at = size - MAGIC_SIZE - FOOTER_RECORD_SIZE
    opcode, content = read_record(f, footer_at)
    if opcode != Opcode.FOOTER:
        report.fail("file", "no footer at the end (the writer did not finish the file)")
        return
    summary_start, _, summary_crc = struct.unpack("<QQI", content)
    if summary_start == 0:
        return
    opcode, _ = read_record(f, summary_start - DATA_END_RECORD_SIZE)
    if opcode != Opcode.DATA_END:
        report.fail("file", f"no DataEnd record right before the summary (offset {summary_start})")
    if summary_crc != 0:
        f.seek(summary_start)
        covered = f.read(footer_at + 1 + 8 + 8 + 8 - summary_start)
        if zlib.crc32(covered) != summary_crc:
            report.fail("file", "the summary's CRC does not match: Foxglove refuses the index")


def check_index(f, summary, report):
    """Follow the chunk and message indexes as Foxglove's indexed reader (@mcap/core
    McapIndexedReader) does; return the messages reached, as a Counter of message keys, and
    whether every chunk could be read."""
    reached, ok = Counter(), True
    for ci in summary.chunk_indexes:
        where = f"chunk at offset {ci.chunk_start_offset}"
        try:
            opcode, content = read_record(f, ci.chunk_start_offset)
            if opcode != Opcode.CHUNK:
                report.fail("file", f"{where}: the index leads to a record of opcode {opcode}")
                ok = False
                continue
            if 9 + len(content) != ci.chunk_length:
                size = 9 + len(content)
                report.fail("file", f"{where}: {size} bytes, the index says {ci.chunk_length}")
            chunk = Chunk.read(ReadDataStream(io.BytesIO(content)))
            stream, length = get_chunk_data_stream(chunk, validate_crc=True)
            data = stream.read(length)
        except (McapError, ValueError, struct.error) as e:
            report.fail("file", f"{where}: {why(e)}")
            ok = False
            continue
        messages = {}  # offset in the chunk -> Message
        offset = 0
        while offset + 9 <= len(data):
            opcode, rec_len = struct.unpack_from("<BQ", data, offset)
            if opcode == Opcode.MESSAGE:
                channel_id, sequence, log_time, publish_time = struct.unpack_from(
                    "<HIQQ", data, offset + 9
                )
                body = data[offset + 9 + 22 : offset + 9 + rec_len]
                messages[offset] = Message(
                    channel_id=channel_id, log_time=log_time, data=body,
                    publish_time=publish_time, sequence=sequence,
                )
            offset += 9 + rec_len
        if offset != len(data):
            report.fail("file", f"{where}: its last record runs {offset - len(data)} bytes over")
        indexed = set()
        for channel_id, mi_offset in sorted(ci.message_index_offsets.items()):
            try:
                opcode, content = read_record(f, mi_offset)
                if opcode != Opcode.MESSAGE_INDEX:
                    raise McapError(f"a record of opcode {opcode}, not a message index")
                index = MessageIndex.read(ReadDataStream(io.BytesIO(content)))
            except (McapError, struct.error) as e:
                report.fail("file", f"{where}: message index of channel {channel_id}: {e}")
                continue
            for log_time, msg_offset in index.records:
                m = messages.get(msg_offset)
                if m is None or m.channel_id != channel_id or m.log_time != log_time:
                    report.fail(
                        "file",
                        f"{where}: message index entry (channel {channel_id}, log time "
                        f"{seconds(log_time)}, offset {msg_offset}) does not point at that message",
                    )
                    continue
                indexed.add(msg_offset)
        for msg_offset, m in messages.items():
            if not ci.message_start_time <= m.log_time <= ci.message_end_time:
                report.fail(
                    "file",
                    f"{where}: a message at {seconds(m.log_time)} is outside the chunk index's "
                    f"times {seconds(ci.message_start_time)}-{seconds(ci.message_end_time)}",
                )
            if msg_offset in indexed:
                reached[message_key(m)] += 1
        missing = len(messages) - len(indexed)
        if missing:
            report.fail(
                "file", f"{where}: {missing} messages are in no message index: Foxglove skips them"
            )
    return reached, ok


def read_linearly(path, report):
    """Every schema, channel and message in file order, every CRC checked (chunks and the data
    section), with the mcap package's StreamReader; and whether it read to the end."""
    schemas, channels, messages = {}, {}, Counter()
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages[message_key(record)] += 1
        except Exception as e:  # noqa: BLE001 - any failure of the reader is the finding
            n = sum(messages.values())
            report.fail("file", f"a linear read stops after {n} messages: {why(e)}")
            return schemas, channels, messages, False
    return schemas, channels, messages, True


def compare_reads(indexed, linear, channels, report):
    """The indexed read must find exactly the messages the linear read found."""
    if indexed == linear:
        return
    for key in sorted((linear - indexed).keys()):
        topic = channels[key[0]].topic if key[0] in channels else f"channel {key[0]}"
        report.fail(topic, "in the file, but the index does not lead to it", key[2])
    for key in sorted((indexed - linear).keys()):
        topic = channels[key[0]].topic if key[0] in channels else f"channel {key[0]}"
        report.fail(topic, "reached through the index, but not in a linear read", key[2])


def check_statistics(summary, counts, times, report):
    stats = summary.statistics
    if stats is None:
        report.notes.append("the summary has no statistics record (Foxglove shows no counts)")
        return
    total = sum(counts.values())
    if stats.message_count != total:
        report.fail("file", f"statistics count {stats.message_count} messages, not {total}")
    for channel_id in set(counts) | set(stats.channel_message_counts):
        said, found = stats.channel_message_counts.get(channel_id, 0), counts.get(channel_id, 0)
        if said != found:
            topic = summary.channels.get(channel_id)
            name = topic.topic if topic else f"channel {channel_id}"
            report.fail(name, f"statistics count {said} messages, the file has {found}")
    if times:
        first, last = min(t[0] for t in times.values()), max(t[1] for t in times.values())
        if (stats.message_start_time, stats.message_end_time) != (first, last):
            report.fail(
                "file",
                f"statistics give the times {seconds(stats.message_start_time)}-"
                f"{seconds(stats.message_end_time)}, the messages {seconds(first)}-{seconds(last)}",
            )
    if stats.channel_count != len(summary.channels) or stats.schema_count != len(summary.schemas):
        report.fail("file", "statistics' channel or schema count differs from the summary's")
    if stats.chunk_count != len(summary.chunk_indexes):
        report.fail("file", f"{stats.chunk_count} chunks, {len(summary.chunk_indexes)} indexed")


# --- Channels: schemas as Foxglove parses them ----------------------------------------------


class ChannelError(Exception):
    """The channel cannot be read as Foxglove would."""


def reject_constant(name):
    raise ValueError(f"{name} is not JSON (JSON.parse refuses it)")


def parse_json(data):
    return json.loads(data.decode("utf-8"), parse_constant=reject_constant)


def foxglove_json_schema(schema, type_name, path=()):
    """Raise ChannelError where Foxglove's parseJsonSchema (@foxglove/mcap-support) throws: it
    maps each property of an object schema to a field type and knows no other shapes."""
    where = ".".join((type_name,) + path)
    if not isinstance(schema, dict) or schema.get("type") != "object":
        got = schema.get("type") if isinstance(schema, dict) else schema
        raise ChannelError(f'Foxglove needs "type": "object" for {where}, got {json.dumps(got)}')
    properties = schema.get("properties")
    if not isinstance(properties, dict):
        raise ChannelError(f'Foxglove needs "properties" (an object) in {where}')
    for name, prop in properties.items():
        field = ".".join(path + (name,))
        if not isinstance(prop, dict):
            raise ChannelError(f"Foxglove cannot read the schema of {field}")
        if isinstance(prop.get("oneOf"), list):
            if not all(isinstance(a, dict) and isinstance(a.get("const"), (int, float))
                       for a in prop["oneOf"]):
                raise ChannelError(
                    f"Foxglove takes oneOf only with numeric constants (enums); {field} has others"
                )
            continue
        kind = prop.get("type")
        if kind in ("boolean", "number", "integer"):
            continue
        if kind == "string":
            if prop.get("contentEncoding") not in (None, "base64"):
                raise ChannelError(f"Foxglove knows no contentEncoding {prop['contentEncoding']!r}"
                                   f" ({field})")
        elif kind == "object":
            foxglove_json_schema(prop, type_name, path + (name,))
        elif kind == "array":
            items = prop.get("items")
            item_kind = items.get("type") if isinstance(items, dict) else None
            if item_kind == "object":
                foxglove_json_schema(items, type_name, path + (name,))
            elif item_kind == "string" and items.get("contentEncoding") is not None:
                raise ChannelError(f"Foxglove takes no contentEncoding in array items ({field})")
            elif item_kind not in ("boolean", "string", "number", "integer"):
                raise ChannelError(f"Foxglove cannot map array items of type "
                                   f"{json.dumps(item_kind)} ({field})")
        else:
            raise ChannelError(f"Foxglove cannot map the type {json.dumps(kind)} of {field}")


def json_decoder(schema):
    """A function that parses and validates a JSON message of this channel."""
    if schema.encoding != "jsonschema":
        raise ChannelError(
            f"json messages with a schema of encoding {schema.encoding!r} "
            "(Foxglove takes jsonschema or none)"
        )
    if not schema.data:
        raise ChannelError(f"the schema {schema.name!r} is empty: the channel has no schema")
    try:
        document = parse_json(schema.data)
    except ValueError as e:
        raise ChannelError(f"the JSON schema {schema.name!r} is not JSON: {e}") from None
    cls = jsonschema.validators.validator_for(document, default=jsonschema.Draft202012Validator)
    try:
        cls.check_schema(document)
    except jsonschema.SchemaError as e:
        raise ChannelError(f"{schema.name!r} is not a valid JSON Schema: {e.message}") from None
    foxglove_json_schema(document, schema.name)
    validator = cls(document)

    def decode(data):
        value = parse_json(data)
        error = jsonschema.exceptions.best_match(validator.iter_errors(value))
        if error is not None:
            at = "/".join(str(p) for p in error.absolute_path) or "the message"
            raise ValueError(f"does not validate against {schema.name} at {at}: {error.message}")
        return value

    return decode


def protobuf_decoder(factory, channel, schema):
    """mcap-protobuf-support's decoder for this channel, checked for unknown fields."""
    if schema.encoding != "protobuf":
        raise ChannelError(
            f"protobuf messages with a schema of encoding {schema.encoding!r} "
            "(Foxglove takes only protobuf)"
        )
    try:
        decoder = factory.decoder_for(channel.message_encoding, schema)
    except Exception as e:  # noqa: BLE001 - a bad FileDescriptorSet raises many kinds
        raise ChannelError(f"the schema {schema.name!r} does not load: {e}") from None
    if decoder is None:
        raise ChannelError(f"mcap-protobuf-support has no decoder for {schema.name!r}")

    def decode(data):
        try:
            message = decoder(data)
        except DecodeError as e:
            raise ValueError(f"does not decode as {schema.name}: {e}") from None
        unknown = unknown_fields(message)
        if unknown:
            raise ValueError(
                f"decodes as {schema.name} only with fields its schema lacks: {', '.join(unknown)}"
            )
        return message

    return decode


def unknown_fields(message, path=""):
    """The places where a decoded protobuf message holds fields its schema does not define."""
    found = [f"{path or '(top)'} field {u.field_number}" for u in UnknownFieldSet(message)]
    for descriptor, value in message.ListFields():
        kind = descriptor.message_type
        if kind is None or kind.GetOptions().map_entry:
            continue
        name = f"{path}.{descriptor.name}" if path else descriptor.name
        if descriptor.is_repeated:
            for i, v in enumerate(value):
                found += unknown_fields(v, f"{name}[{i}]")
        else:
            found += unknown_fields(value, name)
    return found


def decoder_for(factory, channel, schema):
    if schema is None:
        encoding = channel.message_encoding
        raise ChannelError(f"the channel has no schema (message encoding {encoding!r})")
    if channel.message_encoding == "protobuf":
        return protobuf_decoder(factory, channel, schema)
    if channel.message_encoding == "json":
        return json_decoder(schema)
    raise ChannelError(
        f"message encoding {channel.message_encoding!r} with schema encoding {schema.encoding!r}: "
        "this check knows protobuf and json only"
    )


# --- Messages: what Foxglove's panels need --------------------------------------------------


def finite(*values):
    return all(math.isfinite(v) for v in values)


def check_pose(pose, what):
    """Problems of a foxglove.Pose (position and a unit orientation)."""
    if not (pose.HasField("position") and pose.HasField("orientation")):
        return [f"{what} has no position or no orientation"]
    p, q = pose.position, pose.orientation
    return check_vector(p, f"{what}.position") + check_quaternion(q, f"{what}.orientation")


def check_vector(v, what):
    return [] if finite(v.x, v.y, v.z) else [f"{what} is not finite ({v.x}, {v.y}, {v.z})"]


def check_quaternion(q, what):
    if not finite(q.x, q.y, q.z, q.w):
        return [f"{what} is not finite"]
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    return [] if abs(norm - 1.0) < 1e-6 else [f"{what} is not a unit quaternion (norm {norm:.6g})"]


def check_raw_image(m, frames):
    problems = []
    if m.width == 0 or m.height == 0:
        problems.append(f"the image is {m.width} x {m.height}")
    bpp = RAW_IMAGE_BYTES_PER_PIXEL.get(m.encoding)
    if bpp is None:
        return problems + [f"encoding {m.encoding!r} is not one Foxglove displays "
                           f"({', '.join(RAW_IMAGE_BYTES_PER_PIXEL)})"]
    if m.step < m.width * bpp:
        problems.append(f"step {m.step} is shorter than a row ({m.width} x {bpp} bytes)")
    expected = m.step * m.height + (m.step * (m.height // 2) if m.encoding == "nv12" else 0)
    if len(m.data) != expected:
        problems.append(f"data has {len(m.data)} bytes; step x height is {expected}")
    even_w = m.encoding.startswith("bayer_") or m.encoding in ("uyvy", "yuv422", "yuyv",
                                                               "yuv422_yuy2", "nv12")
    even_h = m.encoding.startswith("bayer_") or m.encoding == "nv12"
    if (even_w and m.width % 2) or (even_h and m.height % 2):
        problems.append(f"{m.encoding} needs even dimensions, the image is {m.width} x {m.height}")
    frames["image"].add(m.frame_id)
    return problems


def check_pose_in_frame(m, frames):
    problems = [] if m.frame_id else ["frame_id is empty"]
    problems += check_pose(m.pose, "pose") if m.HasField("pose") else ["no pose"]
    frames["placed"].add(m.frame_id)
    return problems


def check_frame_transform(m, tree):
    problems = []
    if not m.parent_frame_id or not m.child_frame_id:
        problems.append(f"frame ids {m.parent_frame_id!r} -> {m.child_frame_id!r}: one is empty")
    elif m.parent_frame_id == m.child_frame_id:
        problems.append(f"frame {m.child_frame_id!r} is its own parent")
    else:
        tree[m.child_frame_id].add(m.parent_frame_id)
    if not (m.HasField("translation") and m.HasField("rotation")):
        problems.append("no translation or no rotation")
    else:
        problems += check_vector(m.translation, "translation")
        problems += check_quaternion(m.rotation, "rotation")
    return problems


def check_point_cloud(m, frames):
    problems = [] if m.frame_id else ["frame_id is empty"]
    if m.HasField("pose"):
        problems += check_pose(m.pose, "pose")
    if m.point_stride == 0:
        return problems + ["point_stride is 0"]
    names = [f.name for f in m.fields]
    if len(set(names)) != len(names):
        problems.append(f"field names repeat: {names}")
    if sum(n in names for n in ("x", "y", "z")) < 2:
        problems.append(f"fields {names}: Foxglove needs two of x, y and z for positions")
    for f in m.fields:
        size = NUMERIC_TYPE_SIZE.get(f.type)
        if size is None:
            problems.append(f"field {f.name!r} has numeric type {f.type} (unknown)")
        elif f.offset + size > m.point_stride:
            problems.append(f"field {f.name!r} ends at byte {f.offset + size}, "
                            f"past the point stride {m.point_stride}")
    if len(m.data) % m.point_stride:
        problems.append(f"data has {len(m.data)} bytes, not whole points of {m.point_stride}")
    frames["placed"].add(m.frame_id)
    return problems


def check_panels(schema_name, message, frames, tree):
    """What the panels need from a decoded protobuf message of a well-known schema."""
    if schema_name == "foxglove.RawImage":
        return check_raw_image(message, frames)
    if schema_name == "foxglove.PoseInFrame":
        return check_pose_in_frame(message, frames)
    if schema_name == "foxglove.FrameTransform":
        return check_frame_transform(message, tree)
    if schema_name == "foxglove.FrameTransforms":
        return [p for t in message.transforms for p in check_frame_transform(t, tree)]
    if schema_name == "foxglove.PointCloud":
        return check_point_cloud(message, frames)
    return []


def check_transform_tree(tree, frames, report):
    """The transforms form one tree whose frames include every pose's and point cloud's."""
    placed = {f for f in frames["placed"] if f}
    if not tree:
        if len(placed) > 1:
            report.fail("transforms", f"no transform joins the frames {sorted(placed)}")
        return None
    for child, parents in sorted(tree.items()):
        if len(parents) > 1:
            report.fail("transforms", f"frame {child!r} has several parents {sorted(parents)}")
    roots, cycles = set(), set()
    for frame in sorted(set(tree) | {p for ps in tree.values() for p in ps}):
        seen = [frame]
        while seen[-1] in tree:
            parent = next(iter(tree[seen[-1]]))
            if parent in seen:
                cycle = seen[seen.index(parent) :]
                if frozenset(cycle) not in cycles:
                    cycles.add(frozenset(cycle))
                    report.fail("transforms", f"a cycle: {' -> '.join(cycle + [parent])}")
                break
            seen.append(parent)
        else:
            roots.add(seen[-1])
    if len(roots) > 1:
        report.fail("transforms", f"the frames form {len(roots)} trees (roots {sorted(roots)}), "
                                  "the 3D panel shows one")
    known = set(tree) | roots
    for frame in sorted(placed - known):
        report.fail("transforms", f"frame {frame!r} of a pose or point cloud is not in the tree")
    loose = sorted(f for f in frames["image"] - known if f)
    if loose:
        report.notes.append(
            f"image frames outside the transform tree (the Image panel needs none): {loose}"
        )
    return ", ".join(sorted(roots))


def check_timeline(channels, times, report):
    """A note when the log times fall in groups far apart (topics stamped on different clocks?):
    Foxglove's timeline spans them all, mostly empty."""
    spans = sorted((first, last, channels[cid].topic) for cid, (first, last) in times.items())
    groups = []  # [first, last, topics]
    for first, last, topic in spans:
        if groups and first - groups[-1][1] <= TIMELINE_GAP_NS:
            groups[-1][1] = max(groups[-1][1], last)
            groups[-1][2].append(topic)
        else:
            groups.append([first, last, [topic]])
    if len(groups) > 1:
        parts = "; ".join(
            f"{', '.join(sorted(topics))} at {seconds(a)}-{seconds(b)} s" for a, b, topics in groups
        )
        span = (groups[-1][1] - groups[0][0]) / 1e9
        report.notes.append(
            f"the log times fall in {len(groups)} groups more than {TIMELINE_GAP_NS // 10**9} s "
            f"apart ({parts}): stamped on different clocks? Foxglove's timeline spans {span:.0f} s"
        )


# --- The whole check ------------------------------------------------------------------------


def check(path):
    report = Report()
    factory = DecoderFactory()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[factory])
        header = reader.get_header()
        print(f"{path}: profile {header.profile!r}, written by {header.library!r}")
        try:
            summary = reader.get_summary()
        except (McapError, struct.error, ValueError) as e:
            report.fail("file", f"no footer or summary ({why(e)}): the writer did not finish it")
            summary = None
        if summary is not None:
            check_summary_crc(f, report)
        schemas, channels, linear, linear_ok = read_linearly(path, report)
        if summary is not None:
            schemas.update(summary.schemas)
            channels.update(summary.channels)
        if summary is None or not summary.chunk_indexes:
            report.notes.append("the file has no index: Foxglove reads it linearly, slowly")
        else:
            reached, index_ok = check_index(f, summary, report)
            if linear_ok and index_ok:
                compare_reads(reached, linear, channels, report)

        decoders = {}  # channel id -> decode function, or None when the channel failed
        for channel_id, channel in sorted(channels.items()):
            schema = schemas.get(channel.schema_id) if channel.schema_id else None
            try:
                decoders[channel_id] = decoder_for(factory, channel, schema)
            except ChannelError as e:
                report.fail(channel.topic, str(e))
                decoders[channel_id] = None

        frames, tree = defaultdict(set), defaultdict(set)  # kind -> frames; child -> parents
        if summary is not None:
            # In log time order through the index, as Foxglove plays an indexed file.
            counts, times, read_ok = check_messages(
                reader.iter_messages(log_time_order=True), decoders, frames, tree, report
            )
            if read_ok:
                check_statistics(summary, counts, times, report)
        else:
            # In file order as far as the file goes, as Foxglove reads a file without a footer.
            with open(path, "rb") as g:
                linear_reader = NonSeekingReader(g, validate_crcs=True)
                counts, times, _ = check_messages(
                    linear_reader.iter_messages(log_time_order=False), decoders, frames, tree,
                    report,
                )
        root = check_transform_tree(tree, frames, report)
        check_timeline(channels, times, report)

    report.summarize_hidden()
    print_table(channels, schemas, counts, times)
    for note in report.notes:
        print(f"note: {note}")
    total = sum(counts.values())
    if report.count:
        print(f"check_mcap: FAILED: {report.count} failures in {total} messages on "
              f"{len(channels)} channels")
        return 1
    tf = f"; transforms rooted at {root}" if root else ""
    print(f"check_mcap: OK: {total} messages on {len(channels)} channels decode and validate{tf}")
    return 0


def check_messages(messages, decoders, frames, tree, report):
    """Decode and check every message of an iteration; the counts and first and last log times
    per channel, and whether the iteration went to its end."""
    counts, times = Counter(), {}
    try:
        for schema, channel, message in messages:
            counts[channel.id] += 1
            first, last = times.get(channel.id, (message.log_time, message.log_time))
            times[channel.id] = (min(first, message.log_time), max(last, message.log_time))
            decode = decoders.get(channel.id)
            if decode is None:
                continue
            try:
                value = decode(message.data)
            except (ValueError, UnicodeDecodeError) as e:
                report.fail(channel.topic, str(e), message.log_time)
                continue
            if channel.message_encoding == "protobuf":
                for problem in check_panels(schema.name, value, frames, tree):
                    report.fail(channel.topic, f"{schema.name}: {problem}", message.log_time)
    except Exception as e:  # noqa: BLE001 - any failure of the reader is the finding
        n = sum(counts.values())
        report.fail("file", f"reading the messages stops after {n}: {why(e)}")
        return counts, times, False
    return counts, times, True


def print_table(channels, schemas, counts, times):
    rows = [("topic", "schema", "encoding", "messages", "first log time", "last log time")]
    for channel_id, channel in sorted(channels.items(), key=lambda kv: (kv[1].topic, kv[0])):
        schema = schemas.get(channel.schema_id) if channel.schema_id else None
        first, last = times.get(channel_id, (None, None))
        rows.append((
            channel.topic,
            schema.name if schema else "-",
            channel.message_encoding or "-",
            str(counts.get(channel_id, 0)),
            seconds(first) if first is not None else "-",
            seconds(last) if last is not None else "-",
        ))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for row in rows:
        cells = [c.rjust(w) if i >= 3 else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths))]
        print("  ".join(cells).rstrip())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file", help="the MCAP file, e.g. out/run.mcap")
    args = parser.parse_args()
    try:
        return check(args.file)
    except (OSError, McapError, struct.error) as e:
        print(f"check_mcap: {args.file}: cannot read it as MCAP: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
