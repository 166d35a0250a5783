"""Issue 23's finding 7, checked the same way on plain HTTP
(test_hardening.py) and inside TLS (test_hardening_tls.py): what lws would
drop without a word gets a status from front.c."""
import socket
import ssl

from omote_test import ok

UPGRADE = (b"GET /v1/avatars/fx HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\n"
           b"Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
           b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n")


def tls_socket(port, timeout=20):
    """A TLS connection verified against the default trust (the test's
    certificate through SSL_CERT_FILE)."""
    raw = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    return ssl.create_default_context().wrap_socket(
        raw, server_hostname="127.0.0.1")


def raw_http(server, request, timeout=20, tls=False):
    """Sends raw bytes (inside TLS with tls=True); returns the whole
    answer, until the server closes."""
    s = tls_socket(server.port, timeout) if tls else \
        socket.create_connection(("127.0.0.1", server.port), timeout=timeout)
    try:
        try:
            s.sendall(request)
        except (BrokenPipeError, ConnectionResetError, ssl.SSLError):
            pass        # it answered and closed while we were still sending
        got = b""
        while True:
            try:
                b = s.recv(65536)
            except (ConnectionResetError, socket.timeout, ssl.SSLError):
                break
            if not b:
                break
            got += b
        return got
    finally:
        s.close()


def status(answer):
    line = answer.split(b"\r\n", 1)[0].decode("latin-1")
    parts = line.split(" ", 2)
    return int(parts[1]) if len(parts) > 1 and parts[1].isdigit() else None


def check_http_answers(server, tls=False):
    """414 for a 100 kB URL, 431 for 1,000 (and 70) headers, HEAD /healthz
    200 with no body, 400 with the reason for an upgrade with an unknown
    subprotocol or none."""
    on = "https: " if tls else ""

    def send(request):
        return raw_http(server, request, tls=tls)
    a = send(b"GET /" + b"a" * 100000 + b" HTTP/1.1\r\nHost: x\r\n\r\n")
    ok(status(a) == 414, on + "a 100 kB URL is 414 URI Too Long", a[:120])
    a = send(b"GET /healthz HTTP/1.1\r\nHost: x\r\n" +
             b"".join(b"X-H%d: v\r\n" % i for i in range(1000)) + b"\r\n")
    ok(status(a) == 431, on + "1,000 headers are 431 Request Header Fields "
       "Too Large", a[:120])
    a = send(b"GET /healthz HTTP/1.1\r\nHost: x\r\n" +
             b"".join(b"X-H%d: v\r\n" % i for i in range(70)) + b"\r\n")
    ok(status(a) == 431, on + "70 headers (over 64) are 431 too", a[:120])
    a = send(b"HEAD /healthz HTTP/1.1\r\nHost: x\r\n\r\n")
    ok(status(a) == 200 and b"Content-Length: 3" in a and
       a.endswith(b"\r\n\r\n"), on + "HEAD /healthz is 200 with no body", a)
    a = send(UPGRADE + b"Sec-WebSocket-Protocol: chat, mqtt\r\n\r\n")
    ok(status(a) == 400 and b"subprotocol 'chat, mqtt' is unknown" in a,
       on + "an upgrade with an unknown subprotocol is 400 with the reason",
       a)
    a = send(UPGRADE + b"\r\n")
    ok(status(a) == 400 and b"needs Sec-WebSocket-Protocol: omote.v1" in a,
       on + "an upgrade with no subprotocol is 400", a)
    st, body = server.http("/healthz")
    ok(st == 200, on + "GET /healthz still 200 (lws)", f"{st} {body}")
