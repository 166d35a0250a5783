#!/usr/bin/env python3
"""What TLS costs the server: a 64 MiB static download over https and over
http (server CPU per GiB, from /proc/PID/stat), then 100 BASIS viewers at
60 Hz over wss for 10 s with `omote load` (server CPU, latency). Figures
only, printed; nothing is asserted. Run it against two builds to compare:

  tests/bench/tls_cost.py build/server/omote-server build/clients/omote

(the certificate is made here with openssl, for 127.0.0.1; the load client
verifies it through SSL_CERT_FILE and uses lws's framing, --deflate, since
its raw one has no TLS)."""
import json
import os
import re
import socket
import ssl
import subprocess
import sys
import tempfile
import time

server, cli = sys.argv[1], sys.argv[2]
src = os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))
tmp = tempfile.mkdtemp(prefix="omote-tls-cost-")
key, cert, web = (os.path.join(tmp, n) for n in ("k.pem", "c.pem", "web"))
subprocess.run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt",
                "ec_paramgen_curve:prime256v1", "-nodes", "-keyout", key,
                "-out", cert, "-days", "1", "-subj", "/CN=127.0.0.1",
                "-addext", "subjectAltName=IP:127.0.0.1"], check=True,
               capture_output=True)
os.makedirs(web)
with open(os.path.join(web, "big.bin"), "wb") as f:
    f.write(os.urandom(64 << 20))
ADMIN = "tls-cost-admin-token-0123456789"


def start(tls):
    args = [server, "--port", "0", "--store", tempfile.mkdtemp(dir=tmp),
            "--no-demo", "--web-root", web]
    if tls:
        args += ["--tls-cert", cert, "--tls-key", key]
    p = subprocess.Popen(args, stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True,
                         env=dict(os.environ, OMOTE_ADMIN_TOKEN=ADMIN))
    while True:
        m = re.search(r"listening on https?://127\.0\.0\.1:(\d+)/",
                      p.stdout.readline())
        if m:
            return p, int(m.group(1))


def cpu(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def download(port, tls):
    s = socket.create_connection(("127.0.0.1", port))
    if tls:
        s = ssl._create_unverified_context().wrap_socket(s)
    s.sendall(b"GET /big.bin HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
    n = 0
    while True:
        b = s.recv(1 << 20)
        if not b:
            break
        n += len(b)
    s.close()
    return n


for tls in (True, False):
    p, port = start(tls)
    download(port, tls)
    c0 = cpu(p.pid)
    n = sum(download(port, tls) for _ in range(5))
    c = cpu(p.pid) - c0
    print(f"{'https' if tls else 'http '}: 5 x 64 MiB, server CPU {c:.2f} s "
          f"({c / (n / 2 ** 30):.2f} s/GiB)")
    if tls:
        out = os.path.join(tmp, "load.json")
        subprocess.run([cli, "load", "--url", f"wss://127.0.0.1:{port}",
                        "--avatars", "1", "--viewers", "100", "--mode",
                        "basis", "--rate", "60", "--duration", "10",
                        "--ramp", "1", "--deflate", "--enroll",
                        os.path.join(src, "core/data/demo/scan.exr"),
                        "--landmarks",
                        os.path.join(src, "core/data/demo/landmarks.tsv"),
                        "--server-pid", str(p.pid), "--json", out],
                       env=dict(os.environ, SSL_CERT_FILE=cert,
                                OMOTE_ADMIN_TOKEN=ADMIN),
                       capture_output=True)
        r = json.load(open(out))
        print(f"wss: 100 BASIS viewers at 60 Hz, 10 s: {r['frames_received']}"
              f" outputs, server CPU {r['server_cpu_s']:.2f} s, p50 "
              f"{r['latency_ms']['p50']:.1f} ms, p99 "
              f"{r['latency_ms']['p99']:.1f} ms")
    p.terminate()
    p.wait()
subprocess.run(["rm", "-rf", tmp])
