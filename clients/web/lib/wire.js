// The wire, shared by the pages: the Envelope codec (protobufjs over the
// vendored proto/omote.proto) and Link, one WebSocket to an avatar that
// says truthfully what it is doing and retries with backoff when retrying
// can help (dropped connection, NOT_READY, a restart, limits).
import { OMOTE_PROTO } from '../vendor/omote-proto.js';

export const ROLE = { PUBLISHER: 1, VIEWER: 2 };
export const MODE = { frame: 1, mesh: 2, basis: 3, coeffs: 4 };
export const FRAME_RAW = 0, FRAME_PACKED = 1;
export const ERR = {
  BAD_MESSAGE: 1, UNEXPECTED_MESSAGE: 2, BAD_VERSION: 3, BAD_AVATAR_ID: 4, UNKNOWN_AVATAR: 5, BAD_TOKEN: 6,
  RATE_LIMITED: 9, NOT_READY: 10, PUBLISHER_EXISTS: 11, TOO_MANY_VIEWERS: 12, TOO_MANY_CONNECTIONS: 13,
  TAKEN_OVER: 18, SLOW_CONSUMER: 19, SHUTTING_DOWN: 20, INTERNAL: 21, BAD_MODE: 22,
};
export const CLIENT = 'omote-web/0.2';

let Envelope = null;
export function envelope() {
  if (!Envelope) Envelope = protobuf.parse(OMOTE_PROTO).root.lookupType('omote.v1.Envelope');
  return Envelope;
}
export function encode(obj) {
  const E = envelope();
  return E.encode(E.create(obj)).finish();
}
export function decode(buf) {
  const env = envelope().decode(new Uint8Array(buf));
  return [env.msg, env[env.msg]];
}
export function wsUrl(avatar) {
  const scheme = location.protocol === 'https:' ? 'wss:' : 'ws:';
  return `${scheme}//${location.host}/v1/avatars/${encodeURIComponent(avatar)}`;
}
export const nowUs = () => Math.round((performance.timeOrigin + performance.now()) * 1000);

// Fatal errors after which trying again can work, and the first delay (ms).
const RETRY_FIRST = {
  [ERR.NOT_READY]: 1000, [ERR.SHUTTING_DOWN]: 1000, [ERR.SLOW_CONSUMER]: 1000,
  [ERR.TOO_MANY_VIEWERS]: 5000, [ERR.TOO_MANY_CONNECTIONS]: 5000, [ERR.INTERNAL]: 5000,
  [ERR.UNKNOWN_AVATAR]: 10000,
};
export const BACKOFF_MAX_MS = 15000;
// UNEXPECTED_MESSAGE before the Welcome: the server's --hello-timeout ran
// out before this page's Hello came (its first message: a page starved by
// a busy host, a laptop waking up); retried as a dropped connection.
const LATE_HELLO_MS = 1000;

// States a Link reports (onState({ state, code, message, nextAt })):
//   connecting  the socket is opening / Hello sent
//   open        Welcome received
//   retry       closed or refused; the next try is at nextAt (ms, Date.now())
//   stopped     refused for good (code says why) or closed by us
//
// route(ArrayBuffer), optional: sees each binary message first and returns
// true when it took it (FRAME views hand their Frames to a worker unparsed).
export class Link {
  constructor({ avatar, hello, onMessage, onState, route }) {
    Object.assign(this, { avatar, hello, onMessage, onState, route });
    this.ws = null;
    this.timer = 0;
    this.backoff = 0;
    this.stopped = true;
    this.state = { state: 'stopped', code: 0, message: 'not started' };
  }
  set(st) {
    this.state = st;
    this.onState(st);
  }
  start() {
    this.stopped = false;
    this.backoff = 0;
    this.connect();
  }
  connect() {
    clearTimeout(this.timer);
    if (this.stopped) return;
    const ws = this.ws = new WebSocket(wsUrl(this.avatar), 'omote.v1');
    ws.binaryType = 'arraybuffer';
    this.refusal = null;
    let welcomed = false;
    this.set({ state: 'connecting', code: 0, message: '' });
    ws.onopen = () => ws.send(encode({ hello: this.hello() }));
    ws.onmessage = (ev) => {
      if (this.ws !== ws || typeof ev.data === 'string') return;
      if (this.route && this.route(ev.data)) return;
      let kind, msg;
      try {
        [kind, msg] = decode(ev.data);
      } catch (e) {
        this.onMessage('undecodable', { message: e.message });
        return;
      }
      if (kind === 'error' && msg.fatal) {
        this.refusal = msg;   // the close that follows says what next
        return;
      }
      if (kind === 'welcome') {
        welcomed = true;
        this.backoff = 0;
        this.set({ state: 'open', code: 0, message: '' });
      }
      this.onMessage(kind, msg);
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      const r = this.refusal;
      if (this.stopped) return;
      const late = r && r.code === ERR.UNEXPECTED_MESSAGE && !welcomed;
      if (r && !(r.code in RETRY_FIRST) && !late) {
        this.stopped = true;
        this.set({ state: 'stopped', code: r.code, message: r.message });
        return;
      }
      const first = late ? LATE_HELLO_MS : r ? RETRY_FIRST[r.code] : 500;
      this.backoff = this.backoff ? Math.min(this.backoff * 2, BACKOFF_MAX_MS) : first;
      const d = Math.round(this.backoff * (0.8 + 0.4 * Math.random()));
      this.timer = setTimeout(() => this.connect(), d);
      this.set({ state: 'retry', code: r ? r.code : 0, nextAt: Date.now() + d,
        message: r ? r.message : (ev.reason || `connection closed (${ev.code})`) });
    };
  }
  send(obj) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN && this.state.state === 'open') {
      this.ws.send(encode(obj));
      return true;
    }
    return false;
  }
  stop(message = 'closed') {
    this.stopped = true;
    clearTimeout(this.timer);
    const ws = this.ws;
    this.ws = null;
    if (ws) ws.close();
    this.set({ state: 'stopped', code: 0, message });
  }
  restart() {
    this.stop('restarting');
    this.start();
  }
}
