// Times three.js's BVHLoader.parse on BVH files: node parse_bench.mjs FILE...
// Prints one JSON line per file: {file, bytes, runs, seconds_per_parse, mb_per_s} (wall clock)
// and cpu_seconds_per_parse, cpu_mb_per_s (process CPU time, user + system, GC threads included).
import { readFileSync } from 'node:fs';
import { basename } from 'node:path';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';

const loader = new BVHLoader();
for (const file of process.argv.slice(2)) {
  const text = readFileSync(file, 'latin1');
  loader.parse(text);  // warm up the JIT
  let runs = 0;
  const start = process.hrtime.bigint();
  const cpu0 = process.cpuUsage();
  let elapsed = 0;
  while (elapsed < 2.0 || runs < 3) {
    loader.parse(text);
    runs++;
    elapsed = Number(process.hrtime.bigint() - start) / 1e9;
  }
  const per = elapsed / runs;
  const cpu = process.cpuUsage(cpu0);
  const cpu_per = (cpu.user + cpu.system) / 1e6 / runs;
  console.log(JSON.stringify({
    file: basename(file), bytes: text.length, runs,
    seconds_per_parse: per, mb_per_s: text.length / per / 1e6,
    cpu_seconds_per_parse: cpu_per, cpu_mb_per_s: text.length / cpu_per / 1e6,
  }));
}
