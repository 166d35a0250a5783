"""omote-server store: profiles survive restarts with their tokens, Delete is
durable, and kill -9 at random moments during enrolment always leaves the
old profile or the new one, never a partial one."""
import asyncio
import os
import random
import tempfile
import time

from omote_test import (ADMIN_TOKEN, Server, cleanup, connect, diag, enroll,
                        envelope, expect_error, head_fixture, hello, ok, pb,
                        recv, run, skip)

tmp = tempfile.mkdtemp(prefix="omote-it-")
store = os.path.join(tmp, "store")
fx = head_fixture(tmp, 64, 56)
state = {}


async def welcomed(srv, avatar, token):
    ws = await hello(srv, avatar, token, mode=pb.BASIS)
    try:
        env = await recv(ws)
        return env.WhichOneof("msg") == "welcome", env
    finally:
        await ws.close()


async def known(srv, avatar):
    """True if the avatar exists (a wrong token is BAD_TOKEN, not
    UNKNOWN_AVATAR)."""
    ws = await hello(srv, avatar, "0" * 32, mode=pb.BASIS)
    env = await recv(ws)
    await ws.close()
    return env.error.code == pb.BAD_TOKEN


def profile_complete(avatar):
    d = os.path.join(store, "avatars", avatar)
    try:
        names = set(os.listdir(d))
        with open(os.path.join(d, "scan.exr"), "rb") as f:
            scan = f.read()
        with open(os.path.join(d, "meta")) as f:
            meta = f.read()
    except OSError:
        return None
    return ({"scan.exr", "landmarks.tsv", "model.tsv", "meta"} <= names and
            scan == fx["scan"] and "publish_sha256" in meta and
            "view_sha256" in meta)


