# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Vectorised decoding of one numeric field from many CDR messages of the same type.

The plant's messages have a fixed layout once the lengths of their strings and sequences are
fixed (``std_msgs/Float64``, ``sensor_msgs/FluidPressure``, ``sensor_msgs/JointState`` with one
joint). Messages are grouped by payload length; each group is one 2-D ``uint8`` array whose
layout is worked out once, from its first message, by a small CDR walker. The bytes that fix the
layout (string lengths, sequence counts, joint names, encapsulation header) are then compared
for every row at once, and the stamp and the value are read as numpy column views. Rows whose
layout differs, big-endian payloads and types the walker does not know go through
``rclpy.serialization.deserialize_message`` instead, so the result never depends on the path.
"""

import re
import struct

import numpy as np

from hydraulic_axis.errors import UserError
from hydraulic_axis.ros import msgtypes
from hydraulic_axis.ros.conventions import stamp_ns

FIELD_RE = re.compile(r'^([A-Za-z_][A-Za-z0-9_.]*)(?:\[(-?\d+|[A-Za-z_][\w\-]*)\])?$')

MAX_TEMPLATES = 8
_HEADER_TYPES = ('sensor_msgs/msg/JointState', 'sensor_msgs/msg/FluidPressure')


class _Layout(Exception):
    """The walker cannot lay out this message (unknown type/field, sequence too short)."""


class _Walker:
    def __init__(self, data):
        self.data = data
        self.pos = 4
        self.fixed = [(0, 4)]

    def align(self, n):
        self.pos += (-(self.pos - 4)) % n

    def u32(self, fixed=True):
        self.align(4)
        if self.pos + 4 > len(self.data):
            raise _Layout('truncated')
        value = struct.unpack_from('<I', self.data, self.pos)[0]
        if fixed:
            self.fixed.append((self.pos, self.pos + 4))
        self.pos += 4
        return value

    def string(self, fixed_text=False):
        start = self.pos
        n = self.u32()
        self.pos += n
        if self.pos > len(self.data):
            raise _Layout('truncated')
        if fixed_text:
            self.fixed.append((start, self.pos))
        return self.data[self.pos - n:self.pos - 1].decode('utf-8', 'replace')

    def header(self):
        self.align(4)
        stamp = self.pos
        self.pos += 8
        self.string()
        return stamp

    def f64_sequence(self):
        n = self.u32()
        if n:   # CDR aligns the elements, so an empty sequence has no padding
            self.align(8)
        start = self.pos
        self.pos += 8 * n
        if self.pos > len(self.data):
            raise _Layout('truncated')
        return start, n


def _layout(data, type_name, field):
    """Byte offsets (stamp or None, value) and the byte ranges that must match the template."""
    if len(data) < 4 or data[0] != 0 or data[1] != 1:
        raise _Layout('not little-endian plain CDR')
    walker = _Walker(data)
    name, index = field
    if type_name == 'std_msgs/msg/Float64':
        if name != 'data':
            raise _Layout(name)
        walker.align(8)
        return None, walker.pos, walker.fixed
    if type_name == 'sensor_msgs/msg/FluidPressure':
        stamp = walker.header()
        walker.align(8)
        offsets = {'fluid_pressure': walker.pos, 'variance': walker.pos + 8}
        if name not in offsets:
            raise _Layout(name)
        return stamp, offsets[name], walker.fixed
    if type_name == 'sensor_msgs/msg/JointState':
        stamp = walker.header()
        walker.align(4)
        start = walker.pos
        names = [walker.string() for _ in range(walker.u32())]
        walker.fixed.append((start, walker.pos))
        sequences = {}
        for seq in ('position', 'velocity', 'effort'):
            sequences[seq] = walker.f64_sequence()
        if name not in sequences:
            raise _Layout(name)
        k = _joint_index(index, names)
        first, n = sequences[name]
        if not 0 <= k < n:
            raise _Layout('index')
        return stamp, first + 8 * k, walker.fixed
    raise _Layout(type_name)


def _joint_index(index, names):
    if index is None:
        return 0
    if isinstance(index, int):
        return index
    return names.index(index) if index in names else -1


def parse_field(text):
    """Split a field: ``'position[piston]'`` -> ``('position', 'piston')``, ``'data'`` ->
    ``('data', None)``."""
    match = FIELD_RE.match(text or '')
    if not match:
        raise UserError(f'message field {text!r}: expected NAME, NAME[INDEX] or NAME[JOINT]')
    index = match.group(2)
    if index is not None and re.fullmatch(r'-?\d+', index):
        index = int(index)
    return match.group(1), index


message_class = msgtypes.message_class  # one importer for the package


def _slow(datas, type_name, field, topic):
    from rclpy.serialization import deserialize_message
    cls = message_class(type_name)
    name, index = field
    stamps = np.zeros(len(datas), dtype=np.int64)
    values = np.empty(len(datas))
    has_header = None
    for i, data in enumerate(datas):
        try:
            msg = deserialize_message(data, cls)
        except Exception as exc:  # noqa: B902 - the C extension raises plain Exceptions
            raise UserError(f'topic {topic}: message {i} is not a valid {type_name}: {exc}'
                            ) from None
        obj = msg
        for part in name.split('.'):
            if not hasattr(obj, part):
                raise UserError(f'topic {topic}: {type_name} has no field {name!r}')
            obj = getattr(obj, part)
        if index is not None:
            k = _joint_index(index, list(getattr(msg, 'name', []))) if isinstance(
                index, str) else index
            try:
                if k < 0:
                    raise IndexError
                obj = obj[k]
            except (IndexError, TypeError):
                raise UserError(f'topic {topic}: message {i}: field {name}[{index}] does not '
                                f'exist (length {len(obj) if hasattr(obj, "__len__") else 0})'
                                ) from None
        elif not isinstance(obj, (int, float)):
            if hasattr(obj, '__len__') and len(obj) > 0:
                obj = obj[0]
            else:
                raise UserError(f'topic {topic}: message {i}: field {name!r} is empty or not a '
                                f'number')
        try:
            values[i] = float(obj)
        except (TypeError, ValueError):
            raise UserError(f'topic {topic}: field {name!r} is not a number') from None
        if has_header is None:
            has_header = hasattr(msg, 'header')
        if has_header:
            stamps[i] = stamp_ns(msg)
    return (stamps if has_header else None), values


def _decode_block(block, type_name, field, values, stamps, rows):
    """Decode the rows of ``block`` laid out like its first row; mask of the rows done.

    None when the first row cannot be laid out (unknown type or field, not LE plain CDR).
    """
    template = block[0].tobytes()
    try:
        stamp_off, value_off, fixed = _layout(template, type_name, field)
    except _Layout:
        return None
    cols = np.concatenate([np.arange(a, b) for a, b in fixed])
    key = np.ascontiguousarray(block[:, cols]).view(f'V{cols.size}')[:, 0]
    ok = key == key[0]
    good, sub = (rows, block) if ok.all() else (rows[ok], block[ok])
    values[good] = np.ascontiguousarray(sub[:, value_off:value_off + 8]).view('<f8')[:, 0]
    if stamp_off is not None:
        sec = np.ascontiguousarray(sub[:, stamp_off:stamp_off + 4]).view('<i4')[:, 0]
        nsec = np.ascontiguousarray(sub[:, stamp_off + 4:stamp_off + 8]).view('<u4')[:, 0]
        stamps[good] = sec.astype(np.int64) * 1_000_000_000 + nsec
    return ok


def decode_field(datas, type_name, field, topic=''):
    """Decode one numeric field (and the header stamp, where there is one) from CDR payloads.

    Parameters
    ----------
    datas : list[bytes]
        Serialised messages, all of ``type_name``.
    type_name : str
        e.g. ``'sensor_msgs/msg/JointState'``.
    field : str or tuple
        ``'data'``, ``'fluid_pressure'``, ``'position'`` (first joint), ``'position[1]'`` or
        ``'position[piston]'`` (joint by name); dotted paths only on the slow path.
    topic : str
        For error messages.

    Returns
    -------
    stamps : numpy.ndarray of int64 or None
        Header stamps [ns]; None for types without a header.
    values : numpy.ndarray of float64
        The field, one value per message.
    fast : int
        How many messages took the vectorised path.
    """
    if isinstance(field, str):
        field = parse_field(field)
    n = len(datas)
    values = np.empty(n)
    stamps = np.zeros(n, dtype=np.int64)
    has_header = type_name in _HEADER_TYPES
    if n == 0:
        return (stamps if has_header else None), values, 0
    lengths = np.fromiter(map(len, datas), dtype=np.int64, count=n)
    slow_rows = []
    for length in np.unique(lengths):
        rows = np.flatnonzero(lengths == length)
        block = np.frombuffer(b''.join([datas[i] for i in rows]), dtype=np.uint8).reshape(
            rows.size, int(length))
        for _ in range(MAX_TEMPLATES):
            if rows.size == 0:
                break
            ok = _decode_block(block, type_name, field, values, stamps, rows)
            if ok is None:
                slow_rows.append(int(rows[0]))
                rows, block = rows[1:], block[1:]
            else:
                rows, block = rows[~ok], block[~ok]
        slow_rows.extend(rows.tolist())
    if slow_rows:
        slow_rows.sort()
        slow_stamps, slow_values = _slow([datas[i] for i in slow_rows], type_name, field, topic)
        values[slow_rows] = slow_values
        if slow_stamps is not None:
            has_header = True
            stamps[slow_rows] = slow_stamps
    return (stamps if has_header else None), values, n - len(slow_rows)
