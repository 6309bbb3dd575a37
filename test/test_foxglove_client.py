"""hexapod_ros.interop.foxglove_client: frames split and payloads decoded by their channel.

The payloads are real: SDK messages encoded by ``foxglove-sdk``, decoded with the schema the
SDK gives them (base64 in a channel, as the server advertises it). The client against a
running server is tested in test_foxglove_node.py.
"""

from __future__ import annotations

import base64
import json
import struct

import pytest
from foxglove.messages import Point3

from hexapod_ros.interop import foxglove_client as fox


def test_message_data_splits_the_header():
    frame = bytes([fox.MESSAGE_DATA]) + struct.pack('<IQ', 7, 1_500_000_001) + b'payload'
    assert fox.message_data(frame) == (7, 1_500_000_001, b'payload'), 'u32 id, u64 time, rest'


def test_decoders_read_a_protobuf_channel():
    schema = Point3.get_schema()
    channel = {'id': 3, 'topic': '/p', 'encoding': 'protobuf', 'schemaName': schema.name,
               'schema': base64.b64encode(schema.data).decode()}
    msg = fox.Decoders().decode(channel, Point3(x=1.5, y=-2.0, z=0.25).encode())
    assert (msg.x, msg.y, msg.z) == (1.5, -2.0, 0.25), f'expected (1.5, -2, 0.25) m, got {msg}'


def test_decoders_read_a_json_channel():
    channel = {'id': 1, 'topic': '/j', 'encoding': 'json'}
    assert fox.Decoders().decode(channel, json.dumps({'a': [1, 2]}).encode()) == {'a': [1, 2]}


def test_decoders_refuse_an_unknown_encoding():
    with pytest.raises(ValueError, match='no decoder for encoding'):
        fox.Decoders().add({'id': 1, 'topic': '/x', 'encoding': 'flatbuffer'})
