"""A publisher's WebSocket framing, spoken raw (masked client frames built
here): frames split across writes and several in one write, a fragmented
message with a ping between its fragments, ping and pong, the close echo,
reserved opcodes and bits, oversize input and a hangup: the answers of
lws's framing and the server's receive path (server/ws.c) to each."""
import asyncio
import base64
import os
import socket
import struct
import tempfile

from omote_test import (Server, cleanup, enroll_fixture, envelope,
                        head_fixture, ok, pb, run, skip, wait_until)

tmp = tempfile.mkdtemp(prefix="omote-it-")
srv = Server(tmp=tmp, args=["--max-message", "1024",
                            "--max-publish-rate", "2000"])
fx = head_fixture(tmp)
tok = {}


class Raw:
    """A raw WebSocket client on a blocking socket."""

    def __init__(self, path):
        self.s = socket.create_connection(("127.0.0.1", srv.port), 10)
        self.s.settimeout(10)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall((f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                        "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                        f"Sec-WebSocket-Key: {key}\r\n"
                        "Sec-WebSocket-Protocol: omote.v1\r\n"
                        "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self._more()
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise AssertionError(f"no upgrade: {head[:80]}")

    def _more(self):
        d = self.s.recv(65536)
        if not d:
            raise EOFError
        self.buf += d

    @staticmethod
    def frame(payload, op=0x2, fin=True, rsv=0):
        """A masked client frame."""
        n = len(payload)
        b0 = (0x80 if fin else 0) | rsv | op
        if n < 126:
            head = bytes([b0, 0x80 | n])
        elif n < 65536:
            head = bytes([b0, 0x80 | 126]) + struct.pack(">H", n)
        else:
            head = bytes([b0, 0x80 | 127]) + struct.pack(">Q", n)
        key = os.urandom(4)
        return head + key + bytes(b ^ key[i & 3] for i, b in
                                  enumerate(payload))

    def send(self, data):
        self.s.sendall(data)

    def read_frame(self):
        """(opcode, payload) of the server's next frame; None at EOF."""
        try:
            while len(self.buf) < 2:
                self._more()
            n = self.buf[1] & 0x7f
            hl = 2 + (2 if n == 126 else 8 if n == 127 else 0)
            while len(self.buf) < hl:
                self._more()
            if n == 126:
                n = struct.unpack(">H", self.buf[2:4])[0]
            elif n == 127:
                n = struct.unpack(">Q", self.buf[2:10])[0]
            while len(self.buf) < hl + n:
                self._more()
        except (EOFError, ConnectionResetError):
            return None
        op = self.buf[0] & 0x0f
        payload = self.buf[hl:hl + n]
        self.buf = self.buf[hl + n:]
        return op, payload

    def read_envelope(self):
        """The next binary message's Envelope (pongs skipped)."""
        while True:
            f = self.read_frame()
            if f is None:
                return None
            if f[0] == 0x2:
                env = pb.Envelope()
                env.ParseFromString(f[1])
                return env
            if f[0] == 0x8:
                return ("close", f[1])

    def until_closed(self):
        """The close frame's status and reason, then EOF: (code, reason,
        eof)."""
        code, reason = None, b""
        while True:
            f = self.read_frame()
            if f is None:
                return code, reason, True
            if f[0] == 0x8 and code is None:
                code = struct.unpack(">H", f[1][:2])[0] if len(f[1]) >= 2 \
                    else 0
                reason = f[1][2:]

    def close(self):
        self.s.close()


def emotion(seq):
    return envelope(emotion=pb.Emotion(seq=seq, client_time_us=seq,
                                       weights=[0.1, 0, 0, 0.5, 0, 0]))


STATS = envelope(stats_request=pb.StatsRequest())


def publisher(avatar="w"):
    p = Raw(f"/v1/avatars/{avatar}")
    p.send(Raw.frame(envelope(hello=pb.Hello(
        version=1, role=pb.PUBLISHER, token=tok[avatar],
        client="test_ws_frames"))))
    env = p.read_envelope()
    if not isinstance(env, pb.Envelope) or \
            env.WhichOneof("msg") != "welcome":
        raise AssertionError(f"no Welcome: {env}")
    return p


def emotions(p):
    """The publisher session's count of emotions (a Stats round trip)."""
    p.send(Raw.frame(STATS))
    while True:
        env = p.read_envelope()
        if not isinstance(env, pb.Envelope):
            return None
        if env.WhichOneof("msg") == "stats":
            return env.stats.emotions_received


async def publishers(n):
    return await wait_until(lambda: srv.metric("omote_publishers") == n, 10)


async def test_enrols():
    t = await enroll_fixture(srv, fx, "w", "avatar enrols", "image")
    if t:
        tok["pub"] = tok["w"] = t[0]
        for i in range(8):
            t = await enroll_fixture(srv, fx, f"m{i}", f"avatar m{i} enrols",
                                     "image")
            tok[f"m{i}"] = t[0]


async def test_split_and_together():
    if "pub" not in tok:
        return skip("framing", "no avatar")
    p = publisher()
    ok(await publishers(1), "the publisher is connected",
       str(srv.metric("omote_publishers")))
    f = Raw.frame(emotion(1))
    p.send(f[:3])           # inside the mask
    await asyncio.sleep(0.1)
    p.send(f[3:9])          # inside the payload
    await asyncio.sleep(0.1)
    p.send(f[9:])
    ok(emotions(p) == 1, "a frame split across three writes is one message")
    p.send(Raw.frame(emotion(2)) + Raw.frame(emotion(3)))
    ok(emotions(p) == 3, "two frames in one write are two messages")
    # a whole frame and the first byte of the next in one write
    st = Raw.frame(STATS)
    p.send(Raw.frame(emotion(4)) + st[:1])
    await asyncio.sleep(0.1)
    p.send(st[1:])
    env = p.read_envelope()
    while isinstance(env, pb.Envelope) and env.WhichOneof("msg") != "stats":
        env = p.read_envelope()
    ok(isinstance(env, pb.Envelope) and env.stats.emotions_received == 4,
       "a frame and the next one's first byte, then its rest", str(env))
    p.close()
    ok(await publishers(0), "its end is seen")


async def test_many_at_once():
    if "pub" not in tok:
        return skip("many", "no avatar")
    ps = [publisher(f"m{i}") for i in range(8) if f"m{i}" in tok]
    ok(len(ps) == 8 and await publishers(len(ps)),
       "eight publishers connected", str(len(ps)))
    # every publisher's emotions in one wake-up
    for p in ps:
        p.send(b"".join(Raw.frame(emotion(10 + i)) for i in range(3)) +
               Raw.frame(STATS))
    got = []
    for p in ps:
        env = p.read_envelope()
        while isinstance(env, pb.Envelope) and \
                env.WhichOneof("msg") != "stats":
            env = p.read_envelope()
        got.append(env.stats.emotions_received
                   if isinstance(env, pb.Envelope) else None)
    ok(got == [3] * len(ps), "each read all of its emotions among the "
       "others'", str(got))
    # 300 frames in one write: several reads' worth on one socket, its
    # frames cut at the reads' edges
    p = ps[0]
    p.send(b"".join(Raw.frame(emotion(100 + i)) for i in range(300)) +
           Raw.frame(STATS))
    env = p.read_envelope()
    while isinstance(env, pb.Envelope) and env.WhichOneof("msg") != "stats":
        env = p.read_envelope()
    ok(isinstance(env, pb.Envelope) and env.stats.emotions_received == 303,
       "300 frames in one write are 300 messages", str(env))
    for p in ps:
        p.close()
    ok(await publishers(0), "all eight let go")


async def test_fragments_ping_pong():
    if "pub" not in tok:
        return skip("fragments", "no avatar")
    p = publisher()
    m = emotion(7)
    p.send(Raw.frame(m[:4], op=0x2, fin=False) +
           Raw.frame(b"p1", op=0x9) +
           Raw.frame(m[4:9], op=0x0, fin=False))
    f = p.read_frame()
    ok(f == (0xa, b"p1"), "a ping between fragments is answered with its "
       "payload", str(f))
    p.send(Raw.frame(m[9:], op=0x0, fin=True))
    ok(emotions(p) == 1, "a message in three fragments is one message")
    p.send(Raw.frame(b"hello ping", op=0x9))
    f = p.read_frame()
    ok(f == (0xa, b"hello ping"), "a ping is answered by a pong", str(f))
    p.send(Raw.frame(b"unsolicited", op=0xa))
    ok(emotions(p) == 1, "a pong is taken without an answer")
    p.send(Raw.frame(struct.pack(">H", 1000) + b"bye", op=0x8))
    code, reason, eof = p.until_closed()
    ok(code == 1000 and reason == b"bye" and eof,
       "a close is echoed with its status and reason, then the end",
       f"{code} {reason} {eof}")
    p.close()
    ok(await publishers(0), "the closed session is let go")


async def refused(name, data, code, contains=None):
    p = publisher()
    p.send(data)
    got, reason, eof = p.until_closed()
    ok(got == code and eof and (contains is None or
                                contains.encode() in reason),
       name, f"close {got} '{reason.decode(errors='replace')}' eof={eof}")
    p.close()
    await publishers(0)


async def test_protocol_errors():
    if "pub" not in tok:
        return skip("protocol errors", "no avatar")
    await refused("a reserved opcode is closed 1002",
                  Raw.frame(b"x", op=0x3), 1002)
    await refused("a reserved bit is closed 1002",
                  Raw.frame(emotion(1), rsv=0x40), 1002)
    await refused("a fragmented control frame is closed 1002",
                  Raw.frame(b"x", op=0x9, fin=False), 1002)
    await refused("a continuation outside a message is closed 1002",
                  Raw.frame(emotion(1), op=0x0), 1002)
    await refused("a text message is refused as today (1003)",
                  Raw.frame(b"hello", op=0x1), 1003)
    await refused("an oversize frame is refused as today (TOO_LARGE, 1009)",
                  Raw.frame(b"\x00" * 2000), 1009)
    # a frame announcing far more than the limit, its bytes never sent
    await refused("an oversize frame's header alone is refused once the "
                  "limit's bytes came (1009)",
                  Raw.frame(b"\x00" * 70000)[:2000], 1009)
    await refused("an oversize fragmented message is refused (1009)",
                  Raw.frame(b"\x00" * 600, fin=False) +
                  Raw.frame(b"\x00" * 600, op=0x0), 1009)


async def test_hangup_and_fds():
    if "pub" not in tok:
        return skip("hangup", "no avatar")
    await wait_until(lambda: srv.metric("omote_connections") == 0, 10)
    base = srv.fds()
    for i in range(5):
        p = publisher()
        p.send(Raw.frame(emotion(1))[:4])   # mid-frame
        p.s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER,
                       struct.pack("ii", 1, 0) if i % 2 else
                       struct.pack("ii", 0, 0))
        p.close()       # odd ones reset, even ones end
        ok(await publishers(0),
           f"a publisher's {'reset' if i % 2 else 'hangup'} closes its "
           "session")
    # (at most: the last test's sessions may still have been closing)
    ok(await wait_until(lambda: srv.fds() <= base, 10),
       "no descriptor is left behind", f"{srv.fds()} against {base}")


async def test_server_exits_cleanly():
    p = publisher() if "pub" in tok else None
    st = srv.stop()
    ok(st == 0, "the server exits cleanly with a publisher connected",
       f"status {st}")
    if p:
        p.close()
    cleanup(tmp)


run([test_enrols, test_split_and_together, test_many_at_once,
     test_fragments_ping_pong,
     test_protocol_errors, test_hangup_and_fds, test_server_exits_cleanly])
