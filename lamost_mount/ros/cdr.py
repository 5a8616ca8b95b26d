"""The graph's per-sample messages as serialized CDR bytes, built and read directly.

Building a Python message and letting rclpy serialize it costs tens of
microseconds per sample; publishing bytes that are already serialized costs a
few (docs/decisions.md). Each per-sample message of the graph has a fixed
layout - one joint, one trajectory point, our frame id - so it is a template:
the bytes are built once and each sample only packs its numbers in place
(:class:`Template`). Reading takes the same fixed offsets when the bytes have
our layout and falls back to rclpy's deserializer for any other (a foreign
publisher with more joints, another frame id).

Encoding: ROS 2's CDR (XCDR1, little endian, 4-byte encapsulation header 00 01
00 00), every primitive aligned to its size from the end of the header,
sequences as a uint32 count followed by the elements; the total length padded
to a multiple of 8. test/unit/test_cdr.py checks every template against
rclpy's own serializer.
"""
import struct

from .messages import JOINT

ENCAPSULATION = b'\x00\x01\x00\x00'


class Writer:
    """CDR little-endian writer; ``offsets`` names the position of each value."""

    def __init__(self):
        self.buf = bytearray()
        self.offsets = {}
        self.fixed = []            # (start, end) of the counts and strings (not numbers)

    def _here(self):
        return len(self.buf) + len(ENCAPSULATION)

    def _align(self, n):
        self.buf += b'\x00' * (-len(self.buf) % n)

    def _put(self, fmt, value, name):
        size = struct.calcsize(fmt)
        self._align(size)
        if name is not None:
            self.offsets[name] = self._here()
        else:
            self.fixed.append((self._here(), self._here() + size))
        self.buf += struct.pack('<' + fmt, value)

    def int32(self, v, name=None):
        self._put('i', v, name)

    def uint32(self, v, name=None):
        self._put('I', v, name)

    def float64(self, v, name=None):
        self._put('d', v, name)

    def string(self, s):
        data = s.encode('utf-8') + b'\x00'
        self.uint32(len(data))
        self.fixed.append((self._here(), self._here() + len(data)))
        self.buf += data

    def header(self, frame_id):
        self.int32(0, 'sec')
        self.uint32(0, 'nanosec')
        self.string(frame_id)

    def doubles(self, names):
        self.uint32(len(names))
        for name in names:
            self.float64(0.0, name)

    def bytes(self):
        """The message (padded to a multiple of 8) and its length before the padding."""
        n = self._here()
        self._align(8)
        return ENCAPSULATION + bytes(self.buf), n


def _joint_state(w):
    w.header(JOINT)
    w.uint32(1)
    w.string(JOINT)
    w.doubles(['position'])
    w.doubles(['velocity'])
    w.doubles([])


def _trajectory(w, effort=True):
    w.header(JOINT)
    w.uint32(1)
    w.string(JOINT)
    w.uint32(1)                                   # one point
    w.doubles(['position'])
    w.doubles(['velocity'])
    w.doubles(['acceleration'])
    w.doubles(['effort'] if effort else [])
    w.int32(0, 'age_sec')                         # time_from_start
    w.uint32(0, 'age_nanosec')


def _vector3(w, names):
    for name in names:
        w.float64(0.0, name)


LAYOUTS = {
    'joint_state': _joint_state,
    'trajectory': _trajectory,
    'reference': lambda w: _trajectory(w, effort=False),
    'vector3_stamped': lambda w: (w.header(JOINT), _vector3(w, ('x', 'y', 'z'))),
    'accel_stamped': lambda w: (w.header(JOINT), _vector3(w, ('lx', 'ly', 'lz', 'x', 'y', 'z'))),
    'wrench_stamped': lambda w: (w.header(JOINT), _vector3(w, ('fx', 'fy', 'fz', 'x', 'y', 'z'))),
    'clock': lambda w: (w.int32(0, 'sec'), w.uint32(0, 'nanosec')),
}


class Template:
    """One message layout: pack a sample into a copy of its bytes, or read one."""

    def __init__(self, layout):
        w = Writer()
        LAYOUTS[layout](w)
        self.template, self.min_len = w.bytes()
        self.offsets = w.offsets
        self.buf = bytearray(self.template)
        # what a message of this layout has besides its numbers: the counts and the
        # strings (our frame id, our joint); padding bytes may hold anything
        self.fixed = w.fixed

    def pack(self, stamp_ns, **values):
        """The bytes of one message: stamp [ns] and the named numbers."""
        b, o = self.buf, self.offsets
        sec, nsec = divmod(stamp_ns, 1_000_000_000)
        struct.pack_into('<iI', b, o['sec'], sec, nsec)
        for name, v in values.items():
            if name == 'age_ns':
                struct.pack_into('<iI', b, o['age_sec'], *divmod(v, 1_000_000_000))
            else:
                struct.pack_into('<d', b, o[name], v)
        return bytes(b)

    def matches(self, data):
        """True if ``data`` has this layout (our frame id, our joint, one point)."""
        t = self.template
        if not self.min_len <= len(data) <= len(t) or data[:4] != ENCAPSULATION:
            return False
        return all(data[a:b] == t[a:b] for a, b in self.fixed)

    def stamp_ns(self, data):
        sec, nsec = struct.unpack_from('<iI', data, self.offsets['sec'])
        return sec * 1_000_000_000 + nsec

    def read(self, data, *names):
        """The named numbers of a message of this layout."""
        return tuple(struct.unpack_from('<d', data, self.offsets[n])[0] for n in names)

    def age_ns(self, data):
        sec, nsec = struct.unpack_from('<iI', data, self.offsets['age_sec'])
        return sec * 1_000_000_000 + nsec
