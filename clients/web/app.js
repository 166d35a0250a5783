// omote web client, one avatar: a viewer connection draws it (lib/view.js,
// MESH, BASIS or FRAME), and with the publish token a second connection
// sends the sliders' weights (lib/publish.js). URL parameters:
//   avatar=ID   the avatar (default demo)
//   view=TOKEN  its view token (what the Share button hands out)
//   token=TOKEN or publish=TOKEN  its publish token (a view token in
//               `token` works too: the page is then view-only)
//   mode=mesh|frame|basis|coeffs (default coeffs where WebGL2 is, else
//   mesh), codec=packed|raw (FRAME), coeffs=cpu (COEFFS without the GPU),
//   decode=main (FRAME's Envelopes parsed on the main thread, as before the
//   worker took them: for comparison), refine=0 (MESH, BASIS, COEFFS: the
//   view mesh as sent, its coarse parts not refined)
import { AvatarView } from './lib/view.js';
import { Publisher, buildControls, nextTry } from './lib/publish.js';
import { ERR } from './lib/wire.js';
import { cameraSwitch } from './lib/camera.js';

const q = new URLSearchParams(location.search);
const avatar = q.get('avatar') || 'demo';
const publishToken = q.get('publish') || q.get('token') || '';
let viewToken = q.get('view') || '';
const modes = ['mesh', 'frame', 'basis', 'coeffs'];
// COEFFS (exact, a few hundred bytes a frame, Psi alpha on the GPU) by default
const WEBGL2 = !!document.createElement('canvas').getContext('webgl2');
let mode = modes.includes(q.get('mode')) ? q.get('mode') : WEBGL2 ? 'coeffs' : 'mesh';
const $ = (id) => document.getElementById(id);

// Exposed for tests and the curious.
const state = window.omote = {
  ready: false, frames: 0, lastFrameSeq: 0, sentSeq: 0, canPublish: false, mode,
  latencyMs: null, errors: [], status: '', publisher: 'off', link: null, renders: 0,
};

let view = null, publisher = null, controls = null, camera = null, linkState = { state: 'connecting' };

function setStatus(text, level) {
  const el = $('status');
  if (el.textContent !== text) el.textContent = text;
  el.className = 'status ' + level;
  state.status = text;
  state.statusLevel = level;
}

// One truthful line for the viewer's and the publisher's states.
function render() {
  const st = linkState, p = publisher ? publisher.state : 'none';
  let text, level = 'ok';
  if (st.state === 'connecting') {
    text = view && view.link.backoff ? `reconnecting to ${avatar}: trying now…` : `connecting to ${avatar}…`;
    level = 'warn';
  } else if (st.state === 'retry') {
    level = 'warn';
    if (st.code === ERR.NOT_READY) text = `${avatar} is not ready yet (being precomputed); ${nextTry(st.nextAt)}`;
    else if (st.code === ERR.UNKNOWN_AVATAR) { text = `gone: the server has no avatar '${avatar}'; ${nextTry(st.nextAt)}`; level = 'error'; }
    else text = `reconnecting (${st.message}); ${nextTry(st.nextAt)}`;
  } else if (st.state === 'stopped') {
    text = `refused: ${st.message}`; level = 'error';
  } else {
    const what = `${avatar} (${mode})`;
    if (p === 'publishing') text = `publishing ${what}`;
    else if (p === 'standby') { text = `watching ${what}: another publisher drives it (${publisher.other}); this page publishes once it leaves`; level = 'warn'; }
    else if (p === 'taken') { text = `taken over by another publisher (${publisher.other}); watching ${what} until it leaves`; level = 'warn'; }
    else if (p === 'retry') { text = `watching ${what}; publisher reconnecting, ${nextTry(publisher.link.state.nextAt)}`; level = 'warn'; }
    else if (p === 'connecting' || p === 'asking') { text = `watching ${what}; connecting the publisher…`; level = 'warn'; }
    else if (p === 'failed') { text = `watching ${what}; publishing refused: ${publisher.link.state.message}`; level = 'warn'; }
    else { text = `viewer of ${what}: view-only`; level = 'view'; }
  }
  setStatus(text, level);
  const canTake = p === 'standby' || p === 'taken';
  $('take-over').hidden = !canTake;
  $('take-over').textContent = p === 'taken' ? 'take back' : 'take over';
  const on = p === 'publishing';
  state.canPublish = on;
  controls.setEnabled(on);
  // the camera keeps running through a reconnect, not once taken over
  if (camera) camera.setEnabled(on || p === 'retry' || p === 'connecting');
  $('publish-state').textContent = on ? '(you publish)' : publisher ? '(read-only: following the avatar)' : '(view-only)';
  // a view token is known: `view`, or `token` once refused as publish token
  if (!viewToken && p === 'refused' && q.get('token')) viewToken = q.get('token');
  const share = $('share');
  share.disabled = !viewToken;
  share.title = viewToken ? 'copy a view-only link' : 'this page has no view token: open it from the link the server prints';
}

