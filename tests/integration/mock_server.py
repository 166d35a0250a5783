#!/usr/bin/python3
"""A stand-in for omote-server that speaks proto/omote.proto on a tiny
synthetic head (an ellipsoid on a 64 x 56 cylinder grid), so the clients
and the web page can be developed and tested without the real synthesis.
Prints "omote-server: listening on http://127.0.0.1:PORT/" like the real one.
  mock_server.py PROTO_DIR WEB_ROOT [--port 0]"""
import asyncio, math, os, struct, subprocess, sys, tempfile, http, mimetypes

proto_dir, web_root = sys.argv[1], sys.argv[2]
port = int(sys.argv[sys.argv.index('--port') + 1]) if '--port' in sys.argv else 0
gen = tempfile.mkdtemp()
subprocess.run(['protoc', '--proto_path=' + proto_dir, '--python_out=' + gen,
                os.path.join(proto_dir, 'omote.proto')], check=True)
sys.path.insert(0, gen)
import omote_pb2 as pb  # noqa: E402
import websockets  # noqa: E402

COLS, ROWS, PITCH, TOP = 64, 56, 4.0, 110.0
UNIT_R, UNIT_M = 0.1, 0.01
ADMIN = os.environ.get('OMOTE_ADMIN_TOKEN', 'a' * 32)
avatars = {'demo': ('1' * 32, '2' * 32)}
rooms = {}   # id -> {'viewers': set, 'w': [6], 'seq', 'ct', 'frame_no'}


def neutral_range(c, r):
    th = (c - COLS / 2) * 2 * math.pi / COLS
    y = TOP - r * PITCH
    e = 1 - (y / 120.0) ** 2
    return 0 if e <= 0 else 80 * math.sqrt(e) * (1 + 0.15 * math.cos(th))


def disp(w, c, r):
    """Displacement (dx, dy, dz) mm of grid pixel (c, r) for weights w."""
    mc, mr = COLS / 2, 40
    d = math.hypot(c - mc, r - mr)
    if d > 8:
        return (0.0, 0.0, 0.0)
    f = (8 - d) / 8
    side = (c - mc) / 8
    return (side * 4 * w[3] * f, 6 * (w[3] - w[4]) * f * abs(side) + 3 * w[5] * f * (r - mr) / 8,
            2 * w[5] * f)


def point(c, r, rho):
    th = (c - COLS / 2) * 2 * math.pi / COLS
    return (rho * math.sin(th), TOP - r * PITCH, rho * math.cos(th))


def skin(c, r):
    if abs(r - 40) < 1 and abs(c - COLS / 2) < 6:
        return (120, 40, 40)
    return (224, 172, 140)


VC = COLS * ROWS
positions = b''.join(struct.pack('<3f', *point(c, r, neutral_range(c, r)))
                     for r in range(ROWS) for c in range(COLS))
uvs = b''.join(struct.pack('<2f', c / (COLS - 1), r / (ROWS - 1))
               for r in range(ROWS) for c in range(COLS))
idx = []
for r in range(ROWS - 1):
    for c in range(COLS - 1):
        a, b, d, e = r * COLS + c, r * COLS + c + 1, (r + 1) * COLS + c, (r + 1) * COLS + c + 1
        if neutral_range(c, r) and neutral_range(c, r + 1):
            idx += [a, d, b, b, d, e]
indices = struct.pack('<%dI' % len(idx), *idx)
texture = bytes(v for r in range(ROWS) for c in range(COLS) for v in skin(c, r))


def mesh_init(mode):
    m = pb.MeshInit(vertex_count=VC, positions=positions, uvs=uvs, indices=indices,
                    texture_width=COLS, texture_height=ROWS, texture=texture,
                    mesh_unit_mm=UNIT_M)
    if mode == pb.BASIS:
        for k in range(6):
            w = [0] * 6
            w[k] = 1
            m.basis.append(b''.join(struct.pack('<3f', *disp(w, c, r))
                                    for r in range(ROWS) for c in range(COLS)))
    return pb.Envelope(mesh_init=m)


def output(room, mode, key):
    w, seq, ct = room['w'], room['seq'], room['ct']
    fn = room['frame_no']
    if mode == pb.FRAME:
        rng, rgb = bytearray(), bytearray()
        for r in range(ROWS):
            for c in range(COLS):
                rho = neutral_range(c, r)
                if rho:
                    rho += disp(w, c, r)[2]
                rng += struct.pack('<H', int(rho / UNIT_R))
                rgb += bytes(skin(c, r))
        return pb.Envelope(frame=pb.Frame(seq=seq, client_time_us=ct, frame_no=fn, key=True,
                                          width=COLS, height=ROWS, range=bytes(rng),
                                          rgb=bytes(rgb), weights=w))
    if mode == pb.BASIS:
        return pb.Envelope(basis_weights=pb.BasisWeights(seq=seq, client_time_us=ct,
                                                         frame_no=fn, weights=w))
    vs, vals = bytearray(), bytearray()
    for r in range(ROWS):
        for c in range(COLS):
            d = disp(w, c, r)
            if any(d):
                vs += struct.pack('<I', r * COLS + c)
                vals += struct.pack('<3h', *(int(round(x / UNIT_M)) for x in d))
    return pb.Envelope(mesh_delta=pb.MeshDelta(seq=seq, client_time_us=ct, frame_no=fn,
                                               base_frame_no=0, key=True, vertices=bytes(vs),
                                               values=bytes(vals), weights=w))


