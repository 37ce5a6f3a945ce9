// SPDX-License-Identifier: MIT
// Validates one glTF/GLB file with the Khronos glTF-Validator (npm gltf-validator, installed by
// scripts/install-deps.sh under build-tools/) and prints one JSON line:
//   {"numErrors":0,"numWarnings":0,"numInfos":1,"numHints":0,"messages":[...]}
// Usage: node scripts/gltf_validate.mjs FILE [VALIDATOR_DIR]
// External resources are read only from the file's own folder. Other scripts import
// validateFile (scripts/gltf_readback.mjs).
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

// The validator's summary of `file`: issue counts and one line per message.
export async function validateFile(file, validatorDir) {
  const require = createRequire(import.meta.url);
  const validator = require(validatorDir || path.join(here, '..', 'build-tools', 'node_modules', 'gltf-validator'));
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
  return {
    numErrors: issues.numErrors,
    numWarnings: issues.numWarnings,
    numInfos: issues.numInfos,
    numHints: issues.numHints,
    messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer || ''}: ${m.message}`),
  };
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  console.log(JSON.stringify(await validateFile(process.argv[2], process.argv[3])));
}
