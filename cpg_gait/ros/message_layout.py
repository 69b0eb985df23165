"""
Messages whose layout is fixed, serialized once and refilled in place for every tick.

``Publisher.publish(msg)`` converts a Python message to its C struct field by field on every
call and then serializes it; for a 6-joint JointState that is about half of the call's CPU
(``bench/bench_robot.py``: 105 µs a call as a message, 56 µs as bytes, on a slow 2-core
machine). The node's per-tick messages change only their stamp and their numbers: their
names are fixed between parameter changes, so every changing field sits at a fixed offset of
the serialized bytes. :class:`MessageLayout` serializes a template once with rclpy's own
serializer, finds those offsets by sentinel values, and packs each tick's numbers there;
``Publisher.publish`` takes the bytes as they are (``rcl_publish_serialized_message``).
Subscribers see the same message as before: tests deserialize the bytes and compare.
"""

import struct

from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_msgs.msg import Float64MultiArray

#: Stamp values no real stamp of these messages takes, to find where the stamp lies.
STAMP_SENTINEL = (-0x2A5C0FFE, 0xDEC0DED0)


def _sentinels(first, count):
    """Return ``count`` distinct float64 values whose bytes appear nowhere by chance."""
    return [float.fromhex(f'0x1.5eb7c0ffee{first + k:03x}p+1001') for k in range(count)]


class MessageLayout:
    """
    The serialized bytes of one message with ``slots`` of fixed size that change.

    ``template`` is the message with distinct sentinel values in each slot; ``slots`` lists
    each slot's struct format (native byte order, as the serializer writes) and those values.
    :meth:`pack` writes one tuple of values per slot and returns the message's bytes.
    """

    def __init__(self, template, slots):
        data = serialize_message(template)
        self._buffer = bytearray(data)
        self._slots = []
        for fmt, values in slots:
            layout = struct.Struct('=' + fmt)
            packed = layout.pack(*values)
            offset = data.find(packed)
            if offset < 0 or data.find(packed, offset + 1) >= 0:
                raise ValueError(f'{type(template).__name__}: the slot {fmt!r} is not found '
                                 'exactly once in the serialized template')
            self._slots.append((layout, offset))

    def pack(self, *values):
        """Return the message's bytes with each slot's values (a sequence per slot)."""
        buffer = self._buffer
        for (layout, offset), slot in zip(self._slots, values, strict=True):
            layout.pack_into(buffer, offset, *slot)
        return bytes(buffer)


def joint_state_layout(names):
    """Return the layout of a JointState with these names: slots stamp, position, velocity."""
    n = len(names)
    position, velocity = _sentinels(0, n), _sentinels(n, n)
    template = JointState(name=list(names), position=position, velocity=velocity)
    template.header.stamp.sec, template.header.stamp.nanosec = STAMP_SENTINEL
    return MessageLayout(template, [('iI', STAMP_SENTINEL), (f'{n}d', position),
                                    (f'{n}d', velocity)])


def float64_array_layout(count):
    """Return the layout of a Float64MultiArray of ``count`` values: slot data."""
    data = _sentinels(0, count)
    return MessageLayout(Float64MultiArray(data=data), [(f'{count}d', data)])


def float64_layout():
    """Return the layout of a Float64: slot data (one value)."""
    data = _sentinels(0, 1)
    return MessageLayout(Float64(data=data[0]), [('d', data)])