function shareLink() {
  const u = new URL(location.pathname, location.origin);
  u.searchParams.set('avatar', avatar);
  u.searchParams.set('view', viewToken);
  u.searchParams.set('mode', mode);
  return u.toString();
}

function figures() {
  const v = view, now = performance.now();
  const age = v.lastOutputAt ? (now - v.lastOutputAt) / 1000 : null;
  let lat = '–';
  if (v.latencyMs !== null) lat = v.latencyMs.toFixed(0) + ' ms';
  else if (v.intervalMs !== null) lat = `every ${v.intervalMs.toFixed(0)} ms`;
  $('latency').textContent = lat;
  $('fresh').textContent = age === null ? '–' : age < 1 ? 'now' : age < 90 ? `${age.toFixed(0)} s ago` : `${(age / 60).toFixed(0)} min ago`;
  $('fps').textContent = String(v.renders - (figures.last || 0));
  figures.last = v.renders;
  $('seq').textContent = String(v.lastSeq);
}

function onOutput(o) {
  state.frames = view.outputs;
  state.lastFrameSeq = view.lastSeq;
  state.lastFrameNo = view.lastFrameNo;
  state.weights = o.weights;
  state.latencyMs = view.latencyMs;
  // sliders follow the avatar unless this page drives it
  if (o.weights && !(publisher && publisher.publishing && publisher.touched)) controls.show(o.weights);
}

function keepMode() {
  const u = new URL(location.href);
  u.searchParams.set('mode', mode);
  history.replaceState(null, '', u);
}

function main() {
  $('avatar-name').textContent = avatar;
  controls = buildControls($('controls-box'), (w, t) => { if (publisher) publisher.setWeights(w, t); });
  if (publishToken) {
    camera = state.camera = cameraSwitch($('camera-box'), { onWeights: (w) => {
      controls.show(w);
      if (publisher) publisher.setWeights(w, 0);
    }, current: () => controls.current });
  }
  if (!viewToken && !publishToken) {
    setStatus('no token: open the link omote-server prints (…/?avatar=ID&view=…)', 'error');
    controls.setEnabled(false);
    return;
  }
  view = new AvatarView($('view'), {
    avatar, token: viewToken || publishToken, mode, codec: q.get('codec') === 'raw' ? 'raw' : 'packed',
    coeffs: q.get('coeffs') === 'cpu' ? 'cpu' : 'gpu',
    frameStep: q.get('detail') === '1' ? 1 : 2, decode: q.get('decode') === 'main' ? 'main' : 'worker',
    refine: q.get('refine') !== '0',
    onLink: (st) => {
      linkState = st;
      state.link = st;
      if (st.state === 'open') state.ready = true;
      if (st.state !== 'open' && st.state !== 'connecting') state.ready = false;
      if (controls) render();
    },
    onOutput,
    onRender: () => { state.renders = view.renders; },
  });
  state.view = view;
  Object.defineProperty(state, 'coeffsPath', { get: () => (view.coeffs ? (view.coeffs.gpu ? 'gpu' : 'cpu') : null) });
  state.errors = view.errors;
  state.picture = () => view.picture();
  state.gridToScreen = (c, r) => view.gridToScreen(c, r);
  if (publishToken) {
    publisher = new Publisher({ avatar, token: publishToken, onState: (s) => {
      state.publisher = s;
      render();
    } });
    state.publisherObj = publisher;
    Object.defineProperty(state, 'sentSeq', { get: () => publisher.sentSeq });
    publisher.start();
  }
  $('take-over').addEventListener('click', () => publisher && publisher.takeOver());
  const sel = $('mode');
  sel.value = mode;
  sel.addEventListener('change', () => {
    mode = state.mode = sel.value;
    keepMode();
    view.setMode(mode);
  });
  keepMode();
  $('share').addEventListener('click', async () => {
    const link = shareLink();
    const out = $('share-link');
    out.value = link;
    out.hidden = false;
    out.select();
    try {
      await navigator.clipboard.writeText(link);
      $('share-note').textContent = 'view-only link copied';
    } catch {
      $('share-note').textContent = 'copy the view-only link above';
    }
    state.shared = link;
  });
  $('reset-view').addEventListener('click', () => view.resetView());
  $('fullscreen').addEventListener('click', () => {
    if (document.fullscreenElement) document.exitFullscreen();
    else document.documentElement.requestFullscreen().catch(() => {});
  });
  const panel = $('panel'), fold = $('fold');
  const setFold = (folded) => {
    panel.classList.toggle('folded', folded);
    document.body.classList.toggle('folded', folded);
    fold.setAttribute('aria-expanded', String(!folded));
    fold.textContent = folded ? 'show controls' : 'hide';
  };
  fold.addEventListener('click', () => setFold(!panel.classList.contains('folded')));
  setFold(false);
  setInterval(() => { figures(); render(); }, 1000);
  render();
}
main();
