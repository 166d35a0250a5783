// What the browser tests share: TAP lines and Debian's chromium started
// headless with software WebGL (playwright-core, no browser download).
import { spawn } from 'node:child_process';
import { rmSync } from 'node:fs';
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
