#!/usr/bin/env node
// Serves the web app (what `npm start` runs): a Vite dev server on loopback.
//   node app/serve.mjs [--port N] [--host H] [--no-watch]   (or PORT=N; port 0 picks a free one)
// --no-watch: no file watching and no hot reload (the browser tests use it, so that
// colleagues editing sources do not reload the page under test).
// Prints one line "elastic-ffd app: http://127.0.0.1:PORT/" once it listens.
import { createServer } from 'vite';
import { fileURLToPath } from 'node:url';

function parseArgs(argv) {
  const out = { port: undefined, host: '127.0.0.1', watch: true };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const [key, inline] = a.startsWith('--') && a.includes('=') ? a.split(/=(.*)/s) : [a, undefined];
    const value = () => (inline !== undefined ? inline : argv[++i]);
    if (key === '--port' || key === '-p') out.port = value();
    else if (key === '--host') out.host = value();
    else if (key === '--no-watch') out.watch = false;
    else if (key === '--help' || key === '-h') out.help = true;
    else throw new Error(`unknown argument '${a}' (expected --port N, --host H, --no-watch)`);
  }
  return out;
}

let args;
try {
  args = parseArgs(process.argv.slice(2));
} catch (e) {
  console.error(`elastic-ffd app: ${e.message}`);
  process.exit(2);
}
if (args.help) {
  console.log('usage: node app/serve.mjs [--port N] [--host H] [--no-watch]   (PORT=N also works; 0 picks a free port; default 5173)');
  process.exit(0);
}
const rawPort = args.port ?? process.env.PORT ?? '5173';
const port = Number(rawPort);
if (!Number.isInteger(port) || port < 0 || port > 65535) {
  console.error(`elastic-ffd app: --port: expected an integer 0..65535, got '${rawPort}'`);
  process.exit(2);
}

const configFile = fileURLToPath(new URL('./vite.config.ts', import.meta.url));
const server = await createServer({
  configFile,
  logLevel: process.env.ELASTIC_FFD_QUIET ? 'error' : 'info',
  // A port given explicitly is taken or fails; the default may move to the next free one.
  server: {
    port,
    host: args.host,
    strictPort: args.port !== undefined || process.env.PORT !== undefined,
    ...(args.watch ? {} : { hmr: false, watch: null }),
  },
});
try {
  await server.listen();
} catch (e) {
  console.error(`elastic-ffd app: cannot listen on ${args.host}:${port}: ${e.message}`);
  process.exit(1);
}
const address = server.httpServer?.address();
const actual = typeof address === 'object' && address ? address.port : port;
const shownHost = args.host.includes(':') ? `[${args.host}]` : args.host;
console.log(`elastic-ffd app: http://${shownHost}:${actual}/`);

const stop = async () => {
  await server.close();
  process.exit(0);
};
process.on('SIGINT', stop);
process.on('SIGTERM', stop);
