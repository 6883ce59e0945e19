// A headless Chromium driven over the DevTools protocol through a pipe (no WebSocket, no npm
// package): tests/test_rheoview.sh's browser.
//
//   node rheoview_cdp.js CHROMIUM URL PROFILE_DIR
//
// Loads URL, then reads commands from stdin, one per line, and answers each with one line
// on stdout:
//   eval EXPR        the value of EXPR in the page (awaited), as JSON; "!error ..." if it threw
//   shot FILE        a PNG screenshot of the whole page into FILE; "ok"
//   errors           the page's uncaught exceptions and console errors so far, as JSON
//   quit             closes the browser and exits
// Everything is bounded: a command that gets no answer in 20 s answers "!error timeout".
'use strict';
const { spawn } = require('child_process');
const fs = require('fs');
const readline = require('readline');

const [chromium, url, profile] = process.argv.slice(2);
const chrome = spawn(chromium, [
  '--headless=new', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage',
  '--remote-debugging-pipe', '--user-data-dir=' + profile, '--no-first-run',
  '--no-default-browser-check', '--disable-extensions', '--disable-background-networking',
  '--hide-scrollbars', '--window-size=1400,1100', 'about:blank',
], { stdio: ['ignore', 'ignore', 'pipe', 'pipe', 'pipe'] });
let chromeErr = '';
chrome.stderr.on('data', (d) => { chromeErr = (chromeErr + d).slice(-4000); });
let quitting = false;
chrome.on('exit', (code) => {
  if (quitting) process.exit(0);
  process.stderr.write('chromium exited (' + code + '): ' + chromeErr + '\n');
  process.exit(3);
});

for (const sig of ['SIGTERM', 'SIGINT', 'SIGHUP']) {
  process.on(sig, () => { quitting = true; chrome.kill('SIGKILL'); process.exit(1); });
}

const toChrome = chrome.stdio[3], fromChrome = chrome.stdio[4];
let nextId = 1, buf = '';
const pending = new Map();
const errors = [];
let session = null;

fromChrome.on('data', (d) => {
  buf += d.toString();
  let i;
  while ((i = buf.indexOf('\0')) >= 0) {
    const msg = JSON.parse(buf.slice(0, i));
    buf = buf.slice(i + 1);
    if (msg.id && pending.has(msg.id)) {
      const p = pending.get(msg.id);
      pending.delete(msg.id);
      if (msg.error) p.reject(new Error(msg.error.message)); else p.resolve(msg.result);
    } else if (msg.method === 'Runtime.exceptionThrown') {
      const d = msg.params.exceptionDetails;
      errors.push('exception: ' + (d.exception && d.exception.description || d.text));
    } else if (msg.method === 'Runtime.consoleAPICalled' && msg.params.type === 'error') {
      errors.push('console.error: ' + msg.params.args.map((a) => a.value || a.description).join(' '));
    }
  }
});

function send(method, params, sessionId) {
  const id = nextId++;
  const m = { id, method, params: params || {} };
  if (sessionId) m.sessionId = sessionId;
  return new Promise((resolve, reject) => {
    pending.set(id, { resolve, reject });
    toChrome.write(JSON.stringify(m) + '\0');
    setTimeout(() => {
      if (pending.has(id)) { pending.delete(id); reject(new Error('timeout')); }
    }, 20000);
  });
}
const page = (method, params) => send(method, params, session);

async function start() {
  const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
  ({ sessionId: session } = await send('Target.attachToTarget', { targetId, flatten: true }));
  await page('Runtime.enable');
  await page('Page.enable');
  await page('Emulation.setDeviceMetricsOverride', { width: 1400, height: 1100, deviceScaleFactor: 1, mobile: false });
  await page('Page.navigate', { url });
}

async function handle(line) {
  const sp = line.indexOf(' ');
  const cmd = sp < 0 ? line : line.slice(0, sp), arg = sp < 0 ? '' : line.slice(sp + 1);
  if (cmd === 'eval') {
    const r = await page('Runtime.evaluate', { expression: arg, returnByValue: true, awaitPromise: true });
    if (r.exceptionDetails) return '!error ' + (r.exceptionDetails.exception && r.exceptionDetails.exception.description || r.exceptionDetails.text).split('\n')[0];
    return JSON.stringify(r.result.value === undefined ? null : r.result.value);
  }
  if (cmd === 'shot') {
    const m = await page('Page.getLayoutMetrics');
    const h = Math.ceil(m.cssContentSize ? m.cssContentSize.height : 1100);
    const r = await page('Page.captureScreenshot', { format: 'png', captureBeyondViewport: true, clip: { x: 0, y: 0, width: 1400, height: Math.max(h, 600), scale: 1 } });
    fs.writeFileSync(arg, Buffer.from(r.data, 'base64'));
    return 'ok';
  }
  if (cmd === 'errors') return JSON.stringify(errors);
  if (cmd === 'quit') {
    quitting = true;
    try { await send('Browser.close'); } catch (e) { /* it is going anyway */ }
    setTimeout(() => { chrome.kill('SIGKILL'); process.exit(0); }, 2000);
    return 'ok';
  }
  return '!error unknown command ' + cmd;
}

start().then(() => {
  process.stdout.write('ready\n');
  const rl = readline.createInterface({ input: process.stdin });
  let chain = Promise.resolve();
  rl.on('line', (line) => {
    chain = chain.then(() => handle(line).catch((e) => '!error ' + e.message))
      .then((out) => process.stdout.write(out.replace(/\n/g, ' ') + '\n'));
  });
  rl.on('close', () => { chain.then(() => handle('quit')); });
}, (e) => {
  process.stderr.write('cannot drive chromium: ' + e.message + '\n' + chromeErr + '\n');
  chrome.kill('SIGKILL');
  process.exit(3);
});
