// Browser test of the enrolment page (clients/web/enrol.html, issue 21),
// TAP output, against the real omote-server on loopback in Debian's
// chromium driven by playwright-core: the demo's glb (LeePerrySmith.glb)
// and its texture dropped on the page, the 11 proposed points and six
// previews shown, one point dragged (new previews come), a mouth corner
// dragged off the lip line and snapped back onto it, one moved from the
// keyboard and one dragged on the 3-D head, Enrol pressed, the
// server's progress shown, and the view link opened: the new avatar
// streams, and follows an expression sent from the publish link. Screenshots (look at them) and figures go to OUTDIR.
//   node enrol.test.mjs OUTDIR SOURCE-ROOT OMOTE-SERVER
// (web.test.mjs's arguments: run.sh runs it with
// OMOTE_BROWSER_TEST=enrol.test.mjs)
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { randomBytes } from 'node:crypto';
import { ok, note, done, launchChromium } from './harness.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const lps = join(src, 'core/data/third_party/leeperrysmith');
const admin = randomBytes(16).toString('hex');
const store = mkdtempSync(join(tmpdir(), 'omote-enrol-store-'));
const profile = mkdtempSync(join(tmpdir(), 'omote-enrol-chromium-'));

function startServer() {
  return new Promise((resolve, reject) => {
    const proc = spawn(serverExe, ['--port', '0', '--store', store, '--no-demo', '--web-root', join(src, 'clients/web')],
      { stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env, OMOTE_ADMIN_TOKEN: admin } });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`server printed no URL: ${out}`)), 20000);
    const scan = (chunk) => {
      out += chunk;
      const m = out.match(/listening on (http:\/\/\S+)/);
      if (m) { clearTimeout(timer); resolve({ proc, origin: new URL(m[1]).origin, out: () => out }); }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    proc.on('exit', (code) => reject(new Error(`server exited (${code}): ${out}`)));
  });
}

// waits for a state of the page (never a fixed time); false on timeout
const until = (page, fn, arg, ms = 180000) =>
  page.waitForFunction(fn, arg, { timeout: ms, polling: 100 }).then(() => true, () => false);
const shot = (page, name) => page.screenshot({ path: join(outDir, name + '.png'), fullPage: true });