async def test_restart_keeps_profiles():
    if not fx:
        skip("profiles survive a restart", "omote_fixture not built")
        return
    srv = Server(store=store, tmp=tmp)
    r = await enroll(srv, "stable", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    ok(r.WhichOneof("msg") == "enrolled", "enrol 'stable'", str(r))
    state["stable"] = r.enrolled.view_token
    r = await enroll(srv, "gone", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    state["gone"] = r.enrolled.view_token
    ok(srv.stop() == 0, "clean stop")
    for name in ("scan.exr", "landmarks.tsv", "meta"):
        ok(os.path.exists(os.path.join(store, "avatars", "stable", name)),
           f"store holds avatars/stable/{name}")
    with open(os.path.join(store, "avatars", "stable", "meta")) as f:
        meta = f.read()
    ok(state["stable"] not in meta and "view_sha256 " in meta,
       "tokens are stored only as SHA-256 hashes", meta)
    srv = Server(store=store, tmp=tmp)
    good = False
    deadline = time.monotonic() + 120   # precompute runs on the workers
    while time.monotonic() < deadline:   # after start (slow under TSan)
        good, env = await welcomed(srv, "stable", state["stable"])
        if good or env.error.code != pb.NOT_READY:
            break
        await asyncio.sleep(0.1)
    ok(good, "after a restart the profile is served with its old token",
       str(env))
    ws = await connect(srv, "/v1/admin")
    await ws.send(envelope(delete=pb.Delete(admin_token=ADMIN_TOKEN,
                                            avatar="gone")))
    env = await recv(ws)
    ok(env.WhichOneof("msg") == "deleted" and env.deleted.avatar == "gone",
       "Delete answers Deleted", str(env))
    await ws.send(envelope(delete=pb.Delete(admin_token=ADMIN_TOKEN,
                                            avatar="gone")))
    env = await recv(ws)
    ok(env.WhichOneof("msg") == "error" and
       env.error.code == pb.UNKNOWN_AVATAR,
       "deleting it again is UNKNOWN_AVATAR", str(env))
    await ws.close()
    ok(srv.stop() == 0, "clean stop")
    srv = Server(store=store, tmp=tmp)
    ok(not await known(srv, "gone") and await known(srv, "stable"),
       "the deletion survives a restart")
    ok(srv.stop() == 0, "clean stop")


async def test_kill9_during_enrolment():
    if not fx:
        skip("kill -9 during enrolment", "omote_fixture not built")
        return
    rng = random.Random(4)
    # How long one enrolment takes here, to aim the kills inside it.
    srv = Server(store=store, tmp=tmp)
    t0 = time.time()
    r = await enroll(srv, "victim", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    span = time.time() - t0
    ok(r.WhichOneof("msg") == "enrolled", "enrol 'victim'", str(r))
    acked = True    # from here on a profile must always be there
    srv.kill9()
    bad = []
    kills_before_ack = 0
    for i in range(20):
        srv = Server(store=store, tmp=tmp)
        # Check what the previous crash left.
        complete = profile_complete("victim")
        leftovers = os.listdir(os.path.join(store, "tmp"))
        if complete is False:
            bad.append(f"round {i}: partial profile")
        if acked and complete is None:
            bad.append(f"round {i}: acknowledged profile lost")
        if leftovers:
            bad.append(f"round {i}: tmp not cleaned: {leftovers}")
        if "incomplete profile" in srv.log_text():
            bad.append(f"round {i}: server found an incomplete profile")
        # Re-enrol and kill at a random moment of it.
        ws = await connect(srv, "/v1/admin")
        await ws.send(envelope(enroll=pb.Enroll(
            admin_token=ADMIN_TOKEN, avatar="victim", scan=fx["scan"],
            landmarks=fx["landmarks"], model=fx["model"])))
        async def until_enrolled():
            while True:
                env = await recv(ws, 60)
                if env.WhichOneof("msg") == "enrolled":
                    return
        try:
            await asyncio.wait_for(until_enrolled(),
                                   rng.uniform(0.3 * span, 1.3 * span))
        except asyncio.TimeoutError:
            kills_before_ack += 1
        srv.kill9()
        try:
            await ws.close()
        except Exception:
            pass
    srv = Server(store=store, tmp=tmp)
    if profile_complete("victim") is not True and acked:
        bad.append("final: acknowledged profile lost or partial")
    ok(not bad, "20 kill -9 during enrolment leave the old or the new "
       "profile, never a partial one", "\n".join(bad))
    diag(f"{kills_before_ack} of 20 kills landed before the "
         f"acknowledgement (enrolment takes {span * 1e3:.0f} ms)")
    ok(await known(srv, "stable"), "other avatars are untouched")
    ok(srv.stop() == 0, "clean stop")


async def test_syscall_fallback():
    """OMOTE_IO_URING=0: the store works through plain syscalls and says
    so once."""
    if not fx:
        skip("store without io_uring", "omote_fixture not built")
        return
    env = {"OMOTE_IO_URING": "0"}
    srv = Server(store=store, tmp=tmp, env=env)
    r = await enroll(srv, "plain", fx["scan"], fx["landmarks"],
                     model=fx["model"])
    ok(r.WhichOneof("msg") == "enrolled", "enrol without io_uring", str(r))
    ok(srv.stop() == 0, "clean stop")
    log = srv.log_text()
    ok(log.count("io_uring unavailable") == 1,
       "the fallback is logged once", log[-1500:])
    srv = Server(store=store, tmp=tmp, env=env)
    good = False
    # Each stored avatar loads in a worker after start, this one maybe
    # behind the earlier tests' (seconds each under ThreadSanitizer).
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        good, env_ = await welcomed(srv, "plain", r.enrolled.view_token)
        if good:
            break
        await asyncio.sleep(0.1)
    ok(good and profile_complete("plain") is not False,
       "and reads it back after a restart")
    ok(srv.stop() == 0, "clean stop")


run([test_restart_keeps_profiles, test_kill9_during_enrolment,
     test_syscall_fallback])
cleanup(tmp)