async def send_error(ws, code, msg):
    await ws.send(pb.Envelope(error=pb.Error(code=code, message=msg, fatal=True))
                  .SerializeToString())
    await ws.close(1008)


async def admin(ws):
    env = pb.Envelope.FromString(await ws.recv())
    e = env.enroll
    if e.admin_token != ADMIN:
        return await send_error(ws, pb.BAD_TOKEN, 'wrong admin token')
    if not e.scan:
        return await send_error(ws, pb.BAD_SCAN, 'scan: empty')
    for f in (0.25, 0.5, 1.0):
        await ws.send(pb.Envelope(progress=pb.Progress(stage='precompute', fraction=f))
                      .SerializeToString())
        await asyncio.sleep(0.05)
    avatars[e.avatar] = (os.urandom(16).hex(), os.urandom(16).hex())
    await ws.send(pb.Envelope(enrolled=pb.Enrolled(
        avatar=e.avatar, publish_token=avatars[e.avatar][0],
        view_token=avatars[e.avatar][1], region_vertices=VC)).SerializeToString())
    await ws.close()


async def handler(ws, path):
    if path == '/v1/admin':
        return await admin(ws)
    aid = path.rsplit('/', 1)[-1]
    if aid not in avatars:
        return await send_error(ws, pb.UNKNOWN_AVATAR, 'no avatar ' + aid)
    h = pb.Envelope.FromString(await ws.recv()).hello
    pub_tok, view_tok = avatars[aid]
    if h.token not in ((pub_tok,) if h.role == pb.PUBLISHER else (pub_tok, view_tok)):
        return await send_error(ws, pb.BAD_TOKEN, 'wrong token')
    room = rooms.setdefault(aid, {'viewers': set(), 'w': [0.0] * 6, 'seq': 0, 'ct': 0,
                                  'frame_no': 1})
    mode = h.mode or pb.MESH
    await ws.send(pb.Envelope(welcome=pb.Welcome(
        version=1, avatar=aid, role=h.role, mode=mode, cols=COLS, rows=ROWS,
        pitch_mm=PITCH, top_y_mm=TOP, range_unit_mm=UNIT_R, mesh_unit_mm=UNIT_M, fps=30,
        last_seq=room['seq'], server_id='mock')).SerializeToString())
    if h.role == pb.VIEWER:
        if mode != pb.FRAME:
            await ws.send(mesh_init(mode).SerializeToString())
        await ws.send(output(room, mode, True).SerializeToString())
        room['viewers'].add((ws, mode))
        try:
            async for msg in ws:
                pass
        finally:
            room['viewers'].discard((ws, mode))
        return
    async for msg in ws:
        em = pb.Envelope.FromString(msg).emotion
        room.update(w=list(em.weights), seq=em.seq, ct=em.client_time_us)
        room['frame_no'] += 1
        for v, m in list(room['viewers']):
            try:
                await v.send(output(room, m, True).SerializeToString())
            except websockets.ConnectionClosed:
                pass


async def http_files(path, headers):
    if headers.get('Upgrade', '').lower() == 'websocket':
        return None
    p = path.split('?')[0]
    if p == '/healthz':
        return http.HTTPStatus.OK, [], b'ok\n'
    f = os.path.abspath(os.path.join(web_root, p.lstrip('/') or 'index.html'))
    if not f.startswith(os.path.abspath(web_root)) or not os.path.isfile(f):
        return http.HTTPStatus.NOT_FOUND, [], b'not found\n'
    ctype = mimetypes.guess_type(f)[0] or 'application/octet-stream'
    if f.endswith('.js'):
        ctype = 'text/javascript'
    return http.HTTPStatus.OK, [('Content-Type', ctype)], open(f, 'rb').read()


async def main():
    async with websockets.serve(handler, '127.0.0.1', port, subprotocols=['omote.v1'],
                                process_request=http_files, max_size=64 << 20) as srv:
        p = srv.sockets[0].getsockname()[1]
        print('omote-server: listening on http://127.0.0.1:%d/' % p, flush=True)
        print('omote-server: open http://127.0.0.1:%d/?avatar=demo&token=%s'
              % (p, avatars['demo'][0]), flush=True)
        await asyncio.Future()

asyncio.run(main())
