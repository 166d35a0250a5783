"""Reading the float channels of the OpenEXR files core writes (omote synth
--displacement): for tests/integration/test_coeffs.py and tests/fidelity/eyes.py."""
import struct
import zlib

import numpy as np


def read_exr_float(path):
    """The float (or half) channels of a one-part scanline OpenEXR file as
    written by core (ZIP or uncompressed chunks): dict name -> rows x cols
    float32."""
    data = open(path, "rb").read()
    assert data[:4] == b"\x76\x2f\x31\x01", "not an OpenEXR file"
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode()
        tend = data.index(b"\0", end + 1)
        size = struct.unpack_from("<i", data, tend + 1)[0]
        attrs[name] = data[tend + 5:tend + 5 + size]
        pos = tend + 5 + size
    pos += 1
    chans, types, p, ch = [], [], 0, attrs["channels"]
    while ch[p] != 0:
        end = ch.index(b"\0", p)
        ptype = struct.unpack_from("<i", ch, end + 1)[0]
        assert ptype in (1, 2), "half or float channels only"
        chans.append(ch[p:end].decode())
        types.append("<f2" if ptype == 1 else "<f4")
        p = end + 17
    x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"])
    cols, rows = x1 - x0 + 1, y1 - y0 + 1
    comp = attrs["compression"][0]
    lines = {0: 1, 2: 1, 3: 16}[comp]
    nchunks = (rows + lines - 1) // lines
    offsets = struct.unpack_from(f"<{nchunks}Q", data, pos)
    out = {c: np.zeros((rows, cols), np.float32) for c in chans}
    for off in offsets:
        y, size = struct.unpack_from("<ii", data, off)
        raw = data[off + 8:off + 8 + size]
        n = min(lines, rows - (y - y0))
        line = sum(cols * (2 if t == "<f2" else 4) for t in types)
        want = n * line
        if comp != 0 and size < want:
            t = np.frombuffer(zlib.decompress(raw), np.uint8).astype(np.int32)
            t = np.cumsum(np.concatenate([t[:1], t[1:] - 128])) & 0xff
            t = t.astype(np.uint8)
            half = (len(t) + 1) // 2
            u = np.empty_like(t)
            u[0::2] = t[:half]
            u[1::2] = t[half:]
            raw = u.tobytes()
        raw = np.frombuffer(raw, np.uint8).reshape(n, line)
        at = 0
        for c, t in zip(chans, types):
            w = cols * (2 if t == "<f2" else 4)
            out[c][y - y0:y - y0 + n] = \
                raw[:, at:at + w].copy().view(t).astype(np.float32)
            at += w
    return out
