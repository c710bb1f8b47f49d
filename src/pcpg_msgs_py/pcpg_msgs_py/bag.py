"""Bag I/O: rosbag2 folders (``metadata.yaml`` + one ``.mcap``) written with rosbags.

Writing takes rclpy message objects, serializes them with rclpy and stores the CDR bytes
under the connection's ROS type name. Crash safety, on purpose:

* chunks are small (``chunk_size``, default 64 KiB, instead of rosbags' 1 MiB) and each
  closed chunk is flushed to the OS at once, so a recorder that is killed loses at most
  the chunk it was filling (a few ticks), not the run; :meth:`BagWriter.flush` closes the
  chunk now. Chunk CRCs are 0 ("not computed", as rosbags writes them); readers then do
  not validate them. Compression, if any, is zstd per chunk, so a partial file stays
  readable chunk by chunk (never whole-file, which only happens at close).
* the first chunk (schemas, channels, the parameters) is flushed by
  :meth:`BagWriter.write_parameters`, so even an early kill leaves a readable bag.
* on an exception inside ``with BagWriter(...)`` the pending chunk is flushed and the bag
  is aborted the rosbags way (no summary, no ``metadata.yaml``), then *marked* with a
  ``pcpg_aborted.txt`` holding the reason and a :class:`BagWarning` is issued; with
  ``keep_partial=False`` the folder is removed instead. KeyboardInterrupt (Ctrl-C, the
  usual way to stop a recorder) closes the bag normally.

Reading returns decoded rclpy messages in stamp order (file order for equal stamps). A bag
without ``metadata.yaml`` (killed or aborted recorder) or whose file rosbags cannot read
(truncated) is read with the ``mcap`` stream reader up to its last complete chunk, with a
:class:`BagWarning` saying so.
"""

from __future__ import annotations

import enum
import importlib
import shutil
import warnings
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from types import MappingProxyType, TracebackType
from typing import Any, NamedTuple

import yaml
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import Connection
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore
from std_msgs.msg import String

from .errors import MsgsError
from .topics import PARAMETERS, QOS, bag_qos

__all__ = [
    "ABORTED_MARKER",
    "CHUNK_SIZE_RANGE",
    "DEFAULT_CHUNK_SIZE",
    "BagMessage",
    "BagWarning",
    "BagWriter",
    "Compression",
    "read_bag",
    "read_parameters",
    "read_topics",
    "type_name",
]

DEFAULT_CHUNK_SIZE = 64 * 1024
"""Uncompressed chunk size [bytes] at which a chunk is closed and flushed."""
CHUNK_SIZE_RANGE = (1024, 2**20)
"""Allowed chunk sizes [bytes]; rosbags itself closes a chunk at 1 MiB."""
ABORTED_MARKER = "pcpg_aborted.txt"
"""File that marks (and explains) an aborted bag folder."""
PARAMETERS_TOPIC = "/" + PARAMETERS
"""The bag topic of the run's parameters."""


class BagWarning(UserWarning):
    """A bag was aborted, or was read only in part."""


class Compression(str, enum.Enum):
    """Chunk compression."""

    NONE = "none"
    ZSTD = "zstd"


class BagMessage(NamedTuple):
    """One decoded message of a bag."""

    topic: str
    msgtype: str
    stamp_ns: int
    msg: Any


class _McapStorage(McapWriter):
    """rosbags' MCAP writer with a chosen chunk size and a flush per closed chunk."""

    chunk_limit = DEFAULT_CHUNK_SIZE

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        super().write(connection, timestamp, data)
        if self.chunk.bio.tell() >= self.chunk_limit:
            self.close_chunk()

    def close_chunk(self) -> None:
        super().close_chunk()
        self.bio.flush()

    def flush_pending(self) -> None:
        if self.chunk.msgs:  # a chunk without messages would carry no time range
            self.close_chunk()


class _Writer(Writer):
    STORAGE_PLUGINS: Mapping[StoragePlugin, Any] = MappingProxyType(
        {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _McapStorage}
    )


def _absolute(topic: str) -> str:
    return topic if topic.startswith("/") else f"/{topic}"


def type_name(msg: object) -> str:
    """Return the ROS type name (``pkg/msg/Type``) of an rclpy message object."""
    package, _, kind = type(msg).__module__.partition(".")
    kind = kind.split(".")[0]
    if kind not in {"msg", "srv", "action"}:
        text = f"{msg!r:.80} is not an rclpy message object (its module is {type(msg).__module__})."
        raise MsgsError(text)
    return f"{package}/{kind}/{type(msg).__name__}"


