#!/usr/bin/env node
// tools/gltf_validate.js: runs the Khronos glTF validator (npm package
// gltf-validator, installed by `npm install --prefix tools`) offline on one
// .gltf or .glb file. External buffers and images are read from disk,
// relative to the file.
//
// Usage: node tools/gltf_validate.js FILE [--json]
// Prints one line per issue ("severity CODE pointer: message") and a summary
// line "FILE: N errors, N warnings, N infos, N hints"; --json prints the
// whole validator report instead.
// Exit status: 0 no errors, 1 the file has validation errors, 2 the
// validator could not run (missing package, unreadable file, bad arguments).
'use strict';
const fs = require('fs');
const path = require('path');

const args = process.argv.slice(2);
const json = args.includes('--json');
const files = args.filter((a) => a !== '--json');
if (files.length !== 1) {
  console.error('usage: node tools/gltf_validate.js FILE [--json]');
  process.exit(2);
}
let validator;
try {
  validator = require(path.join(__dirname, 'node_modules', 'gltf-validator'));
} catch (e) {
  console.error('gltf-validator is not installed: run `npm install --prefix tools` (' +
                e.message + ')');
  process.exit(2);
}
const file = files[0];
let bytes;
try {
  bytes = fs.readFileSync(file);
} catch (e) {
  console.error(file + ': ' + e.message);
  process.exit(2);
}
const severities = ['error', 'warning', 'info', 'hint'];
validator.validateBytes(new Uint8Array(bytes), {
  uri: path.basename(file),
  maxIssues: 0,
  writeTimestamp: false,
  externalResourceFunction: (uri) => new Promise((resolve, reject) => {
    const p = path.resolve(path.dirname(file), decodeURIComponent(uri));
    fs.readFile(p, (err, data) => (err ? reject(err.toString()) : resolve(data)));
  }),
}).then((report) => {
  const iss = report.issues;
  if (json) {
    console.log(JSON.stringify(report, null, 2));
  } else {
    for (const m of iss.messages) {
      console.log((severities[m.severity] || m.severity) + ' ' + m.code + ' ' +
                  (m.pointer || '') + ': ' + m.message);
    }
    console.log(file + ': ' + iss.numErrors + ' errors, ' + iss.numWarnings +
                ' warnings, ' + iss.numInfos + ' infos, ' + iss.numHints + ' hints');
  }
  process.exit(iss.numErrors > 0 ? 1 : 0);
}, (err) => {
  console.error(file + ': validator failed: ' + err);
  process.exit(2);
});
