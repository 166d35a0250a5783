"""BASIS fan-out written from the fan-out itself (server/ws.c
srv_ws_write_now): every viewer gets its outputs in order, once each, ending
on the newest; viewers closing mid-stream disturb nobody; a viewer whose
socket is full drops back to WRITEABLE, skips stale outputs and still reads
whole, ordered messages; one that stops reading is closed as a slow
consumer."""
import asyncio
import os
import signal
import subprocess
import tempfile
import time

import websockets

from omote_test import (Server, cleanup, connect, diag, enroll,
                        enroll_fixture, envelope, expect_error,
                        head_fixture, hello, ok, pb, recv, run, skip,
                        small_socket,
                        wait_metric_above, until_output)

tmp = tempfile.mkdtemp(prefix="omote-basis-")
# A small kernel send buffer, so that a viewer that stops reading fills its
# socket within a few hundred 40-byte outputs; a publish rate above the
# default, so that 400 emotions take well under a second.
srv = Server(tmp=tmp, args=["--send-buffer", "4608", "--max-publish-rate",
                            "2000", "--write-timeout", "2000"])
fx = head_fixture(tmp)
tok = {}
OUTPUT = "basis_weights"
# the fan-out's plain path (server/fanout.h): one lws_write() per viewer
PLAIN = os.environ.get("OMOTE_IO_URING") == "0"
# OMOTE_FANOUT_THREADS=1 and OMOTE_FANOUT_HANDOFF_MIN=1: every batch handed
# to the fan-out thread (by default there is none and every batch is sent on
# the service thread)
THREADS = int(os.environ.get("OMOTE_FANOUT_THREADS") or "0")
HANDED = THREADS > 0 and os.environ.get("OMOTE_FANOUT_HANDOFF_MIN") == "1"


async def test_fixture_enrols():
    t = await enroll_fixture(srv, fx, "b", "avatar enrols", "image")
    if t:
        tok["b"] = t


async def viewer(sock=None):
    kw = {}
    if sock is not None:
        kw = dict(sock=sock, max_queue=1, read_limit=4096, write_limit=4096)
    ws = await websockets.connect(
        srv.url("/v1/avatars/b"), subprotocols=["omote.v1"], max_size=None,
        compression=None, ping_interval=None, open_timeout=30, **kw)
    await ws.send(envelope(hello=pb.Hello(version=1, role=pb.VIEWER,
                                          token=tok["b"][1], mode=pb.BASIS)))
    return ws


async def first_output(ws):
    """Reads Welcome and the set-up, up to and including one output."""
    while True:
        env = await recv(ws, 60)
        kind = env.WhichOneof("msg")
        if kind == OUTPUT:
            return env.basis_weights.seq
        if kind == "error":
            raise AssertionError(str(env.error))


async def read_to(ws, last, got):
    """Appends each output's seq to got until the one of `last`."""
    await until_output(ws, OUTPUT, last, lambda m: got.append(m.seq))
    return got


def ordered(got):
    return all(a < b for a, b in zip(got, got[1:]))


async def publisher(first, last, hz):
    p = await hello(srv, "b", tok["b"][0], role=pb.PUBLISHER)
    w = await recv(p)
    assert w.WhichOneof("msg") == "welcome", w

    async def run_it():
        for s in range(first, last + 1):
            h = (s % 20) / 10.0
            await p.send(envelope(emotion=pb.Emotion(
                seq=s, weights=[0, 0, 0, h, 0, 2 - h])))
            await asyncio.sleep(1 / hz)
    return p, run_it


async def test_fan_out_in_order_despite_abrupt_closes():
    """100 viewers, 10 of which close abruptly mid-stream."""
    if "b" not in tok:
        return
    vs = [await viewer() for _ in range(100)]
    await asyncio.gather(*[first_output(v) for v in vs])
    p, pub = await publisher(1001, 1200, 200)
    got = [[] for _ in vs]

    async def read(i, v):
        if i % 10 == 9:
            # Closes in flight: gone without a close handshake after a few
            # outputs, while the fan-out keeps writing to it.
            while len(got[i]) < 20:
                env = await recv(v, 30)
                if env.WhichOneof("msg") == OUTPUT:
                    got[i].append(env.basis_weights.seq)
            v.transport.abort()
            return
        await read_to(v, 1200, got[i])

    await asyncio.gather(pub(), *[read(i, v) for i, v in enumerate(vs)])
    stay = [g for i, g in enumerate(got) if i % 10 != 9]
    ok(all(g[-1] == 1200 for g in stay),
       "90 viewers end on the last output while 10 others close mid-stream")
    ok(all(ordered(g) for g in got),
       "each viewer's outputs come in order, each at most once")
    median = sorted(len(g) for g in stay)[45]
    ok(srv.alive() and p.open, "server and publisher undisturbed")
    diag(f"fan-out: median {median} of 200 outputs per viewer; "
         f"{srv.metric('omote_frames_skipped_total'):.0f} skipped in all")
    for v in vs + [p]:
        await v.close()


