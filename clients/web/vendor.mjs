// Copies the pinned browser libraries (package-lock.json) and the wire
// schema into vendor/, the only place the page loads code from: the
// server serves this folder as is, with no CDN and no build step at run time.
//   npm ci && npm run vendor        (then commit vendor/ if it changed)
//   node vendor.mjs --check         (exit 1 when vendor/ is out of date)
import { readFileSync, writeFileSync, mkdirSync, existsSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const files = [
  ['node_modules/three/build/three.module.js', 'three.module.js'],
  ['node_modules/three/build/three.core.js', 'three.core.js'],
  ['node_modules/three/examples/jsm/controls/OrbitControls.js', 'OrbitControls.js'],
  ['node_modules/three/LICENSE', 'LICENSE.three'],
  ['node_modules/protobufjs/dist/protobuf.min.js', 'protobuf.min.js'],
  ['node_modules/protobufjs/LICENSE', 'LICENSE.protobufjs'],
  ['../../proto/omote.proto', 'omote.proto'],
];
const check = process.argv.includes('--check');
let stale = 0;
mkdirSync(join(here, 'vendor'), { recursive: true });
for (const [from, to] of files) {
  const src = join(here, from), dst = join(here, 'vendor', to);
  const data = readFileSync(src);
  const same = existsSync(dst) && readFileSync(dst).equals(data);
  if (check) {
    if (!same) { console.error(`vendor/${to} differs from ${from}`); stale++; }
  } else if (!same) {
    writeFileSync(dst, data);
    console.log(`vendor/${to} <- ${from}`);
  }
}
process.exit(stale ? 1 : 0);
