// The page's share of the latency, measured (a benchmark, not a test: it prints, it does
// not judge). In Debian's headless chromium against a running studio, with playback "as
// fast as possible": N clicks of Run on the default parameters (the default run), then N
// changes of the grip control. For each, from the control event to
//   metaMs, firstDataMs: the run's `meta`, and its first frame decoded (where the time
//                  goes: the server's start, then the stream),
//   lastFrameMs:   the run's last frame decoded and held by the page (the plots' store
//                  and the viewer both have it),
//   doneMessageMs: the `done` message handled,
//   onScreenMs:    the frame drawn after `done` presented (what the software compositor
//                  adds is onScreenMs - doneMessageMs).
// Prints one JSON line: every sample, the medians, and the page's main-thread time.
//
//   node latency.mjs URL webgl2|webgpu [N]
//
// `cargo xtask page-latency [N]` builds and starts the studio and runs this.

import { chromium } from 'playwright-core';

const [url, mode, nArg] = process.argv.slice(2);
const n = Number(nArg ?? 15);
if (!url || !['webgl2', 'webgpu'].includes(mode) || !(n >= 1 && n <= 200)) {
  console.error('usage: node latency.mjs URL webgl2|webgpu [N in 1..200]');
  process.exit(2);
}
const common = ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync'];
const gpu = mode === 'webgpu'
  ? ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=swiftshader']
  : ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'];

const median = v => { const s = [...v].sort((a, b) => a - b); return s.length ? s[Math.floor(s.length / 2)] : null; };
const round = v => Math.round(v * 10) / 10;

const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: [...common, ...gpu] });
const result = { mode, n, consoleErrors: [] };
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1300 } });
  page.on('console', m => { if (m.type() === 'error') result.consoleErrors.push(m.text()); });
  page.on('pageerror', e => result.consoleErrors.push(String(e)));
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.studio && (window.studio.backend !== 'none' || window.studio.viewerError), null, { timeout: 60000 });
  result.backend = await page.evaluate(() => window.studio.backend);
  await page.waitForFunction(() => window.studio.done !== null, null, { timeout: 90000 });
  await page.selectOption('#playback', 'max');
  await page.waitForTimeout(500);

  // One control event, and the run's marks once its result is on screen.
  const measure = async act => {
    const before = await page.evaluate(() => window.studio.marks.length);
    await act();
    await page.waitForFunction(k => window.studio.marks.length > k, before, { timeout: 30000 });
    const m = await page.evaluate(() => window.studio.marks[window.studio.marks.length - 1]);
    const frames = await page.evaluate(() => window.studio.frames.length);
    // Let the page settle (the plots' redraw, the recordings list) before the next one.
    await page.waitForTimeout(400);
    return { frames, metaMs: m.meta - m.start, firstDataMs: m.firstData - m.start, lastFrameMs: m.lastFrame - m.start,
      doneMessageMs: m.doneMessage - m.start, onScreenMs: m.doneOnScreen - m.start };
  };
  const series = async (label, act) => {
    const t0 = await page.evaluate(() => ({ ...window.studio.timing }));
    const samples = [];
    for (let k = 0; k < n; k++) samples.push(await measure(() => act(k)));
    const t1 = await page.evaluate(() => ({ ...window.studio.timing }));
    result[label] = {
      samples: samples.map(s => Object.fromEntries(Object.entries(s).map(([k, v]) => [k, round(v)]))),
      median: Object.fromEntries(['metaMs', 'firstDataMs', 'lastFrameMs', 'doneMessageMs', 'onScreenMs'].map(k => [k, round(median(samples.map(s => s[k])))])),
      compositorMedianMs: round(median(samples.map(s => s.onScreenMs - s.doneMessageMs))),
      mainThreadPerRunMs: Object.fromEntries(Object.keys(t1).filter(k => k.endsWith('Ms')).map(k => [k, round((t1[k] - t0[k]) / n)])),
    };
    console.error(`[${mode}] ${label}: ${JSON.stringify(result[label].median)}`);
  };
  await series('defaultRun', () => page.click('#run'));
  const grips = [45, 60, 75, 90];
  await series('gripChange', async k => {
    await page.fill('#param-grip_deg', String(grips[k % grips.length]));
    await page.locator('#param-grip_deg').dispatchEvent('change');
  });
} catch (e) {
  result.failure = String(e.stack ?? e);
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
if (result.failure) process.exit(1);
