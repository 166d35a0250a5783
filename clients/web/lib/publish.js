// Publishing: the expression sliders and presets, and Publisher, the
// connection that sends them. A page with the publish token does not take
// over blindly: its first Hello asks (Hello.ask_first), and if a publisher
// is connected anywhere (another tab, another device) the server refuses
// with PUBLISHER_EXISTS, naming it; the page waits for the user's "take
// over" (a Hello without ask_first). A page that was publishing takes back
// by itself after a dropped connection or a restart (it was not taken
// over). A page that waits (refused, or taken over) asks again every few
// seconds (a refused Hello costs the server nothing) and publishes as soon
// as the other publisher is gone. It never sends weights the user did not
// set here: until a slider or preset is used the sliders follow what the
// outputs show (and a page taken over forgets what it had set).
import { Link, ROLE, ERR, CLIENT, nowUs } from './wire.js';

export const EXPRESSIONS = ['anger', 'disgust', 'fear', 'happiness', 'sadness', 'surprise'];
export const PRESETS = {
  neutral: [0, 0, 0, 0, 0, 0],
  anger: [1, 0, 0, 0, 0, 0],
  disgust: [0, 1, 0, 0, 0, 0],
  fear: [0, 0, 1, 0, 0, 0],
  happiness: [0, 0, 0, 1, 0, 0],
  sadness: [0, 0, 0, 0, 1, 0],
  surprise: [0, 0, 0, 0, 0, 1],
  'happily surprised': [0, 0, 0, 0.8, 0, 0.8],
  'fearfully surprised': [0, 0, 0.7, 0, 0, 0.7],
  'angrily disgusted': [0.6, 0.7, 0, 0, 0, 0],
  'sadly angry': [0.5, 0, 0, 0, 0.7, 0],
  'broad smile': [0, 0, 0, 1.6, 0, 0],
};

// Publisher states: 'asking' (first Hello, ask_first), 'standby' (a
// publisher is connected: `other` says which; takeOver() to publish),
// 'connecting', 'publishing', 'retry' (link.state.nextAt), 'taken' (taken
// over: `other` says by whom), 'refused' (the token is not the publish
// token), 'failed', 'off'. In 'standby' and 'taken' it asks again every
// RECHECK_MS (Hello.ask_first, the state kept meanwhile).
export const RECHECK_MS = 3000;
export class Publisher {
  constructor({ avatar, token, onState }) {
    Object.assign(this, { avatar, token, onState });
    this.state = 'off';
    this.weights = [0, 0, 0, 0, 0, 0];
    this.touched = false;    // weights set on this page
    this.seq = 0;
    this.sentAt = new Map(); // seq -> client_time_us, the last 256
    this.sentSeq = 0;
    this.pending = null;
    this.other = '';         // the server's words on the other publisher
    this.ask = true;         // the next Hello asks first
    this.link = new Link({
      avatar, hello: () => ({ version: 1, role: ROLE.PUBLISHER, token: this.token, client: CLIENT, askFirst: this.ask }),
      onMessage: (kind, m) => {
        if (kind === 'welcome') {
          this.rechecking = false;
          this.ask = false;   // ours now: a reconnect takes it back
          this.seq = Math.max(this.seq, Number(m.lastSeq || 0));
          this.set('publishing');
          if (this.touched) this.publish(0);   // ours: put them back (a restart forgot them)
        } else if (kind === 'error') {
          this.lastWarning = m.message;
        }
      },
      onState: (st) => {
        if (st.state === 'open') return;
        if (st.state === 'connecting' && this.rechecking) return;   // still waiting, as far as anyone can tell
        this.rechecking = false;
        if (st.state === 'connecting') this.set(this.ask ? 'asking' : 'connecting');
        else if (st.state === 'retry') this.set('retry');
        else if (st.code === ERR.PUBLISHER_EXISTS) { this.other = otherPublisher(st.message); this.wait(); }
        else if (st.code === ERR.TAKEN_OVER) {
          this.other = otherPublisher(st.message);
          this.ask = true;
          this.touched = false;   // what it set is the past: coming back sends nothing
          this.set('taken');
          this.recheckLater();
        }
        else if (st.code === ERR.BAD_TOKEN) this.set('refused');
        else if (st.code) this.set('failed');
      },
    });
  }
  set(state) {
    this.state = state;
    this.onState(state, this.link.state);
  }
  start() {
    this.ask = true;
    this.link.start();
  }
  // refused with PUBLISHER_EXISTS: 'standby' (a 'taken' page stays taken)
  wait() {
    if (this.state !== 'taken') this.set('standby');
    else this.set('taken');
    this.recheckLater();
  }
  // Asks again in RECHECK_MS (0.8-1.2 of it), unless the user acts first.
  recheckLater() {
    clearTimeout(this.recheckTimer);
    this.recheckAt = Date.now() + Math.round(RECHECK_MS * (0.8 + 0.4 * Math.random()));
    this.recheckTimer = setTimeout(() => {
      if (this.state !== 'standby' && this.state !== 'taken') return;
      this.rechecks = (this.rechecks || 0) + 1;
      this.ask = true;
      this.rechecking = true;
      this.link.start();
    }, this.recheckAt - Date.now());
  }
  takeOver() {
    clearTimeout(this.recheckTimer);
    this.rechecking = false;
    if (this.link.ws) this.link.stop('taking over');   // an ask in flight
    this.ask = false;
    this.link.start();
  }
  stop() {
    clearTimeout(this.recheckTimer);
    this.rechecking = false;
    this.link.stop('left');
    this.set('off');
  }
  get publishing() { return this.state === 'publishing'; }
  // The user set these weights (a slider, a preset).
  setWeights(w, transitionMs) {
    this.weights = w.slice();
    this.touched = true;
    this.publish(transitionMs);
  }
  // Coalesces slider drags to one Emotion per 16 ms (not per animation
  // frame: a page busy drawing many tiles must not slow its publishing).
  publish(transitionMs) {
    if (this.pending) { this.pending.transitionMs = Math.max(this.pending.transitionMs, transitionMs); return; }
    this.pending = { transitionMs };
    const wait = Math.max(0, 16 - (performance.now() - (this.lastSend || 0)));
    setTimeout(() => {
      const t = this.pending.transitionMs;
      this.pending = null;
      this.lastSend = performance.now();
      if (!this.publishing) return;
      const s = ++this.seq, now = nowUs();
      if (this.link.send({ emotion: { seq: s, clientTimeUs: now, weights: this.weights.slice(), transitionMs: t } })) {
        this.sentAt.set(s, now);
        if (this.sentAt.size > 256) this.sentAt.delete(this.sentAt.keys().next().value);
        this.sentSeq = s;
      }
    }, wait);
  }
}