async def test_full_socket():
    """A viewer that pauses fills its socket: lws holds a partial write, the
    fan-out leaves it to WRITEABLE, and what it reads afterwards is whole,
    ordered and ends on the newest, with stale outputs skipped."""
    if "b" not in tok:
        return
    fast = [await viewer() for _ in range(5)]
    slow = await viewer(small_socket(srv.port))
    await asyncio.gather(*[first_output(v) for v in fast + [slow]])
    short0 = srv.metric("omote_fanout_short_total")
    p, pub = await publisher(2001, 2600, 1000)
    paused = asyncio.Event()

    async def slowly():
        got = []
        await paused.wait()     # not reading while the publisher runs
        await read_to(slow, 2600, got)
        await slow.send(envelope(stats_request=pb.StatsRequest()))
        while True:
            env = await recv(slow, 30)
            if env.WhichOneof("msg") == "stats":
                return got, env.stats

    fast_reads = [asyncio.ensure_future(read_to(v, 2600, [])) for v in fast]

    async def run_pub():
        await pub()
        # the state: the last output is made and fanned out (the fast
        # ones have it), so the paused one's is queued or skipped
        await asyncio.gather(*fast_reads)
        paused.set()

    res = await asyncio.gather(run_pub(), slowly())
    slow_got, stats = res[1]
    fast_got = [f.result() for f in fast_reads]
    ok(all(g[-1] == 2600 and ordered(g) for g in fast_got),
       "fast viewers end on the last output, in order")
    ok(slow_got[-1] == 2600 and ordered(slow_got),
       "the paused viewer reads whole messages in order, ending on the last",
       f"{len(slow_got)} outputs")
    ok(stats.frames_skipped > 0 and len(slow_got) < 600,
       "the paused viewer skipped stale outputs (latest-wins)",
       f"got {len(slow_got)}, skipped {stats.frames_skipped}")
    short = srv.metric("omote_fanout_short_total") - short0
    sends = srv.metric("omote_fanout_sends_total")
    if PLAIN:
        ok(sends == 0 and short == 0, "OMOTE_IO_URING=0: no batched sends")
    else:
        # the frame that filled the paused socket went in a batch: the
        # socket took part of it or none, lws got the rest, and the
        # whole, ordered messages above show that it wrote it first
        ok(sends > 0 and short > 0,
           "the batch's send the full socket did not take went to lws",
           f"{sends:.0f} batched sends, {short:.0f} short")
        threads = srv.metric("omote_fanout_threads")
        handed = srv.metric("omote_fanout_handed_total")
        ok(threads == THREADS and (handed > 0 if HANDED else handed == 0),
           "the batches went to the fan-out thread" if HANDED else
           "the batches stayed on the service thread",
           f"{threads:.0f} thread, {handed:.0f} batches handed over")
    diag(f"full socket: paused viewer got {len(slow_got)} of 600, skipped "
         f"{stats.frames_skipped}; fast got "
         f"{sorted(len(g) for g in fast_got)}")
    for v in fast + [slow, p]:
        await v.close()


async def test_stuck_viewer_closed():
    """One that never reads again is closed by the sweep, the fan-out's
    writes to it having dropped back to WRITEABLE."""
    if "b" not in tok:
        return
    before = srv.metric("omote_slow_consumers_total")
    stuck = await viewer(small_socket(srv.port))
    await first_output(stuck)
    other = await viewer()
    await first_output(other)
    p, pub = await publisher(3001, 4200, 400)
    got = []
    await asyncio.gather(pub(), read_to(other, 4200, got))
    n = await wait_metric_above(srv, "omote_slow_consumers_total", before)
    ok(n == before + 1,
       "a BASIS viewer unwritable past --write-timeout is closed, counted")
    ok(got[-1] == 4200 and p.open, "the others are undisturbed")
    stuck.transport.abort()
    for v in (other, p):
        await v.close()


