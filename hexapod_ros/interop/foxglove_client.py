"""A small Foxglove WebSocket viewer: what the Foxglove app does with the Foxglove node's server.

:func:`connect` negotiates the subprotocol (retrying until the server is up), :func:`watch`
subscribes every channel the server advertises and hands each message's payload on, and
:class:`Decoders` decodes a payload with the schema its channel advertised: protobuf (the
``foxglove.messages`` of :mod:`.foxglove_scene`, from the ``FileDescriptorSet`` sent as the
schema), ROS 2 CDR (``ros2msg`` schemas, e.g. ``/robot_description``) and JSON (the joint
tracking). :func:`protobuf_decoder` alone decodes an SDK message with its own schema.

The tests and ``scripts/ecosystem_cpu.py`` use it; the node does not. Its libraries are the
package's test extras (``websockets``, ``protobuf``, ``mcap-ros2-support``), imported where they
are used, so ``hexapod_ros.interop`` imports without them.

Binary message frames (opcode ``0x01``) are ``u32`` subscription id, ``u64`` log time [ns]
(little endian), then the payload (the Foxglove WebSocket protocol).
"""

from __future__ import annotations

import asyncio
import base64
import json
import socket
import struct
from collections.abc import Callable, Sequence

#: Subprotocols offered, newest first (the foxglove-sdk server speaks ``foxglove.sdk.v1``).
SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
#: Opcode of a binary message-data frame.
MESSAGE_DATA = 0x01
#: Wait between connection attempts [s], and the longest wait for a frame in :func:`watch` [s]
#: (how soon its ``done`` is checked when no message comes).
RETRY_PERIOD = 0.5
POLL_PERIOD = 0.5


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now (for a server started next)."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


async def connect(port: int, keep_trying: Callable[[], bool],
                  subprotocols: Sequence[str] = SUBPROTOCOLS, open_timeout: float = 10.0):
    """Open a WebSocket to ``ws://127.0.0.1:port``, retrying every :data:`RETRY_PERIOD` s while
    ``keep_trying()`` is true (the server may not listen yet).

    :param open_timeout: the opening handshake's limit per attempt [s].
    :returns: the ``websockets`` connection (``.subprotocol``: the one the server chose).
    :raises ConnectionError: ``keep_trying()`` became false before a connection was made.
    """
    import websockets

    while True:
        try:
            return await websockets.connect(f'ws://127.0.0.1:{port}',
                                            subprotocols=list(subprotocols), max_size=None,
                                            open_timeout=open_timeout)
        except (OSError, websockets.exceptions.InvalidHandshake) as exc:
            if not keep_trying():
                raise ConnectionError(f'no Foxglove server on 127.0.0.1:{port}: {exc}') from exc
            await asyncio.sleep(RETRY_PERIOD)


def message_data(frame: bytes) -> tuple[int, int, bytes]:
    """(subscription id, log time [ns], payload) of a binary message-data frame."""
    sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
    return sub_id, log_time, frame[13:]


async def watch(ws, done: Callable[[], bool],
                on_message: Callable[[dict, int, bytes], None]) -> dict[str, dict]:
    """Subscribe every advertised channel and call ``on_message(channel, log_time, payload)``
    (the advertised channel dict, [ns], the payload bytes) for each message until ``done()``
    is true (checked after each frame, at least every :data:`POLL_PERIOD` s).

    :returns: the advertised channels by topic.
    """
    channels: dict[str, dict] = {}
    by_sub: dict[int, dict] = {}
    while not done():
        try:
            frame = await asyncio.wait_for(ws.recv(), timeout=POLL_PERIOD)
        except asyncio.TimeoutError:
            continue
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg['op'] == 'advertise':
                subs = []
                for ch in msg['channels']:
                    channels[ch['topic']] = ch
                    sub_id = len(by_sub) + 1
                    by_sub[sub_id] = ch
                    subs.append({'id': sub_id, 'channelId': ch['id']})
                await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
        elif frame[0] == MESSAGE_DATA:
            sub_id, log_time, payload = message_data(frame)
            on_message(by_sub[sub_id], log_time, payload)
    return channels


def protobuf_decoder(schema_name: str, schema: bytes) -> Callable[[bytes], object]:
    """``FromString`` of the protobuf message ``schema_name`` described by ``schema`` (a
    serialized ``FileDescriptorSet``, as Foxglove channels and SDK messages carry it)."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(schema).file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name)).FromString


class Decoders:
    """Message decoders built from the advertised channel schemas, one per channel id."""

    def __init__(self) -> None:
        self._by_channel: dict[int, Callable[[bytes], object]] = {}

    def add(self, channel: dict) -> None:
        """Build the decoder of an advertised channel (protobuf, ROS 2 CDR or JSON).

        :raises ValueError: an encoding none of the three.
        """
        enc = channel.get('schemaEncoding')
        if channel['encoding'] == 'protobuf':
            decode = protobuf_decoder(channel['schemaName'], base64.b64decode(channel['schema']))
        elif channel['encoding'] == 'cdr' and enc == 'ros2msg':
            from mcap_ros2._dynamic import generate_dynamic

            decode = generate_dynamic(channel['schemaName'], channel['schema'])[
                channel['schemaName']]
        elif channel['encoding'] == 'json':
            def decode(b: bytes):
                return json.loads(b.decode())
        else:
            raise ValueError(f'channel {channel["topic"]}: no decoder for encoding '
                             f'{channel["encoding"]!r} (schema {enc!r})')
        self._by_channel[channel['id']] = decode

    def decode(self, channel: dict, payload: bytes):
        """The message in ``payload`` of ``channel`` (its decoder built on first use)."""
        if channel['id'] not in self._by_channel:
            self.add(channel)
        return self._by_channel[channel['id']](payload)
