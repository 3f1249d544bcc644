#!/usr/bin/env node
// Wall time of whole commands, hyperfine-style: each command run `--runs` times
// (default 15) after `--warmup` runs (default 2), the commands taking turns so
// that a load that comes and goes on a shared machine hits them alike; prints
// the median and the fastest run of each, and the ratio of each median to the
// first command's. Commands run through /bin/sh with stdout and stderr
// discarded; a non-zero exit is an error.
//   node scripts/time-commands.mjs [--runs N] [--warmup N] [--json] -- 'node -e 0' 'node bin/elastic-ffd.mjs --help'
import { spawnSync } from 'node:child_process';

const argv = process.argv.slice(2);
const sep = argv.indexOf('--');
const opts = sep < 0 ? [] : argv.slice(0, sep);
const commands = sep < 0 ? argv : argv.slice(sep + 1);
const num = (name, dflt) => {
  const i = opts.indexOf(name);
  return i < 0 ? dflt : Number(opts[i + 1]);
};
const runs = num('--runs', 15), warmup = num('--warmup', 2);
if (!commands.length || !(runs >= 1)) {
  console.error("usage: node scripts/time-commands.mjs [--runs N] [--warmup N] [--json] -- 'command' ...");
  process.exit(2);
}

function once(cmd) {
  const t0 = process.hrtime.bigint();
  const r = spawnSync('/bin/sh', ['-c', cmd], { stdio: 'ignore' });
  const ms = Number(process.hrtime.bigint() - t0) / 1e6;
  if (r.status !== 0) throw new Error(`'${cmd}' exited with ${r.status}`);
  return ms;
}

const times = commands.map(() => []);
for (let i = 0; i < warmup; i++) commands.forEach((c) => once(c));
for (let i = 0; i < runs; i++) commands.forEach((c, k) => times[k].push(once(c)));
const median = (a) => {
  const s = [...a].sort((x, y) => x - y), m = s.length >> 1;
  return s.length % 2 ? s[m] : (s[m - 1] + s[m]) / 2;
};
const rows = commands.map((c, k) => ({ command: c, medianMs: median(times[k]), minMs: Math.min(...times[k]), runs }));
rows.forEach((r) => (r.ratio = r.medianMs / rows[0].medianMs));
if (opts.includes('--json')) console.log(JSON.stringify(rows, null, 1));
else {
  console.log(`median of ${runs} runs each (after ${warmup} warm-up), commands in turn:`);
  for (const r of rows) console.log(`${r.medianMs.toFixed(1).padStart(8)} ms  (min ${r.minMs.toFixed(1).padStart(7)})  x${r.ratio.toFixed(2)}  ${r.command}`);
}
