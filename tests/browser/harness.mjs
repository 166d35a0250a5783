// What the browser tests share: TAP lines and Debian's chromium started
// headless with software WebGL (playwright-core, no browser download).
import { spawn } from 'node:child_process';
import { rmSync, writeFileSync } from 'node:fs';
import { chromium } from 'playwright-core';

// Starts omote-server with `args`; resolves with { proc, url } once it
// prints the demo's publish link.
export function startDemoServer(serverExe, args) {
  return new Promise((resolve, reject) => {
    const proc = spawn(serverExe, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`server printed no URL: ${out}`)), 20000);
    const scan = (chunk) => {
      out += chunk;
      const t = out.match(/(http:\/\/\S+\?avatar=demo&token=[0-9a-f]+)/);
      if (t) { clearTimeout(timer); resolve({ proc, url: t[1] }); }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    proc.on('exit', (code) => reject(new Error(`server exited (${code}): ${out}`)));
  });
}

// omote-server with the built-in avatars (store: an empty directory,
// webRoot: clients/web): resolves with the ict avatar's publish and view
// links and the demo's view link.
export function startIctServer(serverExe, store, webRoot) {
  return new Promise((resolve, reject) => {
    const proc = spawn(serverExe, ['--port', '0', '--store', store, '--web-root', webRoot],
      { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`server printed no ict URL: ${out}`)), 60000);
    const scan = (chunk) => {
      out += chunk;
      const t = out.match(/(http:\/\/\S+\/)\?avatar=ict&token=([0-9a-f]+)&view=([0-9a-f]+)/);
      const demo = out.match(/view-only link (http:\/\/\S+\?avatar=demo&view=[0-9a-f]+)/);
      if (t && demo) {
        clearTimeout(timer);
        resolve({ proc, pub: `${t[1]}?avatar=ict&token=${t[2]}`, view: `${t[1]}?avatar=ict&view=${t[3]}`, demo: demo[1] });
      }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    proc.on('exit', (code) => reject(new Error(`server exited (${code}): ${out}`)));
  });
}

// The publisher page pub sets the expression's slider to w (0 .. 1) and
// sends it; resolves once every page of all drew that frame.
export async function sendWeight(pub, all, expression, w) {
  const until = (page, fn, arg) => page.waitForFunction(fn, arg, { timeout: 180000, polling: 100 });
  const before = await pub.evaluate(() => window.omote.sentSeq);
  await pub.evaluate(([e, w]) => {
    const s = document.getElementById(`w-${e}`);
    s.value = String(w);
    s.dispatchEvent(new Event('input'));
  }, [expression, w]);
  await until(pub, (b) => window.omote.sentSeq > b, before);
  const seq = await pub.evaluate(() => window.omote.sentSeq);
  for (const p of all) await until(p, (s) => window.omote.lastFrameSeq >= s, seq);
  await new Promise((r) => setTimeout(r, 1500));   // every page drew it
}

// The ict avatar's pages (server: startIctServer's): the publisher in MESH
// and viewers in FRAME, BASIS, COEFFS on the GPU and on the CPU, and
// extra { name: query } more viewers; resolves once every page drew a
// frame and the publisher can publish, with { pub, pages, all }.
export async function ictPages(browser, server, extra = {}) {
  const until = (page, fn) => page.waitForFunction(fn, null, { timeout: 180000, polling: 100 });
  const open = async (url) => { const p = await browser.newPage(); await p.goto(url); return p; };
  const pub = await open(`${server.pub}&mode=mesh`);
  const pages = {
    FRAME: await open(`${server.view}&mode=frame`),
    MESH: pub,
    BASIS: await open(`${server.view}&mode=basis`),
    'COEFFS (GPU)': await open(`${server.view}&mode=coeffs`),
    'COEFFS (CPU)': await open(`${server.view}&mode=coeffs&coeffs=cpu`),
  };
  for (const [name, q] of Object.entries(extra)) pages[name] = await open(`${server.view}&${q}`);
  const all = Object.values(pages);
  for (const p of all) await until(p, () => window.omote && window.omote.ready && window.omote.frames > 0);
  await until(pub, () => window.omote.canPublish);
  return { pub, pages, all };
}

// The page's canvas as drawn (two animation frames on), written to file.
export async function shootCanvas(p, file) {
  await p.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const b = await p.locator('#view canvas').screenshot();
  writeFileSync(file, b);
  return b;
}

export const tap = { n: 0, failed: 0 };

export function ok(cond, name, detail = '') {
  tap.n++;
  if (!cond) tap.failed++;
  console.log(`${cond ? '' : 'not '}ok ${tap.n} - ${name}${detail ? ' # ' + String(detail).replace(/\n/g, ' ') : ''}`);
  return cond;
}

export const note = (text) => console.log(`# ${text}`);

// Prints the plan and exits: 1 when a check failed.
export function done() {
  console.log(`1..${tap.n}`);
  process.exit(tap.failed ? 1 : 0);
}

// A persistent context in `profile` (a fresh directory) of the given size;
// extra: more chromium switches.
export function launchChromium(profile, width, height, extra = []) {
  return chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width, height },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', ...extra],
  });
}

// The end of a test file's run: the browser closed, the server stopped,
// the temporary directories removed.
export async function finish(browser, server, ...dirs) {
  if (browser) await browser.close();
  if (server) server.proc.kill('SIGTERM');
  for (const d of dirs) rmSync(d, { recursive: true, force: true });
}