async def test_registered_files():
    """The service thread's batched sends go through registered files (a
    slot per viewer socket in its io_uring table), which hold the socket
    open: a viewer the server closes sees its connection end (its slot
    dropped before lws closes the fd), and with every viewer gone the
    table is empty."""
    if "b" not in tok:
        return
    if PLAIN or HANDED:
        skip("registered files", "no batches on the service thread")
        return
    vs = []
    for _ in range(3):
        # the client waits a minute for the server's end of a close
        ws = await websockets.connect(
            srv.url("/v1/avatars/b"), subprotocols=["omote.v1"],
            max_size=None, compression=None, ping_interval=None,
            close_timeout=60)
        await ws.send(envelope(hello=pb.Hello(
            version=1, role=pb.VIEWER, token=tok["b"][1], mode=pb.BASIS)))
        await first_output(ws)
        vs.append(ws)
    p, pub = await publisher(5001, 5040, 200)
    await asyncio.gather(pub(), *[read_to(v, 5040, []) for v in vs])
    n = srv.metric("omote_fanout_fixed_files")
    ok(n is not None and n >= 3, "the viewers' sends used registered files",
       f"{n} registered")
    await vs[0].send(b"\xff\xfe\x00garbage")     # fatal: the server closes
    good, what = await expect_error(vs[0], pb.BAD_MESSAGE, 1007, timeout=20)
    ok(good, "a viewer the server closes sees its connection end (the "
       "registered file did not keep it open)", what)
    for v in vs[1:] + [p]:
        await v.close()
    deadline = time.monotonic() + 10
    while (srv.metric("omote_fanout_fixed_files") != 0 and
           time.monotonic() < deadline):
        await asyncio.sleep(0.1)
    n = srv.metric("omote_fanout_fixed_files")
    ok(n == 0, "with the viewers gone no socket stays registered",
       f"{n} registered")


async def test_sigint_with_viewer():
    """The service loop is libev's (main.c), which lws may have told to
    watch SIGINT itself: SIGINT still stops the server, at once and
    cleanly, with a viewer connected that reads nothing more."""
    if "b" not in tok:
        return
    other = Server(tmp=tmp, store=srv.store + "-sigint")
    r = await enroll(other, "s", fx["scan"], fx["landmarks"],
                     domain="image", model=fx["model"])
    v = await connect(other, "/v1/avatars/s")
    await v.send(envelope(hello=pb.Hello(
        version=1, role=pb.VIEWER, token=r.enrolled.view_token,
        mode=pb.BASIS)))
    await first_output(v)
    v.transport.pause_reading()     # it will not see the close frame
    t0 = time.monotonic()
    other.proc.send_signal(signal.SIGINT)
    try:
        rc = await asyncio.get_running_loop().run_in_executor(
            None, other.proc.wait, 10)
    except subprocess.TimeoutExpired:
        rc = None
    took = time.monotonic() - t0
    ok(rc == 0 and took < 5, "SIGINT stops the server cleanly",
       f"exit {rc} after {took:.2f} s")
    if rc is None:
        other.kill9()
    else:
        other.stop()    # exited: closes its log
    v.transport.abort()


async def test_bad_fanout_env():
    """A fan-out variable that is not a number in its range is named in a
    warning and its default kept: no fan-out thread."""
    if PLAIN:
        skip("the fan-out's variables", "OMOTE_IO_URING=0: no fan-out")
        return
    other = Server(tmp=tmp, store=srv.store + "-env",
                   env={"OMOTE_FANOUT_THREADS": "two",
                        "OMOTE_FANOUT_HANDOFF_MIN": "0"})
    threads = other.metric("omote_fanout_threads")
    ok(other.stop() == 0, "a server with bad fan-out variables stops cleanly")
    log = other.log_text()
    ok(threads == 0, "OMOTE_FANOUT_THREADS=two keeps the default, none",
       f"{threads} threads")
    ok("OMOTE_FANOUT_THREADS=two: not a number from 0 to 8" in log and
       "OMOTE_FANOUT_HANDOFF_MIN=0: not a number from 1 to" in log,
       "the warnings name each variable, its value and its range",
       log[-1500:])


async def test_shutdown_is_clean():
    ok(srv.stop() == 0, "clean shutdown", srv.log_text()[-2000:])


run([test_fixture_enrols, test_fan_out_in_order_despite_abrupt_closes,
     test_full_socket, test_stuck_viewer_closed, test_registered_files,
     test_sigint_with_viewer,
     test_bad_fanout_env, test_shutdown_is_clean])
cleanup(tmp)
