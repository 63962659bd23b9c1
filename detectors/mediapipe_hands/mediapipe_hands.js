#!/usr/bin/env node
// procamsim's hand-landmark detector `mediapipe_hands`: Google's MediaPipe Hands (npm
// @mediapipe/hands, Apache-2.0, its palm and landmark models inside the package) in headless
// chromium (Debian's, driven by npm puppeteer-core), behind procamsim's out-of-process
// hand-landmark protocol (docs/protocol.md, "Hand landmark detectors"): RGB frames in, 21
// landmarks per hand out, in pixels, with MediaPipe's handedness and score. One browser
// stays warm for the whole run.
//
// Usage: mediapipe_hands.js [--static-images] [--model-complexity 0|1] [--max-hands N]
//   --static-images   every frame on its own (palm detection each frame); default: video
//                     mode, tracking from frame to frame as in a live system
// The packages are looked up in $PROCAMSIM_NODE_MODULES, then in build/node/node_modules of
// this script's checkout (scripts/setup installs them there); chromium in $CHROMIUM, then
// /usr/bin/chromium. Log lines go to stderr; stdout is the protocol.
'use strict';

const fs = require('fs');
const http = require('http');
const path = require('path');

function die(msg) {
  process.stderr.write('mediapipe_hands: ' + msg + '\n');
  process.exit(2);
}

const opts = {static: false, complexity: 1, maxHands: 1};
const argv = process.argv.slice(2);
for (let i = 0; i < argv.length; ++i) {
  const a = argv[i];
  const value = () => {
    if (i + 1 >= argv.length) die(a + ' needs a value');
    return argv[++i];
  };
  if (a === '--static-images') opts.static = true;
  else if (a === '--model-complexity') {
    opts.complexity = Number(value());
    if (opts.complexity !== 0 && opts.complexity !== 1) die('--model-complexity must be 0 or 1');
  } else if (a === '--max-hands') {
    opts.maxHands = Number(value());
    if (!Number.isInteger(opts.maxHands) || opts.maxHands < 1 || opts.maxHands > 4)
      die('--max-hands must be 1..4');
  } else die('unknown option ' + a + ' (usage: mediapipe_hands.js [--static-images] ' +
             '[--model-complexity 0|1] [--max-hands N])');
}

const modules = process.env.PROCAMSIM_NODE_MODULES ||
    path.join(__dirname, '..', '..', 'build', 'node', 'node_modules');
const mpDir = path.join(modules, '@mediapipe', 'hands');
if (!fs.existsSync(path.join(mpDir, 'hands.js')))
  die('no @mediapipe/hands in ' + modules + ' (run scripts/setup)');
let puppeteer;
try {
  puppeteer = require(path.join(modules, 'puppeteer-core'));
} catch (e) {
  die('cannot load puppeteer-core from ' + modules + ' (run scripts/setup): ' + e.message);
}
const chromium = process.env.CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(chromium)) die('no chromium at ' + chromium + ' (run scripts/setup)');

// stdin: JSON lines, a line with "bytes": N followed by N bytes.
let buf = Buffer.alloc(0);
const waiting = [];
let ended = false;
process.stdin.on('data', (d) => {
  buf = buf.length ? Buffer.concat([buf, d]) : d;
  pump();
});
process.stdin.on('end', () => {
  ended = true;
  pump();
});
function pump() {
  while (waiting.length) {
    const w = waiting[0];
    if (w.bytes === undefined) {
      const nl = buf.indexOf(10);
      if (nl < 0) {
        if (ended) waiting.shift().resolve(null);
        return;
      }
      const line = buf.subarray(0, nl).toString('utf8');
      buf = buf.subarray(nl + 1);
      waiting.shift().resolve(line);
    } else {
      if (buf.length < w.bytes) {
        if (ended) waiting.shift().reject(new Error('input ended inside a payload'));
        return;
      }
      const data = buf.subarray(0, w.bytes);
      buf = buf.subarray(w.bytes);
      waiting.shift().resolve(data);
    }
  }
}
const readLine = () => new Promise((resolve, reject) => {
  waiting.push({resolve, reject});
  pump();
});
const readBytes = (n) => new Promise((resolve, reject) => {
  waiting.push({bytes: n, resolve, reject});
  pump();
});
const send = (m) => process.stdout.write(JSON.stringify(m) + '\n');

