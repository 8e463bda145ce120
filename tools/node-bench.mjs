// The web build's walks under Node, with no page to draw: the module that the browser's workers
// run (dist/, as tools/web-test.sh or trunk builds it), called as a worker is (`nullscope_worker`
// with a chunk's request), on the bench's web scenarios. It prints M walks/s of each, the best of
// six repetitions of 30 chunks of 8192 walks after one of warm-up, on the worker's own clock.
// For comparing builds of the module on one machine: interleave the runs, the figures of a
// virtual machine drift from one minute to the next.
//
//   node tools/node-bench.mjs [DIST]        (default: dist)
import fs from "fs";
import path from "path";
import { pathToFileURL } from "url";

const dist = path.resolve(process.argv[2] || "dist");
const { default: init, nullscope_worker } = await import(pathToFileURL(path.join(dist, "nullscope.js")));
await init({ module_or_path: fs.readFileSync(path.join(dist, "nullscope_bg.wasm")) });

const root = path.resolve(path.dirname(new URL(import.meta.url).pathname), "..");
// The bench's 8-point profile (src/bench/scenarios.rs) and the smooth-cloud preset.
const eight = {
  name: "8-point", length: 4.0, albedo: 0.7,
  extinction: [{ piecewise_linear: [[0.0, 0.3], [0.5, 0.8], [1.0, 1.6], [1.5, 1.2], [2.0, 1.8], [2.5, 0.9], [3.0, 0.5], [4.0, 0.2]] }],
  majorant: { constant: 2.0 }, control: { constant: 0.2 },
};
const cloud = JSON.parse(fs.readFileSync(path.join(root, "assets/scenes/smooth-cloud.json"), "utf8"));
const scenarios = [
  ["ratio/constant/8-point", eight, "ratio"],
  ["delta/constant/8-point", eight, "delta"],
  ["delta/smooth-cloud", cloud, "delta"],
];
const chunkWalks = 8192;
const figures = [];
let generation = 0;
for (const [name, scene, method] of scenarios) {
  generation += 1;
  const recipe = JSON.stringify({ scene, method });
  let best = 0;
  for (let repetition = 0; repetition < 7; repetition++) {
    let walks = 0;
    let ms = 0;
    for (let index = 0; index < 30; index++) {
      const chunk = repetition * 30 + index;
      const request = { generation, chunk, first: chunk * chunkWalks, count: chunkWalks, seed: 1, bins: 64 };
      if (chunk === 0) request.recipe = recipe;
      const header = JSON.parse(nullscope_worker(JSON.stringify(request))[0]);
      if (header.error) throw new Error(`${name}: ${header.error}`);
      walks += chunkWalks;
      ms += header.elapsed_ms;
    }
    if (repetition > 0) best = Math.max(best, walks / ms / 1000);
  }
  figures.push(`${name} ${best.toFixed(3)}`);
}
console.log(`${dist}: ${figures.join("  ")}  (M walks/s)`);
