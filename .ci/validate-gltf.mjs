// Validate glTF files with the Khronos glTF-Validator (npm package
// `gltf-validator`, installed with `npm install -g gltf-validator`).
//
// Usage: node .ci/validate-gltf.mjs FILE.gltf|FILE.glb ...
// Prints every error and warning (infos and hints are counted only) and exits
// 1 when any file has an error or cannot be validated, 3 when the validator is
// not installed.
import { createRequire } from 'node:module';
import { execSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';

const require = createRequire(import.meta.url);

function loadValidator() {
  try {
    return require('gltf-validator');
  } catch {
    // A global install is not on ESM's or require's search path.
    const root = execSync('npm root -g').toString().trim();
    return require(path.join(root, 'gltf-validator'));
  }
}

let validator;
try {
  validator = loadValidator();
} catch (e) {
  // Exit status 3 tells callers (tests/formats/scenes.rs) the validator is missing.
  console.error(`gltf-validator is not installed (npm install -g gltf-validator): ${e.message}`);
  process.exit(3);
}
const files = process.argv.slice(2);
if (files.length === 0) {
  console.error('usage: node .ci/validate-gltf.mjs FILE.gltf|FILE.glb ...');
  process.exit(2);
}

let failed = false;
for (const file of files) {
  const dir = path.dirname(path.resolve(file));
  let report;
  try {
    report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
      uri: path.basename(file),
      maxIssues: 0,
      externalResourceFunction: (uri) =>
        new Promise((resolve, reject) => {
          fs.readFile(path.resolve(dir, decodeURIComponent(uri)), (err, data) =>
            err ? reject(err.toString()) : resolve(new Uint8Array(data)));
        }),
    });
  } catch (e) {
    console.error(`${file}: cannot validate: ${e}`);
    failed = true;
    continue;
  }
  const issues = report.issues;
  for (const m of issues.messages) {
    if (m.severity <= 1) {
      const kind = m.severity === 0 ? 'error' : 'warning';
      console.log(`${file}: ${kind} ${m.code} at ${m.pointer ?? '-'}: ${m.message}`);
    }
  }
  console.log(
    `${file}: ${issues.numErrors} error(s), ${issues.numWarnings} warning(s), ` +
      `${issues.numInfos} info(s), ${issues.numHints} hint(s)`);
  if (issues.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