mkdirSync(outDir, { recursive: true });
let server = null, browser = null;
const logs = [];
try {
  server = await startServer();
  ok(true, 'server starts', server.origin);
  browser = await launchChromium(profile, 1100, 900);
  const page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') logs.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => logs.push(`pageerror: ${e.message}`));
  const index = await page.goto(server.origin + '/');
  ok(index.ok() && await page.locator('a[href="enrol.html"]').count() === 1, 'the main page links the enrolment page');
  await page.goto(server.origin + '/enrol.html');
  ok(await until(page, () => window.enrol && window.enrol.ready, null, 20000), 'the enrolment page loads');
  await page.fill('#admin', admin);
  await page.fill('#avatar', 'lps-web');
  await page.check('#flip');

  // drop the glb and its texture, as a person drags both from a folder
  const glb = readFileSync(join(lps, 'LeePerrySmith.glb')), jpg = readFileSync(join(lps, 'Map-COL.jpg'));
  const dt = await page.evaluateHandle(({ glb, jpg }) => {
    const bytes = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
    const d = new DataTransfer();
    d.items.add(new File([bytes(glb)], 'LeePerrySmith.glb', { type: 'model/gltf-binary' }));
    d.items.add(new File([bytes(jpg)], 'Map-COL.jpg', { type: 'image/jpeg' }));
    return d;
  }, { glb: glb.toString('base64'), jpg: jpg.toString('base64') });
  await page.dispatchEvent('#drop', 'drop', { dataTransfer: dt });
  const proposed = await until(page, () => ['proposed', 'error'].includes(window.enrol.state));
  const st = await page.evaluate(() => ({ state: window.enrol.state, error: window.enrol.error,
    points: window.enrol.points.length, ms: window.enrol.proposeMs, server: window.enrol.proposal && window.enrol.proposal.serverMs,
    bytes: window.enrol.proposal && window.enrol.proposal.bytes }));
  if (!ok(proposed && st.state === 'proposed', 'dropping the glb and its texture proposes the points', st.error || st.state)) throw new Error('no proposal');
  ok(st.points === 11, 'the 11 points are shown', `${st.points} points`);
  ok(await until(page, () => window.enrol.previews >= 1), 'the six previews follow', await page.textContent('#preview-state'));
  ok(await page.locator('#previews img').count() === 6, 'six preview pictures');
  note(`propose (glb + 1024 x 1024 texture): ${Math.round(st.ms)} ms in the page, ${Math.round(st.server)} ms on the server, ` +
    `${st.bytes} bytes of scan, image and range; previews ${Math.round(await page.evaluate(() => window.enrol.previewMs))} ms more`);
  const drawn = await page.evaluate(() => {
    const c = document.getElementById('image'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let lit = 0;
    for (let i = 0; i < d.length; i += 4 * 97) if (d[i] + d[i + 1] + d[i + 2] > 150) lit++;
    const g = document.querySelector('#head3d canvas');
    return { lit: lit / (d.length / (4 * 97)), gl: !!g && g.width > 0 };
  });
  ok(drawn.lit > 0.5 && drawn.gl, 'the colour image and the 3-D head are drawn', JSON.stringify(drawn));
  await shot(page, 'enrol-proposed');

  // drag one point (M_l, the left eye's inner corner) 6 px right, 3 down
  const before = await page.evaluate(() => ({ ...window.enrol.points.find((q) => q.name === 'M_l'), previews: window.enrol.previews }));
  let at = await page.evaluate(() => window.enrol.screenOf('M_l'));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await page.mouse.move(at.x + 6, at.y + 3, { steps: 6 });
  await page.mouse.up();
  const after = await page.evaluate(() => window.enrol.points.find((q) => q.name === 'M_l'));
  ok(after.col > before.col + 1 && after.row > before.row + 0.3 && await page.evaluate(() => window.enrol.moved) === 1,
    'dragging M_l moves it', `col ${before.col.toFixed(1)} -> ${after.col.toFixed(1)}, row ${before.row.toFixed(1)} -> ${after.row.toFixed(1)}`);
  ok(await until(page, (p) => window.enrol.previews > p && !document.getElementById('previews').classList.contains('stale'), before.previews),
    'new previews come for the moved point', await page.textContent('#preview-state'));
  note(`previews for the moved point: ${Math.round(await page.evaluate(() => window.enrol.previewMs))} ms in the page`);

  // a mouth corner let go 8 px below the lips snaps back onto the lip line
  const corner = await page.evaluate(() => window.enrol.points.find((q) => q.name === 'mouth_corner_l'));
  at = await page.evaluate(() => window.enrol.screenOf('mouth_corner_l'));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await page.mouse.move(at.x + 1, at.y + 8, { steps: 4 });
  const off = await page.evaluate(() => window.enrol.points.find((q) => q.name === 'mouth_corner_l').row);
  await page.mouse.up();
  const snapped = await page.evaluate(() => {
    const q = window.enrol.points.find((p) => p.name === 'mouth_corner_l');
    return { row: q.row, lip: window.enrol.lipRow(q.col, q.row) };
  });
  ok(off > corner.row + 1 && Number.isInteger(snapped.row) && snapped.row === snapped.lip && Math.abs(snapped.row - corner.row) <= 3,
    'a mouth corner dragged off the lips snaps back to the lip line',
    `row ${corner.row.toFixed(1)}, dragged to ${off.toFixed(1)}, snapped to ${snapped.row}`);
  await until(page, () => !document.getElementById('previews').classList.contains('stale'));

  // the keyboard: p picks the previous point until E_l, three ArrowLeft move it
  const el = await page.evaluate(() => ({ col: window.enrol.points.find((q) => q.name === 'E_l').col, previews: window.enrol.previews }));
  await page.focus('#image');
  for (let i = 0; i < 11 && !/^E_l:/.test(await page.textContent('#selected')); i++) await page.keyboard.press('p');
  for (let i = 0; i < 3; i++) await page.keyboard.press('ArrowLeft');
  ok(await until(page, (p) => window.enrol.previews > p && !document.getElementById('previews').classList.contains('stale'), el.previews) &&
    await page.evaluate((c) => Math.abs(window.enrol.points.find((q) => q.name === 'E_l').col - (c - 3)) < 1e-9, el.col) &&
    await page.evaluate(() => window.enrol.moved) === 3,
  'the keyboard moves a point (p to E_l, then ArrowLeft three times) and previews it', await page.textContent('#selected'));

  // on the 3-D head: N's marker dragged 12 px down follows the surface
  const n0 = await page.evaluate(() => ({ ...window.enrol.points.find((q) => q.name === 'N'), previews: window.enrol.previews }));
  at = await page.evaluate(() => window.enrol.markerOf('N'));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await page.mouse.move(at.x, at.y + 12, { steps: 6 });
  await page.mouse.up();
  const n1 = await page.evaluate(() => window.enrol.points.find((q) => q.name === 'N'));
  ok(n1.row > n0.row + 2 && Math.abs(n1.col - n0.col) < 6 &&
    await until(page, (p) => window.enrol.previews > p && !document.getElementById('previews').classList.contains('stale'), n0.previews),
  'dragging N on the 3-D head moves it down the face and previews it',
  `col ${n0.col.toFixed(1)} -> ${n1.col.toFixed(1)}, row ${n0.row.toFixed(1)} -> ${n1.row.toFixed(1)}`);
  // and back up, where it was proposed
  at = await page.evaluate(() => window.enrol.markerOf('N'));
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  await page.mouse.move(at.x, at.y - 12, { steps: 6 });
  await page.mouse.up();
  const n2 = await page.evaluate(() => window.enrol.points.find((q) => q.name === 'N'));
  ok(Math.abs(n2.row - n0.row) < 2.5 && Math.abs(n2.col - n0.col) < 2.5, 'and back up to about where it was',
    `col ${n2.col.toFixed(1)}, row ${n2.row.toFixed(1)}`);
  await until(page, () => !document.getElementById('previews').classList.contains('stale'));
  await shot(page, 'enrol-dragged');

  // enrol, watch the progress, get the links
  await page.click('#enrol');
  const enrolled = await until(page, () => ['enrolled', 'error'].includes(window.enrol.state));
  const e = await page.evaluate(() => ({ state: window.enrol.state, error: window.enrol.error, links: window.enrol.links,
    progress: window.enrol.progress.map((p) => p[0]), ms: window.enrol.enrolled && window.enrol.enrolled.ms }));
  if (!ok(enrolled && e.state === 'enrolled', 'Enrol enrols the avatar', e.error || e.state)) throw new Error('not enrolled');
  ok(['decode', 'precompute', 'store'].every((s) => e.progress.includes(s)), 'the server\'s progress is shown', e.progress.join(' '));
  ok(/avatar=lps-web&token=[0-9a-f]{32}&view=[0-9a-f]{32}$/.test(e.links.publish) && /avatar=lps-web&view=[0-9a-f]{32}$/.test(e.links.view) &&
    await page.isVisible('#view-link'), 'the publish and view links are shown', e.links.view);
  note(`enrol: ${Math.round(e.ms)} ms in the page`);
  await shot(page, 'enrol-done');

  // the view link: the new avatar streams
  const viewer = await browser.newPage();
  viewer.on('pageerror', (err) => logs.push(`viewer pageerror: ${err.message}`));
  await viewer.goto(e.links.view + '&mode=mesh');
  ok(await until(viewer, () => window.omote && window.omote.ready && window.omote.frames > 0, null, 60000),
    'the view link streams the new avatar', await viewer.evaluate(() => window.omote && window.omote.status));
  // the publish link drives it: the viewer shows the expression sent
  const pub = await browser.newPage();
  pub.on('pageerror', (err) => logs.push(`publisher pageerror: ${err.message}`));
  await pub.goto(e.links.publish + '&mode=mesh');
  await until(pub, () => window.omote && window.omote.canPublish, null, 60000);
  await pub.getByRole('button', { name: 'happily surprised', exact: true }).click();
  await until(pub, () => window.omote.sentSeq > 0, null, 20000);
  const seq = await pub.evaluate(() => window.omote.sentSeq);
  ok(seq > 0 && await until(viewer, (s) => window.omote.lastFrameSeq >= s, seq, 60000),
    'the publish link drives the new avatar: the viewer shows its expression', `seq ${seq}`);
  await until(viewer, () => window.omote.renders > 0);
  await viewer.evaluate(() => new Promise((r) => setTimeout(() => requestAnimationFrame(() => requestAnimationFrame(r)), 600)));
  await shot(viewer, 'enrol-view');
  ok(logs.length === 0, 'no errors in the pages', logs.join(' | '));
} catch (err) {
  ok(false, 'the enrolment page test ran to its end', err.message);
} finally {
  if (browser) await browser.close();
  if (server) {
    const exited = new Promise((r) => { server.proc.removeAllListeners('exit'); server.proc.on('exit', r); });
    server.proc.kill('SIGTERM');
    await exited;
  }
  rmSync(store, { recursive: true, force: true });
  rmSync(profile, { recursive: true, force: true });
  done();
}
