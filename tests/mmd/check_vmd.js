// Reads every VMD Pirouette wrote into a folder with mmd-parser (the parser three.js's MMDLoader
// uses) and checks it against the keys as the writer held them (NAME.keys.json, written by
// examples/vmd_fixtures.rs): the same bone names, frame numbers, translations, rotations and
// interpolation bytes, in the same order. mmd-parser does not read IK switches.
//
// Usage: node tests/mmd/check_vmd.js DIR
"use strict";

const fs = require("fs");
const path = require("path");
const { Parser } = require("mmd-parser");

function check(vmdPath, keys) {
  const failures = [];
  const fail = (msg) => {
    if (failures.length < 10) failures.push(msg);
  };
  const bytes = fs.readFileSync(vmdPath);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const vmd = new Parser().parseVmd(buffer, false);
  if (vmd.metadata.name !== keys.model_name) {
    fail(`model name ${vmd.metadata.name} != ${keys.model_name}`);
  }
  if (vmd.motions.length !== keys.bones.length) {
    fail(`${vmd.motions.length} bone keys, wrote ${keys.bones.length}`);
  }
  const same = (a, b) => a.length === b.length && b.every((v, i) => a[i] === Math.fround(v));
  keys.bones.forEach((k, i) => {
    const m = vmd.motions[i];
    if (!m) return;
    if (m.boneName !== k.name || m.frameNum !== k.frame) {
      fail(`key ${i}: ${m.boneName}@${m.frameNum} != ${k.name}@${k.frame}`);
    }
    if (!same(Array.from(m.position), k.translation)) fail(`key ${i} (${k.name}): translation`);
    if (!same(Array.from(m.rotation), k.rotation)) fail(`key ${i} (${k.name}): rotation`);
    if (!same(Array.from(m.interpolation), k.interpolation)) {
      fail(`key ${i} (${k.name}): interpolation bytes`);
    }
  });
  return failures;
}

const folder = process.argv[2];
const files = fs.readdirSync(folder).filter((f) => f.endsWith(".keys.json")).sort();
if (files.length === 0) {
  console.error(`${folder}: no *.keys.json files (run examples/vmd_fixtures first)`);
  process.exit(1);
}
let passed = 0;
let failed = 0;
for (const file of files) {
  const keys = JSON.parse(fs.readFileSync(path.join(folder, file), "utf8"));
  const vmdPath = path.join(folder, file.replace(/\.keys\.json$/, ".vmd"));
  const failures = check(vmdPath, keys);
  if (failures.length) {
    failed += 1;
    console.log(`FAIL ${path.basename(vmdPath)}:`);
    failures.forEach((f) => console.log(`  ${f}`));
  } else {
    passed += 1;
    console.log(`ok   ${path.basename(vmdPath)}: ${keys.bones.length} keys read alike by mmd-parser`);
  }
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
