#!/usr/bin/env node
// Validates a glTF 2.0 asset (.gltf or .glb) with the Khronos glTF validator
// (npm package gltf-validator, installed by scripts/setup into build/node).
// Prints the numbers of errors, warnings, infos and hints and each issue code
// with its count and first message.
// Usage: scripts/gltf_validate.js FILE
// Exit code: 0 with no errors and no warnings, 1 otherwise (or if the
// validator cannot be loaded or cannot read FILE), 2 on a usage error.
// The package is looked up in $GLTF_VALIDATOR_DIR, then in
// build/node/node_modules/gltf-validator beside this script's repository.
'use strict';

const fs = require('fs');
const path = require('path');

function usage(msg) {
  if (msg) console.error('gltf_validate: ' + msg);
  console.error('usage: gltf_validate.js FILE   (FILE: .gltf or .glb)');
  process.exit(2);
}

const args = process.argv.slice(2);
if (args.length !== 1 || args[0].startsWith('-')) usage();
const file = path.resolve(args[0]);
if (!fs.existsSync(file) || !fs.statSync(file).isFile()) usage(args[0] + ': no such file');

const moduleDir = process.env.GLTF_VALIDATOR_DIR ||
    path.join(__dirname, '..', 'build', 'node', 'node_modules', 'gltf-validator');
let validator;
try {
  validator = require(moduleDir);
} catch (e) {
  console.error('gltf_validate: cannot load the glTF validator from ' + moduleDir +
                ' (run scripts/setup to install it): ' + e.message);
  process.exit(1);
}

const severityNames = ['error', 'warning', 'info', 'hint'];

validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
  uri: path.basename(file),
  maxIssues: 0,  // count every issue
  writeTimestamp: false,
  // Buffers and images a .gltf names by relative URI, read beside it.
  externalResourceFunction: (uri) => new Promise((resolve, reject) => {
    fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) => {
      if (err) reject(err.toString());
      else resolve(new Uint8Array(data));
    });
  }),
}).then((report) => {
  const issues = report.issues;
  console.log(`${path.basename(file)}: validator ${report.validatorVersion}: ${issues.numErrors} errors, ` +
              `${issues.numWarnings} warnings, ${issues.numInfos} infos, ${issues.numHints} hints`);
  const byCode = new Map();
  for (const m of issues.messages) {
    const e = byCode.get(m.code);
    if (e) ++e.count;
    else byCode.set(m.code, {severity: m.severity, count: 1, first: m});
  }
  const codes = [...byCode.entries()].sort((a, b) => a[1].severity - b[1].severity || b[1].count - a[1].count);
  for (const [code, e] of codes) {
    const where = e.first.pointer ? ` at ${e.first.pointer}` : '';
    console.log(`  ${severityNames[e.severity] || e.severity} ${code} x${e.count} (first${where}: ${e.first.message})`);
  }
  process.exit(issues.numErrors === 0 && issues.numWarnings === 0 ? 0 : 1);
}, (err) => {
  console.error(`gltf_validate: ${args[0]}: the validator could not read it: ${err}`);
  process.exit(1);
});
