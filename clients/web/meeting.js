// omote meeting: a grid of avatars, each tile its own viewer connection
// (lib/view.js), your own tile driven by the sliders (lib/publish.js).
// A meeting is a list of avatars with view tokens, and at most one with
// its publish token (yours), given in the URL:
//   meeting.html?tile=ID:VIEWTOKEN[:NAME]&tile=...&me=ID:PUBLISHTOKEN[:NAME]&mode=mesh
// or in a small JSON file the server serves from its web root:
//   meeting.html?config=team.json
//   { "title": "stand-up", "mode": "mesh",
//     "tiles": [ { "avatar": "demo", "view": "<token>", "name": "Ada" },
//                { "avatar": "bob", "publish": "<token>", "name": "me" } ] }
// Tiles join (the form in the header) and leave (their x) without a reload;
// the URL follows, so it can be copied (your publish token stays in it:
// share single tiles' view links, not this URL).
import { AvatarView, loopStats } from './lib/view.js';
import { Publisher, buildControls, nextTry } from './lib/publish.js';
import { ERR } from './lib/wire.js';

const $ = (id) => document.getElementById(id);
const q = new URLSearchParams(location.search);
const modes = ['mesh', 'frame', 'basis'];
const ID = /^[a-z0-9_-]{1,64}$/, TOKEN = /^[0-9a-f]{32}$/;
const tiles = [];
let mode = modes.includes(q.get('mode')) ? q.get('mode') : 'mesh';
let title = 'omote meeting';
let me = null;     // { tile, publisher, controls }
const problems = [];

const state = window.omote = { tiles, problems, me: null, loopStats };

// A tile description checked: { avatar, token, name, own } or a message.
function check(t, where) {
  if (!t || typeof t !== 'object') return `${where}: not an object`;
  const own = !!t.publish;
  const token = own ? t.publish : t.view;
  if (typeof t.avatar !== 'string' || !ID.test(t.avatar)) return `${where}: avatar ${JSON.stringify(t.avatar)} is not 1..64 of [a-z0-9_-]`;
  if (typeof token !== 'string' || !TOKEN.test(token)) return `${where}: ${own ? 'publish' : 'view'} token of '${t.avatar}' is not 32 lowercase hex digits`;
  if (t.name !== undefined && (typeof t.name !== 'string' || t.name.length > 40)) return `${where}: name of '${t.avatar}' is not a string of at most 40 characters`;
  return { avatar: t.avatar, token, name: t.name || t.avatar, own };
}

function fromParam(v, own, where) {
  const [avatar, token, ...name] = v.split(':');
  return check({ avatar, [own ? 'publish' : 'view']: token, name: name.length ? name.join(':') : undefined }, where);
}

function linkText(st) {
  switch (st.state) {
    case 'open': return ['live', ''];
    case 'connecting': return ['connecting…', 'warn'];
    case 'retry':
      if (st.code === ERR.NOT_READY) return [`not ready; ${nextTry(st.nextAt)}`, 'warn'];
      if (st.code === ERR.UNKNOWN_AVATAR) return [`gone; ${nextTry(st.nextAt)}`, 'error'];
      return [`reconnecting; ${nextTry(st.nextAt)}`, 'warn'];
    default: return [`refused: ${st.message}`, 'error'];
  }
}