class BagWriter:
    """Write a rosbag2 MCAP bag from rclpy messages; use it as a context manager."""

    def __init__(
        self,
        path: Path | str,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: Compression | str = Compression.NONE,
        keep_partial: bool = True,
        typestore: Typestore | None = None,
    ) -> None:
        low, high = CHUNK_SIZE_RANGE
        if not low <= chunk_size <= high:
            text = f"chunk_size must be in [{low}, {high}] bytes, got {chunk_size}."
            raise MsgsError(text)
        self.path = Path(path)
        self._chunk_size = chunk_size
        self._compression = Compression(compression)
        self._keep_partial = keep_partial
        self._typestore = get_typestore(Stores.ROS2_JAZZY) if typestore is None else typestore
        self._writer: _Writer | None = None
        self._connections: dict[str, Connection] = {}
        self._parameters_written = False

    def open(self) -> None:
        """Create the bag folder and its ``.mcap`` file."""
        try:
            writer = _Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
            if self._compression is Compression.ZSTD:
                writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
            writer.open()
        except Exception as exc:
            text = f"Cannot create the bag {self.path}: {exc}"
            raise MsgsError(text) from exc
        if isinstance(writer.storage, _McapStorage):
            writer.storage.chunk_limit = self._chunk_size
        self._writer = writer

    def _open_writer(self) -> _Writer:
        if self._writer is None:
            text = f"The bag {self.path} is not open; use 'with BagWriter(...)' or open()."
            raise MsgsError(text)
        return self._writer

    def add_connection(self, topic: str, msgtype: str) -> None:
        """Declare ``topic`` with ROS type ``msgtype`` (e.g. ``nav_msgs/msg/Odometry``).

        Names are stored absolute (``ego/odom`` becomes ``/ego/odom``), as rosbag2 does.
        Contract topics record their QoS profile in the metadata.
        """
        writer = self._open_writer()
        topic = _absolute(topic)
        if topic in self._connections:
            text = f"Topic {topic!r} was already added to the bag {self.path}."
            raise MsgsError(text)
        known = topic if topic in QOS else topic.lstrip("/")
        qos = [bag_qos(known)] if known in QOS else []
        try:
            connection = writer.add_connection(
                topic, msgtype, typestore=self._typestore, offered_qos_profiles=qos
            )
        except Exception as exc:
            text = f"Cannot add topic {topic!r} of type {msgtype!r} to the bag: {exc}"
            raise MsgsError(text) from exc
        self._connections[topic] = connection

    def write(self, topic: str, msg: object, stamp_ns: int) -> None:
        """Write an rclpy message at ``stamp_ns``; adds the topic on first use."""
        writer = self._open_writer()
        msgtype = type_name(msg)
        topic = _absolute(topic)
        if topic not in self._connections:
            self.add_connection(topic, msgtype)
        connection = self._connections[topic]
        if connection.msgtype != msgtype:
            text = f"Topic {topic!r} carries {connection.msgtype}, not {msgtype}."
            raise MsgsError(text)
        if not isinstance(stamp_ns, int) or stamp_ns < 0:
            text = f"stamp_ns must be a non-negative integer of nanoseconds, got {stamp_ns!r}."
            raise MsgsError(text)
        writer.write(connection, stamp_ns, serialize_message(msg))

    def write_parameters(self, parameters: Mapping[str, Any], *, stamp_ns: int = 0) -> None:
        """Store the run's parameters as YAML on ``/pcpg/parameters`` (once) and flush.

        They also go into ``metadata.yaml`` custom_data (``pcpg.parameters``) at close.
        """
        writer = self._open_writer()
        if self._parameters_written:
            text = f"The parameters of the bag {self.path} were already written."
            raise MsgsError(text)
        try:
            text_yaml = yaml.safe_dump(dict(parameters), sort_keys=True)
        except yaml.YAMLError as exc:
            text = f"Parameters must be plain YAML values (numbers, strings, lists, dicts): {exc}"
            raise MsgsError(text) from exc
        self.write(PARAMETERS_TOPIC, String(data=text_yaml), stamp_ns)
        writer.set_custom_data("pcpg.parameters", text_yaml)
        self._parameters_written = True
        self.flush()

    def flush(self) -> None:
        """Close the chunk being filled and hand it to the OS now."""
        storage = self._open_writer().storage
        if isinstance(storage, _McapStorage):
            storage.flush_pending()

    def close(self) -> None:
        """Finish the bag: summary, footer and ``metadata.yaml``."""
        writer, self._writer = self._open_writer(), None
        try:
            writer.close()
        except Exception as exc:
            text = f"Cannot finish the bag {self.path}: {exc}"
            raise MsgsError(text) from exc

    def abort(self, reason: str) -> None:
        """Stop writing: keep what was written, marked as aborted (or remove it)."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        if isinstance(writer.storage, _McapStorage):
            writer.storage.flush_pending()
        writer.abort()
        if not self._keep_partial:
            shutil.rmtree(self.path, ignore_errors=True)
            warnings.warn(
                f"Bag {self.path} was aborted ({reason}) and removed.", BagWarning, stacklevel=3
            )
            return
        (self.path / ABORTED_MARKER).write_text(f"aborted: {reason}\n", "utf8")
        warnings.warn(
            f"Bag {self.path} was aborted ({reason}); what was written is kept without "
            f"metadata.yaml and marked by {ABORTED_MARKER}; read_bag reads it with a warning.",
            BagWarning,
            stacklevel=3,
        )

    def __enter__(self) -> BagWriter:
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None or issubclass(exc_type, KeyboardInterrupt):
            self.close()  # Ctrl-C is how a recorder is stopped: the bag is whole
        else:
            self.abort(f"{exc_type.__name__}: {exc}")


def _matches(topic: str, wanted: set[str] | None) -> bool:
    return wanted is None or topic in wanted or topic.lstrip("/") in wanted


def _raw_rosbags(path: Path, wanted: set[str] | None) -> list[tuple[str, str, int, bytes]]:
    with Reader(path) as reader:
        connections = [c for c in reader.connections if _matches(c.topic, wanted)]
        if not connections:
            return []
        return [(c.topic, c.msgtype, t, bytes(raw)) for c, t, raw in reader.messages(connections)]


def _raw_mcap(file: Path, wanted: set[str] | None) -> tuple[list[tuple[str, str, int, bytes]], str]:
    """Read a possibly truncated MCAP file record by record; return what was read and
    the error that ended it (empty if none)."""
    from mcap.reader import NonSeekingReader

    out: list[tuple[str, str, int, bytes]] = []
    with file.open("rb") as stream:
        reader = NonSeekingReader(stream, validate_crcs=False)
        messages: Iterator[Any] = reader.iter_messages(log_time_order=False)
        try:
            for schema, channel, message in messages:
                if _matches(channel.topic, wanted):
                    msgtype = schema.name if schema is not None else "?"
                    out.append((channel.topic, msgtype, message.log_time, bytes(message.data)))
        except Exception as exc:  # any decode error ends a damaged file
            return out, f"{type(exc).__name__}: {exc}".rstrip(": ")
    return out, ""


def _read_raw(path: Path, wanted: set[str] | None) -> list[tuple[str, str, int, bytes]]:
    if not path.exists():
        text = f"The bag {path} does not exist."
        raise MsgsError(text)
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"))
    why = ""
    if path.is_dir() and (path / ABORTED_MARKER).exists():
        why = (path / ABORTED_MARKER).read_text("utf8").strip()
    elif path.is_dir() and not (path / "metadata.yaml").exists():
        why = "no metadata.yaml: the recorder did not finish"
    elif path.is_dir():
        try:
            return _raw_rosbags(path, wanted)
        except Exception as exc:  # fall back on any reader failure
            why = f"rosbags cannot read it ({type(exc).__name__}: {exc})"
    if not files:
        text = f"The bag {path} holds no .mcap file ({why or 'empty folder'})."
        raise MsgsError(text)
    raw: list[tuple[str, str, int, bytes]] = []
    for file in files:
        part, error = _raw_mcap(file, wanted)
        raw += part
        if error:
            why = f"{why}; " if why else ""
            why += f"{file.name} ends early ({error})"
    if why:
        warnings.warn(
            f"Bag {path} read in part, up to its last complete chunk ({len(raw)} messages): {why}.",
            BagWarning,
            stacklevel=3,
        )
    return sorted(raw, key=lambda item: item[2])


def _message_class(msgtype: str, cache: dict[str, Any]) -> Any:
    if msgtype not in cache:
        package, kind, name = [*msgtype.split("/"), "", "", ""][:3]
        try:
            cache[msgtype] = getattr(importlib.import_module(f"{package}.{kind}"), name)
        except (ImportError, AttributeError, ValueError):
            cache[msgtype] = None
            text = f"Skipping messages of unknown type {msgtype!r}."
            warnings.warn(text, BagWarning, stacklevel=4)
    return cache[msgtype]


def read_bag(path: Path | str, topics: Iterable[str] | None = None) -> list[BagMessage]:
    """Return the decoded messages of a bag folder (or ``.mcap`` file) in stamp order.

    ``topics`` filters by name (a leading '/' is optional). Unknown types are skipped
    with a :class:`BagWarning`; damaged bags are read in part with one.
    """
    wanted = None if topics is None else set(topics)
    cache: dict[str, Any] = {}
    out = []
    for topic, msgtype, stamp_ns, data in _read_raw(Path(path), wanted):
        cls = _message_class(msgtype, cache)
        if cls is not None:
            out.append(BagMessage(topic, msgtype, stamp_ns, deserialize_message(data, cls)))
    return out


def read_topics(path: Path | str) -> dict[str, str]:
    """Return the bag's topics and their ROS type names (unknown types included)."""
    path = Path(path)
    if path.is_dir() and (path / "metadata.yaml").exists() \
            and not (path / ABORTED_MARKER).exists():
        try:
            with Reader(path) as reader:
                return {c.topic: c.msgtype for c in reader.connections}
        except Exception:  # read below, as read_bag does
            pass
    return {topic: msgtype for topic, msgtype, _, _ in _read_raw(path, None)}


def read_parameters(path: Path | str) -> dict[str, Any] | None:
    """Return the parameters stored by :meth:`BagWriter.write_parameters`, or None."""
    for message in read_bag(path, topics=[PARAMETERS_TOPIC]):
        loaded = yaml.safe_load(message.msg.data)
        return loaded if isinstance(loaded, dict) else {"value": loaded}
    return None
