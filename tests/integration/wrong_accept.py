"""A WebSocket 'server' on loopback that accepts every upgrade with a
Sec-WebSocket-Accept that is not the key's (RFC 6455 4.2.2), for checking
that a client refuses it. Prints its port, then serves until stdin closes
or 60 s pass."""
import socket
import sys
import threading

WRONG = b"AAAAAAAAAAAAAAAAAAAAAAAAAAA="


def serve(c):
    data = b""
    try:
        while b"\r\n\r\n" not in data:
            d = c.recv(4096)
            if not d:
                return
            data += d
        c.sendall(b"HTTP/1.1 101 Switching Protocols\r\n"
                  b"Upgrade: websocket\r\nConnection: Upgrade\r\n"
                  b"Sec-WebSocket-Accept: " + WRONG + b"\r\n"
                  b"Sec-WebSocket-Protocol: omote.v1\r\n\r\n")
        c.recv(4096)	# until the client gives up
    except OSError:
        pass
    finally:
        c.close()


def main():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(64)
    print(s.getsockname()[1], flush=True)
    threading.Thread(target=lambda: (sys.stdin.read(), s.close()),
                     daemon=True).start()
    s.settimeout(60)
    while True:
        try:
            c, _ = s.accept()
        except OSError:
            return
        threading.Thread(target=serve, args=(c,), daemon=True).start()


main()
