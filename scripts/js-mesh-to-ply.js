#!/usr/bin/env node
// Converts a CommonJS mesh module (exports `positions`: [[x, y, z], ...] and `cells`: [[i, j, k, ...], ...],
// 0-based, as in the npm packages `bunny` and `teapot`) to an ASCII PLY file.
//
// Usage: node scripts/js-mesh-to-ply.js MODULE.js OUT.ply [COMMENT]
//
// The output is written to OUT.ply.partial and renamed when complete, so an interrupted run never
// leaves a file that looks finished. Numbers are printed with JavaScript's shortest round-trip
// formatting, so the PLY holds exactly the module's values.
"use strict";

const fs = require("fs");
const path = require("path");

function fail(message) {
  process.stderr.write(`js-mesh-to-ply: ${message}\n`);
  process.exit(1);
}

const [modulePath, outPath, comment] = process.argv.slice(2);
if (!modulePath || !outPath) {
  fail("usage: node js-mesh-to-ply.js MODULE.js OUT.ply [COMMENT]");
}

let mesh;
try {
  mesh = require(path.resolve(modulePath));
} catch (error) {
  fail(`cannot load ${modulePath}: ${error.message}`);
}
const { positions, cells } = mesh;
if (!Array.isArray(positions) || !Array.isArray(cells)) {
  fail(`${modulePath} does not export 'positions' and 'cells' arrays`);
}
positions.forEach((p, i) => {
  if (!Array.isArray(p) || p.length !== 3 || !p.every(Number.isFinite)) {
    fail(`${modulePath}: position ${i} is not three finite numbers: ${JSON.stringify(p)}`);
  }
});
cells.forEach((c, i) => {
  if (!Array.isArray(c) || c.length < 3 || c.length > 255) {
    fail(`${modulePath}: cell ${i} does not have 3 to 255 vertices: ${JSON.stringify(c)}`);
  }
  for (const index of c) {
    if (!Number.isInteger(index) || index < 0 || index >= positions.length) {
      fail(`${modulePath}: cell ${i} has index ${index} outside 0..${positions.length - 1}`);
    }
  }
});

const lines = ["ply", "format ascii 1.0"];
if (comment) {
  for (const line of comment.split("\n")) lines.push(`comment ${line}`);
}
lines.push(
  `element vertex ${positions.length}`,
  "property float x",
  "property float y",
  "property float z",
  `element face ${cells.length}`,
  "property list uchar int vertex_indices",
  "end_header",
);
for (const p of positions) lines.push(p.join(" "));
for (const c of cells) lines.push(`${c.length} ${c.join(" ")}`);

const partial = `${outPath}.partial`;
try {
  fs.writeFileSync(partial, lines.join("\n") + "\n");
  fs.renameSync(partial, outPath);
} catch (error) {
  fail(`cannot write ${outPath}: ${error.message}`);
}
const triangles = cells.reduce((sum, c) => sum + c.length - 2, 0);
process.stdout.write(`${outPath}: ${positions.length} vertices, ${cells.length} faces (${triangles} triangles)\n`);
