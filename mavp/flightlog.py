"""Flight logs as MCAP: our own records as JSON channels with named JSON schemas, poses and the 3D scene
in Foxglove's well-known schemas (foxglove-sdk), so a log opens in Foxglove as it is.

Each process owns one :class:`FlightLog` (its own foxglove ``Context``, so several can coexist in one
interpreter). Chunks are small (``chunk_size``), so a killed process leaves a file readable up to its
last complete chunk; :func:`read_records` reads such a truncated file without its summary section.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import foxglove
from foxglove.mcap import MCAPWriteOptions


class LogFormatError(ValueError):
    """The file is not an MCAP log, or not one written by this stack."""


LOG_PROFILE = "mavp"


def jsonable(value: Any) -> Any:
    """NaN/inf become None (JSON has neither); numpy scalars/arrays become lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    tolist = getattr(value, "tolist", None)
    if callable(tolist):
        return jsonable(tolist())
    return value


class FlightLog:
    """One MCAP file. ``record(topic, dict)`` writes a JSON record on a channel named after ``topic``."""

    def __init__(self, path: str | Path, process: str, chunk_size: int = 32 * 1024) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.process = process
        self.context = foxglove.Context()
        opts = MCAPWriteOptions(chunk_size=chunk_size, profile=LOG_PROFILE)
        self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self.context,
                                          writer_options=opts)
        self._channels: dict[str, foxglove.Channel] = {}
        self._typed: dict[str, Any] = {}
        self.closed = False
        self.record("/meta/process", {"process": process, "log_version": 1})

    def channel(self, topic: str, schema_name: str | None = None) -> foxglove.Channel:
        ch = self._channels.get(topic)
        if ch is None:
            name = schema_name or "mavp." + topic.strip("/").replace("/", ".")
            schema = foxglove.Schema(name=name, encoding="jsonschema",
                                     data=json.dumps({"type": "object", "title": name}).encode())
            ch = foxglove.Channel(topic, message_encoding="json", schema=schema, context=self.context)
            self._channels[topic] = ch
        return ch

    def record(self, topic: str, data: Mapping[str, Any], log_time_ns: int | None = None) -> None:
        if self.closed:
            return
        payload = json.dumps(jsonable(data), separators=(",", ":")).encode()
        if log_time_ns is None:
            self.channel(topic).log(payload)
        else:
            self.channel(topic).log(payload, log_time=int(log_time_ns))

    def typed_channel(self, topic: str, channel_cls: Any) -> Any:
        """A Foxglove well-known channel (e.g. ``foxglove.channels.SceneUpdateChannel``)."""
        ch = self._typed.get(topic)
        if ch is None:
            ch = channel_cls(topic, context=self.context)
            self._typed[topic] = ch
        return ch

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> FlightLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class LogRecord:
    topic: str
    log_time_ns: int
    schema: str
    data: dict[str, Any] | None   # None for non-JSON (e.g. protobuf) messages
    raw: bytes


def read_records(path: str | Path, topics: set[str] | None = None) -> Iterator[LogRecord]:
    """Every message of a log in file order, JSON decoded; works on a truncated file (killed writer)."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    with path.open("rb") as f:
        magic = f.read(8)
        if magic[:5] != b"\x89MCAP":
            raise LogFormatError(f"{path} is not an MCAP file")
        f.seek(0)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        reader = StreamReader(f, skip_magic=False)
        try:
            for rec in reader.records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None or (topics is not None and ch.topic not in topics):
                        continue
                    sch = schemas.get(ch.schema_id)
                    data = None
                    if ch.message_encoding == "json":
                        try:
                            data = json.loads(rec.data)
                        except ValueError:
                            data = None
                    yield LogRecord(ch.topic, rec.log_time, sch.name if sch else "", data, rec.data)
        except (McapError, EOFError, ValueError, OSError):
            return  # truncated at the last complete record: everything before it was yielded


def is_mavp_log(path: str | Path) -> bool:
    """True when the file is an MCAP whose first records say it was written by this stack."""
    try:
        for rec in read_records(path, topics={"/meta/process"}):
            return rec.data is not None and "process" in rec.data
    except LogFormatError:
        return False
    return False
