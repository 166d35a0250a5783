// What the browser tests share: TAP lines and Debian's chromium started
// headless with software WebGL (playwright-core, no browser download).
import { chromium } from 'playwright-core';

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

// A persistent context in `profile` (a fresh directory) of the given size.
export function launchChromium(profile, width, height) {
  return chromium.launchPersistentContext(profile, {
    executablePath: '/usr/bin/chromium', headless: true, viewport: { width, height },
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--no-first-run', '--enable-unsafe-swiftshader', '--use-angle=swiftshader'],
  });
}
