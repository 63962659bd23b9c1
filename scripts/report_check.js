#!/usr/bin/env node
// Opens a procamsim report in Debian's headless chromium (npm puppeteer-core,
// installed by scripts/setup into build/node) and checks it rendered: the
// title, its tables with rows, every inline SVG plot drawn with marks inside
// it, every inline image decoded, nothing fetched from the network. Prints
// one JSON line of what it found; exits 1 on a failed check.
//   node scripts/report_check.js REPORT.html [SCREENSHOT.png] [MIN_TABLES MIN_PLOTS MIN_IMAGES]
'use strict';
const fs = require('fs');
const path = require('path');
const [report, shot, minTables = '1', minPlots = '1', minImages = '0'] = process.argv.slice(2);
const die = (m) => { process.stderr.write('report_check: ' + m + '\n'); process.exit(1); };
if (!report || !fs.existsSync(report)) die('usage: report_check.js REPORT.html [SCREENSHOT.png]');
const modules = process.env.PROCAMSIM_NODE_MODULES ||
    path.join(__dirname, '..', 'build', 'node', 'node_modules');
let puppeteer;
try {
  puppeteer = require(path.join(modules, 'puppeteer-core'));
} catch (e) {
  die('cannot load puppeteer-core from ' + modules + ' (run scripts/setup): ' + e.message);
}
(async () => {
  const browser = await puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: 'new',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-background-networking', '--no-first-run'],
  });
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1200, height: 900});
    const requests = [];
    page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });
    await page.goto('file://' + path.resolve(report), {waitUntil: 'load'});
    const found = await page.evaluate(() => {
      const plots = [...document.querySelectorAll('svg.plot')];
      const drawn = plots.filter((s) => {
        const box = s.getBoundingClientRect();
        const marks = s.querySelectorAll('polyline.series, circle.point');
        return box.width > 100 && box.height > 100 && marks.length > 0 &&
            [...marks].every((m) => { const b = m.getBoundingClientRect();
              return b.left >= box.left - 1 && b.right <= box.right + 1 &&
                     b.top >= box.top - 1 && b.bottom <= box.bottom + 1; });
      });
      const tables = [...document.querySelectorAll('table')];
      const imgs = [...document.querySelectorAll('img')];
      return {
        title: (document.querySelector('h1') || {}).textContent || '',
        tables: tables.length,
        table_rows: tables.reduce((n, t) => n + t.rows.length - 1, 0),
        paper_rows: [...document.querySelectorAll('table.paper tr')].length - document.querySelectorAll('table.paper').length,
        plots: plots.length, plots_drawn: drawn.length,
        images: imgs.length, images_decoded: imgs.filter((i) => i.complete && i.naturalWidth > 0).length,
      };
    });
    found.network_requests = requests.length;
    if (shot) await page.screenshot({path: shot, fullPage: process.env.PROCAMSIM_REPORT_FULL === "1"});
    process.stdout.write(JSON.stringify(found) + '\n');
    const problems = [];
    if (found.title !== 'procamsim report') problems.push('no title');
    if (found.tables < +minTables) problems.push(found.tables + ' tables');
    if (found.plots < +minPlots || found.plots_drawn !== found.plots) problems.push(found.plots_drawn + '/' + found.plots + ' plots drawn');
    if (found.images < +minImages || found.images_decoded !== found.images) problems.push(found.images_decoded + '/' + found.images + ' images decoded');
    if (found.network_requests) problems.push('fetched ' + requests[0]);
    if (problems.length) die(problems.join('; '));
  } finally {
    await browser.close();
  }
})().catch((e) => die(e.message));
