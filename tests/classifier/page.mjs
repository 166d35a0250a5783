// The judges' browser, shared by classify.mjs and ablate.mjs: Debian's
// chromium headless, and a page on an origin that nothing outside answers:
// every request is served from disk by fileFor(pathname) (a path; null for
// the blank page; undefined: 404) or refused.
import { readFileSync, existsSync } from 'node:fs';
import { extname } from 'node:path';

export const ORIGIN = 'http://classifier.invalid';
export const LAUNCH = { executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--disable-component-update', '--no-first-run'] };
const TYPES = { '.js': 'text/javascript', '.json': 'application/json', '.bin': 'application/octet-stream',
  '.png': 'image/png', '.html': 'text/html' };

export async function offlinePage(browser, fileFor) {
  const page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') console.error(`page: ${m.text()}`); });
  page.on('pageerror', (e) => console.error(`page error: ${e.message}`));
  await page.route('**/*', async (route) => {
    const url = new URL(route.request().url());
    if (url.origin !== ORIGIN) return route.abort();
    const file = fileFor(url.pathname);
    if (file === null) return route.fulfill({ status: 200, contentType: 'text/html', body: '<!doctype html><title>classifier</title>' });
    if (!file || !existsSync(file)) return route.fulfill({ status: 404, body: 'not found' });
    return route.fulfill({ status: 200, contentType: TYPES[extname(file)] || 'application/octet-stream',
      body: readFileSync(file) });
  });
  await page.goto(ORIGIN + '/');
  return page;
}
