// SPDX-License-Identifier: MIT
// Validates one glTF/GLB file with the Khronos glTF-Validator (npm gltf-validator, installed by
// scripts/install-deps.sh under build-tools/) and prints one JSON line:
//   {"numErrors":0,"numWarnings":0,"numInfos":1,"numHints":0,"messages":[...]}
// Usage: node scripts/gltf_validate.mjs FILE [VALIDATOR_DIR]
// External resources are read only from the file's own folder.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import { createRequire } from 'node:module';

const file = process.argv[2];
const here = path.dirname(new URL(import.meta.url).pathname);
const validatorDir = process.argv[3] || path.join(here, '..', 'build-tools', 'node_modules', 'gltf-validator');
const require = createRequire(import.meta.url);
const validator = require(validatorDir);

const folder = path.dirname(path.resolve(file));
const bytes = await readFile(file);
const report = await validator.validateBytes(new Uint8Array(bytes), {
  uri: path.basename(file),
  maxIssues: 100,
  externalResourceFunction: async (uri) => {
    const resolved = path.resolve(folder, decodeURIComponent(uri));
    if (!resolved.startsWith(folder + path.sep)) throw new Error('outside the asset folder');
    return new Uint8Array(await readFile(resolved));
  },
});
const issues = report.issues;
console.log(JSON.stringify({
  numErrors: issues.numErrors,
  numWarnings: issues.numWarnings,
  numInfos: issues.numInfos,
  numHints: issues.numHints,
  messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ''}: ${m.message}`),
}));