// The page, MediaPipe's files and the current frame come from one local HTTP server (loopback
// only, an ephemeral port): the frame reaches the page as raw bytes, not as a base64 string
// through DevTools (which cost 65-95 ms a 640x480 frame here), and one origin needs no CORS.
let frame = null;
const types = {'.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm',
               '.json': 'application/json'};
function serveFile(res, root, rel) {
  const file = path.resolve(root, '.' + path.posix.normalize('/' + rel));
  if (!file.startsWith(path.resolve(root) + path.sep)) return res.writeHead(403).end();
  fs.readFile(file, (err, data) => {
    if (err) return res.writeHead(404).end();
    res.writeHead(200, {'Content-Type': types[path.extname(file)] || 'application/octet-stream'});
    res.end(data);
  });
}
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://localhost');
  if (url.pathname === '/frame') {
    if (!frame) return res.writeHead(404).end();
    res.writeHead(200, {'Content-Type': 'application/octet-stream', 'Cache-Control': 'no-store'});
    return res.end(frame);
  }
  if (url.pathname === '/page.html') return serveFile(res, __dirname, 'page.html');
  if (url.pathname.startsWith('/mp/')) return serveFile(res, mpDir, url.pathname.slice(4));
  res.writeHead(404).end();
});

(async () => {
  let browser;
  try {
    const first = await readLine();
    if (first === null) return;
    const hello = JSON.parse(first);
    if (hello.type !== 'hello' || hello.kind !== 'hand_landmarks')
      throw new Error('expected a hand_landmarks hello, got ' + first.slice(0, 120));
    const {width, height, format} = hello.rgb || {};
    if (format !== 'bgr8' || !(width > 0) || !(height > 0))
      throw new Error('expected rgb: {width, height, format: bgr8}');
    const t0 = Date.now();
    browser = await puppeteer.launch({
      executablePath: chromium,
      headless: 'new',
      pipe: true,  // DevTools over a pipe, not a websocket: faster for the frames
      args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
             '--disable-background-networking',
             '--disable-component-update', '--no-first-run', '--disable-sync'],
    });
    const page = await browser.newPage();
    page.on('console', (m) => process.stderr.write('page: ' + m.text() + '\n'));
    page.on('pageerror', (e) => process.stderr.write('page error: ' + e.message + '\n'));
    await new Promise((ok, fail) => server.once('error', fail).listen(0, '127.0.0.1', ok));
    const origin = 'http://127.0.0.1:' + server.address().port;
    const url = origin + '/page.html?' +
        new URLSearchParams({mp: origin + '/mp/', complexity: opts.complexity,
                             max_hands: opts.maxHands, static: opts.static ? 1 : 0});
    await page.goto(url);
    await page.evaluate(() => window.ready);
    process.stderr.write(`mediapipe_hands: chromium and MediaPipe ready in ${Date.now() - t0} ms ` +
                         `(${opts.static ? 'static images' : 'video'}, model complexity ` +
                         `${opts.complexity})\n`);
    send({type: 'ready'});
    for (;;) {
      const line = await readLine();
      if (line === null) break;
      const m = JSON.parse(line);
      if (m.type !== 'frame') throw new Error('expected a frame, got ' + line.slice(0, 120));
      if (m.bytes !== width * height * 3) throw new Error('a frame has width x height x 3 bytes');
      frame = await readBytes(m.bytes);
      const r = await page.evaluate((i, w, h) => window.detect('/frame?i=' + i, w, h), m.index,
                                    width, height);
      // MediaPipe labels hands as if the image were mirrored (a selfie camera); procamsim's
      // frames are not, so its "Left" is a right hand.
      send({type: 'hands', index: m.index, inference_ms: r.ms,
            hands: r.hands.map((h) => ({handedness: h.label === 'Left' ? 'right' : 'left',
                                        score: h.score,
                                        landmarks: h.landmarks.map((p) => [p[0], p[1]])}))});
    }
  } catch (e) {
    send({type: 'error', message: String(e && e.message || e)});
    process.stderr.write('mediapipe_hands: ' + (e && e.stack || e) + '\n');
    process.exitCode = 1;
  } finally {
    if (browser) await browser.close().catch(() => {});
    server.close();
  }
})();