// Sliders and presets in `box`; onSet(weights, transitionMs) when the
// user changes them. Returns { show(weights), setEnabled(bool) }.
export function buildControls(box, onSet, idPrefix = 'w-') {
  const current = [0, 0, 0, 0, 0, 0], inputs = [], outs = [];
  const sliders = document.createElement('div');
  sliders.className = 'sliders';
  EXPRESSIONS.forEach((name, k) => {
    const row = document.createElement('div');
    row.className = 'slider';
    const id = idPrefix + name;
    row.innerHTML = `<label for="${id}">${name}</label>` +
      `<input type="range" id="${id}" min="-0.5" max="2" step="0.01" value="0" aria-valuetext="0.00">` +
      `<output for="${id}">0.00</output>`;
    const input = row.querySelector('input'), out = row.querySelector('output');
    input.addEventListener('input', () => {
      current[k] = Number(input.value);
      out.textContent = current[k].toFixed(2);
      input.setAttribute('aria-valuetext', out.textContent);
      onSet(current, 0);
    });
    inputs.push(input); outs.push(out);
    sliders.appendChild(row);
  });
  const presets = document.createElement('div');
  presets.className = 'presets';
  for (const [name, w] of Object.entries(PRESETS)) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = name;
    b.addEventListener('click', () => {
      show(w);
      onSet(current, 300);   // presets ease in
    });
    presets.appendChild(b);
  }
  box.append(sliders, presets);
  function show(w) {
    w.forEach((v, k) => {
      current[k] = v;
      inputs[k].value = String(v);
      outs[k].textContent = v.toFixed(2);
      inputs[k].setAttribute('aria-valuetext', outs[k].textContent);
    });
  }
  function setEnabled(on) {
    box.classList.toggle('readonly', !on);
    for (const el of box.querySelectorAll('input, button')) el.disabled = !on;
  }
  return { show, setEnabled, current };
}

// "in 3 s at 05:40:12" for a next try at `at` (Date.now() ms).
export function nextTry(at) {
  const s = Math.max(0, Math.ceil((at - Date.now()) / 1000));
  return `next try in ${s} s (${new Date(at).toLocaleTimeString([], { hour12: false })})`;
}

// "omote-web/0.2 from 10.0.0.7" from the server's PUBLISHER_EXISTS or
// TAKEN_OVER message (the client in quotes, the address after "from");
// the whole message when it has neither.
export function otherPublisher(message) {
  const m = /'([^']*)' from ([^,)\s]+)/.exec(message || '');
  return m ? `${m[1] || 'a client'} from ${m[2]}` : String(message || '');
}