function addTile(t) {
  if (t.own && me) { problems.push(`only one tile can be yours: '${t.avatar}' joins as a viewer`); t.own = false; }
  const el = document.createElement('div');
  el.className = 'tile' + (t.own ? ' own' : '');
  el.innerHTML = '<div class="canvas"></div><div class="bar"><span class="name"></span>' +
    '<span class="tstatus" role="status"></span><span class="fresh"></span>' +
    '<button type="button" class="leave" title="leave">×</button></div>';
  el.querySelector('.name').textContent = t.name;
  el.querySelector('.leave').setAttribute('aria-label', `remove ${t.name}`);
  $('grid').appendChild(el);
  const tile = { ...t, el, link: { state: 'connecting' } };
  const statusEl = el.querySelector('.tstatus');
  tile.paint = () => {
    let [text, level] = linkText(tile.link);
    if (tile.own && me && me.publisher && tile.link.state === 'open') {
      const p = me.publisher.state;
      text = p === 'publishing' ? 'you (publishing)' : p === 'taken' ? 'you: taken over elsewhere' :
        p === 'standby' ? `you: ${me.publisher.other} publishes` : `you: publisher ${p}`;
      if (p !== 'publishing') level = 'warn';
    }
    statusEl.textContent = text;
    statusEl.className = 'tstatus ' + level;
    tile.statusText = text;
    const v = tile.view;
    if (!v) return;
    const age = v.lastOutputAt ? (performance.now() - v.lastOutputAt) / 1000 : null;
    el.querySelector('.fresh').textContent = age === null ? '' :
      (v.latencyMs !== null ? `${v.latencyMs.toFixed(0)} ms · ` : '') + (age < 1 ? 'now' : `${age.toFixed(0)} s ago`);
  };
  tile.view = new AvatarView(el.querySelector('.canvas'), {
    avatar: t.avatar, token: t.token, mode, light: true,
    onLink: (st) => { tile.link = st; tile.paint(); },
    onOutput: (o) => {
      if (tile.own && o.weights && !(me.publisher.publishing && me.publisher.touched)) me.controls.show(o.weights);
    },
  });
  el.querySelector('.leave').addEventListener('click', () => removeTile(tile));
  tiles.push(tile);
  if (t.own) {
    me = { tile };
    state.me = me;
    $('me').hidden = false;
    me.controls = buildControls($('me-controls'), (w, ms) => me.publisher.setWeights(w, ms));
    me.publisher = new Publisher({ avatar: t.avatar, token: t.token, onState: (s) => {
      $('me-state').textContent = s === 'publishing' ? '(publishing)' : `(${s})`;
      me.controls.setEnabled(s === 'publishing');
      tile.paint();
    } });
    me.publisher.start();
  }
  layout();
  return tile;
}

function removeTile(tile) {
  const i = tiles.indexOf(tile);
  if (i < 0) return;
  tiles.splice(i, 1);
  tile.view.destroy();
  tile.el.remove();
  if (tile.own) {
    me.publisher.stop();
    $('me-controls').textContent = '';
    $('me').hidden = true;
    me = state.me = null;
  }
  layout();
}

// As square a grid as the tiles allow; the URL follows the tiles.
function layout() {
  const n = Math.max(tiles.length, 1), cols = Math.ceil(Math.sqrt(n)), rows = Math.ceil(n / cols);
  const g = $('grid');
  g.style.gridTemplateColumns = `repeat(${cols}, minmax(0, 1fr))`;
  g.style.gridTemplateRows = `repeat(${rows}, minmax(0, 1fr))`;
  $('summary').textContent = `${tiles.length} in the meeting` + (problems.length ? ` · ${problems.join('; ')}` : '');
  if (q.get('config')) return;   // the file is the meeting
  const u = new URL(location.pathname, location.origin);
  for (const t of tiles) u.searchParams.append(t.own ? 'me' : 'tile', `${t.avatar}:${t.token}` + (t.name !== t.avatar ? `:${t.name}` : ''));
  u.searchParams.set('mode', mode);
  history.replaceState(null, '', u);
}

async function main() {
  let list = [];
  const config = q.get('config');
  if (config) {
    try {
      const url = new URL(config, location.href);
      if (url.origin !== location.origin) throw new Error('not on this server');
      const r = await fetch(url);
      if (!r.ok) throw new Error(`HTTP ${r.status}`);
      const j = await r.json();
      if (!j || !Array.isArray(j.tiles)) throw new Error('no "tiles" array');
      if (typeof j.title === 'string') title = j.title.slice(0, 80);
      if (modes.includes(j.mode) && !q.get('mode')) mode = j.mode;
      j.tiles.forEach((t, i) => list.push(check(t, `${config}: tiles[${i}]`)));
    } catch (e) {
      problems.push(`meeting file ${config}: ${e.message}`);
    }
  }
  q.getAll('tile').forEach((v, i) => list.push(fromParam(v, false, `tile ${i + 1}`)));
  q.getAll('me').forEach((v) => list.push(fromParam(v, true, 'me')));
  $('title').textContent = title;
  document.title = title;
  for (const t of list) {
    if (typeof t === 'string') problems.push(t);
    else addTile(t);
  }
  $('join').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const t = check({ avatar: $('join-avatar').value.trim(), view: $('join-token').value.trim(),
      name: $('join-name').value.trim() || undefined }, 'join');
    problems.length = 0;
    if (typeof t === 'string') problems.push(t);
    else { addTile(t); $('join').reset(); }
    layout();
  });
  layout();
  setInterval(() => { for (const t of tiles) t.paint(); }, 1000);
}
main();
