"""A small Foxglove WebSocket client for the tests (the ``websockets`` package).

It speaks the protocol the way the Foxglove app does: JSON text frames ``serverInfo`` and
``advertise`` from the server, ``subscribe``/``unsubscribe`` from the client, and binary
``MessageData`` frames (opcode 1, subscription id u32, log time u64, payload; little
endian). foxglove-sdk 0.30 accepts the subprotocol under its new name ``foxglove.sdk.v1``
only (the frames are those of ``foxglove.websocket.v1``); both names are offered.
Payloads are decoded with mcap_ros2's decoder built from the schema text the server
embedded in its advertisement, so nothing of the stack's own message code is involved.
"""

from __future__ import annotations

import json
import struct
import time
from typing import Any

from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
MESSAGE_DATA = 0x01
_HEADER = struct.Struct("<BIQ")


class FoxgloveClient:
    """One connection: :meth:`advertised`, :meth:`subscribe`, :meth:`next_message`."""

    def __init__(self, url: str, *, timeout: float = 10.0) -> None:
        self.ws = connect(url, subprotocols=list(SUBPROTOCOLS), open_timeout=timeout,
                          max_size=None)
        self.server_info: dict[str, Any] | None = None
        self.channels: dict[str, dict[str, Any]] = {}  # topic -> advertised channel
        self._by_sub: dict[int, str] = {}
        self._next_sub = 1
        self._decoders: dict[int, Any] = {}
        self._factory = DecoderFactory()
        self.closed = False

    @property
    def subprotocol(self) -> str | None:
        return self.ws.subprotocol

    def close(self) -> None:
        self.ws.close()

    def __enter__(self) -> FoxgloveClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _receive(self, deadline: float) -> tuple[str, int, bytes] | None:
        """One frame: JSON ops are taken in; a message is returned; None on timeout or
        when the server closed the connection (then :attr:`closed`)."""
        left = deadline - time.monotonic()
        if left <= 0 or self.closed:
            return None
        try:
            frame = self.ws.recv(timeout=left)
        except TimeoutError:
            return None
        except ConnectionClosed:
            self.closed = True
            return None
        if isinstance(frame, str):
            op = json.loads(frame)
            if op.get("op") == "serverInfo":
                self.server_info = op
            elif op.get("op") == "advertise":
                self.channels.update({c["topic"]: c for c in op["channels"]})
            elif op.get("op") == "unadvertise":
                gone = set(op["channelIds"])
                self.channels = {t: c for t, c in self.channels.items() if c["id"] not in gone}
            return None
        opcode, sub_id, log_time = _HEADER.unpack_from(frame)
        if opcode != MESSAGE_DATA or sub_id not in self._by_sub:
            return None
        return self._by_sub[sub_id], log_time, bytes(frame[_HEADER.size:])

    def advertised(self, count: int, *, timeout: float = 10.0) -> dict[str, dict[str, Any]]:
        """Wait until at least ``count`` channels are advertised; return them by topic."""
        deadline = time.monotonic() + timeout
        while len(self.channels) < count and time.monotonic() < deadline and not self.closed:
            self._receive(deadline)
        return dict(self.channels)

    def subscribe(self, topics: list[str]) -> list[int]:
        subs = []
        for topic in topics:
            sub_id, self._next_sub = self._next_sub, self._next_sub + 1
            self._by_sub[sub_id] = topic
            subs.append({"id": sub_id, "channelId": self.channels[topic]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
        return [s["id"] for s in subs]

    def unsubscribe(self, ids: list[int]) -> None:
        self.ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": ids}))
        for sub_id in ids:
            self._by_sub.pop(sub_id, None)

    def next_message(self, *, timeout: float = 10.0) -> tuple[str, int, bytes] | None:
        """The next message of a subscribed topic: (topic, log time [ns], CDR payload)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not self.closed:
            got = self._receive(deadline)
            if got is not None:
                return got
        return None

    def decode(self, topic: str, payload: bytes) -> Any:
        """Decode a payload with the schema embedded in the topic's advertisement."""
        channel = self.channels[topic]
        if channel["id"] not in self._decoders:
            schema = Schema(id=channel["id"], name=channel["schemaName"],
                            encoding=channel["schemaEncoding"],
                            data=channel["schema"].encode())
            self._decoders[channel["id"]] = self._factory.decoder_for(channel["encoding"],
                                                                      schema)
        return self._decoders[channel["id"]](payload)
