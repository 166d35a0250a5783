// Browser test of the camera switch's smoothing (TAP output; issue 22):
// the weights the page estimates from the user's face are smoothed
// (clients/web/lib/camera.js smoothWeights: each step moves 1 - exp(-dt /
// TAU_S) of the way to the estimate, onto it within SNAP) and start from
// the face shown when the switch is turned on. First the function itself,
// in the page, on a step input (up and down, timer ticks on time and late);
// then the page with the real switch on chromium's fake camera playing a
// plain grey video (no face, so after the first estimate the target is
// neutral: a step down from the sliders' happiness 1.0): what the page publishes eases
// down monotonically from 1.0 without a jump (its first send one step from
// 1.0, each send exp(-dt / TAU_S) of the way left for the time dt since the
// one before) and reaches 0; a viewer page shows, render by render, points
// of that curve only, monotonically down to 0. Before that, the view's own
// camera (its damped orbit): after a drag it turns render by render
// without a jump and comes to rest on the drag's turn. Screenshots:
// OUTDIR/smoothing-*.png.
//   node smoothing.test.mjs OUTDIR SOURCE-ROOT SERVER
// (run.sh's arguments: OMOTE_BROWSER_TEST=smoothing.test.mjs)
import { spawnSync } from 'node:child_process';
import { mkdtempSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { done, ok } from './lib.mjs';
import { finish, launchChromium, startDemoServer } from './harness.mjs';

const [outDir, src, serverExe] = process.argv.slice(2);
const store = mkdtempSync(join(tmpdir(), 'omote-smoothing-store-'));
const chromiumDir = mkdtempSync(join(tmpdir(), 'omote-smoothing-chromium-'));
const H = 3;   // happiness in the weights
const until = (page, fn, arg, ms = 120000) => page.waitForFunction(fn, arg, { timeout: ms, polling: 100 });

// The smoothing function on step inputs, run in the page: the sequences
// it gives (per case the weights after each step).
async function stepResponses(page) {
  return page.evaluate(async () => {
    const m = await import('/lib/camera.js');
    const run = (from, to, dts, k = 0) => {
      let w = [0, 0, 0, 0, 0, 0];
      w[k] = from;
      const tgt = w.map(() => 0);
      tgt[k] = to;
      const seq = [];
      for (const dt of dts) { w = m.smoothWeights(w, tgt, dt); seq.push(w[k]); }
      return seq;
    };
    const dt = m.STEP_MS / 1000, ticks = (n) => Array(n).fill(dt);
    return {
      tau: m.TAU_S, dt, snap: m.SNAP,
      up: run(0, 1, ticks(60)), down: run(1, 0, ticks(60), 5),
      // the timer late (a busy page): 50, 400, 50, 2000 ms
      late: run(0, 1, [dt, 0.4, dt, 2]),
      // two steps of 50 ms against one of 100 ms, and a step of 0
      twice: run(0.2, 1.4, [dt, dt]), once: run(0.2, 1.4, [2 * dt]), none: run(0.7, 0, [0]),
    };
  });
}

// The first index where seq reaches `to` exactly (-1: never).
const reaches = (seq, to) => seq.findIndex((v) => v === to);
// Whether seq moves towards `to` monotonically, never past it, from `from`.
const towards = (seq, from, to) => seq.every((v, i) => {
  const prev = i ? seq[i - 1] : from;
  return to > from ? v >= prev && v <= to : v <= prev && v >= to;
});

mkdirSync(outDir, { recursive: true });
let server = null, browser = null;
try {
  // the fake camera's video: two seconds of grey (it loops)
  const grey = join(chromiumDir, 'grey.y4m');
  const ff = spawnSync('ffmpeg', ['-hide_banner', '-loglevel', 'error', '-y', '-f', 'lavfi', '-i', 'color=c=gray:s=320x240:d=2:r=10',
    '-pix_fmt', 'yuv420p', grey], { encoding: 'utf8' });
  if (ff.status !== 0) throw new Error(`ffmpeg (deploy/setup.sh installs it) made no video: ${ff.error ? ff.error.message : ff.stderr}`);
  server = await startDemoServer(serverExe, ['--port', '0', '--store', store, '--web-root', join(src, 'clients/web')]);
  ok(true, 'server prints the page URL', server.url);
  // tall enough for the camera's preview
  browser = await launchChromium(chromiumDir, 1000, 900, ['--use-fake-ui-for-media-stream', '--use-fake-device-for-media-stream',
    `--use-file-for-fake-video-capture=${grey}`]);

  await browser.grantPermissions(['camera'], { origin: new URL(server.url).origin }).catch(() => {});
  const pub = browser.pages()[0] || await browser.newPage();
  await pub.goto(server.url + '&mode=mesh');
  await until(pub, () => window.omote && window.omote.canPublish && window.omote.frames > 0);

  // 1. the function on step inputs
  const R = await stepResponses(pub);
  const a = 1 - Math.exp(-R.dt / R.tau), n = Math.ceil(R.tau / R.dt * Math.log(1 / R.snap)) + 1;
  ok(Math.abs(R.up[0] - a) < 1e-9 && Math.abs(R.down[0] - (1 - a)) < 1e-9,
    `a step input: the first step moves ${(100 * a).toFixed(1)} % of the way (1 - exp(-${R.dt} s / ${R.tau} s)), no jump`,
    `up ${R.up[0].toFixed(4)}, down ${R.down[0].toFixed(4)}`);
  ok(towards(R.up, 0, 1) && towards(R.down, 1, 0), 'up and down: monotonic, never past the target');
  const expUp = R.up.every((v, k) => v === 1 || Math.abs(v - (1 - Math.exp(-(k + 1) * R.dt / R.tau))) < 1e-9);
  ok(expUp, 'up: after k steps 1 - exp(-k dt / tau) of the way (until it snaps)');
  const ru = reaches(R.up, 1), rd = reaches(R.down, 0);
  ok(ru >= 0 && ru < n && rd >= 0 && rd < n && R.up[ru - 1] > 1 - 2 * R.snap / a && R.up[ru - 1] < 1,
    `up and down reach the target exactly within ${n} steps (${(n * R.dt).toFixed(2)} s), snapping from within ${R.snap}`,
    `up after ${ru + 1}, down after ${rd + 1} steps; last before the snap ${R.up[ru - 1]}`);
  ok(towards(R.late, 0, 1) && Math.abs(R.late[1] - (1 - (1 - a) * Math.exp(-0.4 / R.tau))) < 1e-9 && R.late[3] === 1,
    'a late timer (400 ms, 2 s steps) moves as far as the time that passed, never past the target',
    R.late.map((v) => v.toFixed(4)).join(' '));
  ok(Math.abs(R.twice[1] - R.once[0]) < 1e-9 && R.none[0] === 0.7,
    'two steps of 50 ms move as one of 100 ms; a step of 0 s does not move', `${R.twice[1]} ${R.once[0]}`);

  // a viewer page
  const viewer = await browser.newPage();
  await viewer.goto(server.url.replace('token=', 'view=') + '&mode=mesh');
  await until(viewer, () => window.omote && window.omote.ready && window.omote.frames > 0);
  // 2. the view's camera (OrbitControls with damping, lib/view.js): a drag
  // of 100 px in one pointer move turns it by 2 pi 100 / height in all,
  // spread over the renders that follow: render by render the azimuth
  // moves one way only, by less each time, none jumps (the first render
  // shows a small part of the turn), and it approaches the whole turn
  await viewer.bringToFront();
  const az0 = await viewer.evaluate(() => {
    const v = window.omote.view, az = () => Math.atan2(v.camera.position.x - v.controls.target.x, v.camera.position.z - v.controls.target.z);
    window.az = [];
    let r = v.renders;
    const look = () => {
      if (v.renders !== r) { r = v.renders; window.az.push(az()); }
      requestAnimationFrame(look);
    };
    requestAnimationFrame(look);
    return az();
  });
  const box = await viewer.locator('#view canvas').boundingBox();
  const hgt = await viewer.evaluate(() => window.omote.view.renderer.domElement.clientHeight);
  await viewer.mouse.move(box.x + box.width / 3, box.y + box.height / 2);
  await viewer.mouse.down();
  await viewer.mouse.move(box.x + box.width / 3 + 100, box.y + box.height / 2);
  await viewer.mouse.up();
  const turn = -2 * Math.PI * 100 / hgt;
  // until the renders have shown 99 % of it (headless chromium may stop
  // animation frames once the changes fall below what it draws)
  const near = await until(viewer, ([a0, t]) => window.az.length && Math.abs(window.az[window.az.length - 1] - a0 - t) < 0.01 * Math.abs(t),
    [az0, turn], 90000).then(() => true, () => false);
  // the camera now and what its damping has still to apply
  const [now, left] = await viewer.evaluate(() => {
    const v = window.omote.view;
    return [Math.atan2(v.camera.position.x - v.controls.target.x, v.camera.position.z - v.controls.target.z), v.controls._sphericalDelta.theta];
  });
  const az = await viewer.evaluate(() => window.az), moved = az.map((x) => x - az0);
  const steps = moved.map((m, i) => m - (i ? moved[i - 1] : 0)), last = moved[moved.length - 1];
  console.log(`# the view's camera after the drag, per render (deg): ${moved.filter((_, i) => i % 10 === 0).map((m) => (m * 180 / Math.PI).toFixed(2)).join(' ')} (${az.length} renders)`);
  ok(near && Math.abs(now - az0 + left - turn) < 1e-3 * Math.abs(turn),
    'the view\'s camera approaches the whole turn the drag asked for: within 1 % of it, the rest still to come is exactly what is missing',
    `${(last * 180 / Math.PI).toFixed(2)} of ${(turn * 180 / Math.PI).toFixed(2)} deg over ${az.length} renders, ${(left * 180 / Math.PI).toFixed(3)} deg to come`);
  ok(steps.every((d) => d * turn >= 0) && moved.every((m) => Math.abs(m) <= Math.abs(turn) * (1 + 1e-6)),
    'render by render it turns one way only, never past the end');
  ok(Math.abs(moved[0]) > 0 && Math.abs(moved[0]) < 0.25 * Math.abs(turn), 'no jump on the first render: it shows under a quarter of the turn',
    `${(100 * moved[0] / turn).toFixed(1)} %`);
  ok(steps.slice(2).every((d, i) => Math.abs(d) <= Math.abs(steps[i + 1]) * (1 + 1e-6) + 1e-9), 'and by less at every render after it (damping)');

  // 3. the switch in the page: happiness 1.0 from the slider
  await pub.evaluate(() => {
    const s = document.getElementById('w-happiness');
    s.value = '1';
    s.dispatchEvent(new Event('input'));
  });
  ok(await until(viewer, () => window.omote.weights && window.omote.weights[3] === 1, null, 30000).then(() => true, () => false),
    'the viewer shows happiness 1.0 from the slider');
  // what the page publishes (each setWeights) and, per render, what the
  // viewer shows
  await pub.evaluate(() => {
    const p = window.omote.publisherObj, set = p.setWeights.bind(p);
    window.sent = [];
    p.setWeights = (w, t) => {
      const c = window.omote.camera.state;
      window.sent.push([c.ticks, c.dt, Array.from(w), c.target[3]]);
      set(w, t);
    };
  });
  await viewer.evaluate(() => {
    window.shown = [];
    let r = -1;
    const look = () => {
      const o = window.omote;
      if (o.renders !== r) { r = o.renders; window.shown.push(o.weights ? o.weights[3] : NaN); }
      requestAnimationFrame(look);
    };
    look();
  });
  await pub.locator('#camera').check();
  const on = await until(pub, () => window.omote.camera.state.state === 'on', null, 120000).then(() => true, () => false);
  ok(on, 'use my camera: the fake camera and the face model start',
    await pub.evaluate(() => `${window.omote.camera.state.state}: ${document.getElementById('camera-note').textContent}`));
  if (on) {
    await pub.screenshot({ path: join(outDir, 'smoothing-camera-on.png') });
    const reached = await until(pub, () => window.sent.length && window.sent[window.sent.length - 1][2][3] === 0, null, 60000)
      .then(() => true, () => false);
    const sent = await pub.evaluate(() => window.sent);
    const hs = sent.map(([, , w]) => w[H]), targets = sent.map(([, , , t]) => t);
    const st = await pub.evaluate(() => ({ face: window.omote.camera.state.face, estimates: window.omote.camera.state.estimates }));
    console.log(`# sent happiness: ${hs.map((v) => v.toFixed(3)).join(' ')} (${st.estimates} estimates, face ${st.face})`);
    ok(targets.every((t) => t === 0), 'the fake camera\'s grey video has no face: the target is neutral throughout',
      `targets ${[...new Set(targets)].join(' ')}`);
    ok(hs.length > 0 && hs[0] > 0.75 && hs[0] < 1, 'the camera starts from the slider\'s face: its first weights move from 1.0 by one step, no jump to its own',
      `first ${hs[0]}`);
    ok(towards(hs, 1, 0), 'no face: what the page publishes eases down monotonically, never below 0');
    ok(reached, 'and reaches neutral (0, exactly)', `last ${hs[hs.length - 1]} after ${hs.length} sends`);
    // each send against the step's own dt (camera.js's state.dt: the
    // timer's, not this test's clock): exp(-dt / tau) of the distance left,
    // within the 3 decimals sent; sends one smoothing step apart
    let worst = 0, at = '', pairs = 0;
    for (let i = 1; i < sent.length; i++) {
      const dt = sent[i][1], want = hs[i - 1] * Math.exp(-dt / R.tau);
      if (sent[i][0] !== sent[i - 1][0] + 1 || hs[i] === 0) continue;
      pairs++;
      if (Math.abs(hs[i] - want) > worst) {
        worst = Math.abs(hs[i] - want);
        at = `${hs[i - 1]} -> ${hs[i]} in ${(dt * 1000).toFixed(0)} ms, ${want.toFixed(4)} expected`;
      }
    }
    ok(pairs > 0 && worst < 0.0015, 'each send moves exp(-dt / tau) of the way left (dt: the time its step saw since the last)',
      `${pairs} pairs, largest difference ${worst.toFixed(4)}${at ? ': ' + at : ''}`);
    await until(viewer, () => window.omote.weights && window.omote.weights[3] === 0, null, 30000).catch(() => {});
    const shown = (await viewer.evaluate(() => window.shown)).filter((v) => Number.isFinite(v));
    console.log(`# the viewer, per render: ${shown.map((v) => v.toFixed(3)).join(' ')} (${shown.length} renders)`);
    ok(shown[0] === 1 && towards(shown, 1, 0) && shown[shown.length - 1] === 0,
      'the viewer, render by render: from 1.0 down to 0, monotonically', `${shown.length} renders`);
    // (how many of them it draws depends on the machine's load; what it
    // draws is the smoothed curve: nothing in between the page's sends)
    ok(shown.every((v) => v === 1 || hs.some((h) => Math.abs(h - v) < 1e-6)),   // float32 on the wire
      'every render shows weights the page sent (points of the smoothed curve)');
    await viewer.screenshot({ path: join(outDir, 'smoothing-viewer-neutral.png') });
  }
  ok(await pub.evaluate(() => window.omote.errors.length) === 0 && await viewer.evaluate(() => window.omote.errors.length) === 0,
    'no error on either page');
} catch (e) {
  ok(false, `browser run: ${e.message}`);
} finally {
  await finish(browser, server, chromiumDir, store);
}
done();
