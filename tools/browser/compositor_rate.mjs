// How fast headless chromium composites the studio page here (a measured script for
// BENCHMARKS.md, not a test): animation frames per second while the timeline plays, with
// and without the plots, after the default run.
//
//     handwheel serve --addr 127.0.0.1:8090 --viewer-dir target/viewer-web &
//     node tools/browser/compositor_rate.mjs 'http://127.0.0.1:8090/' webgl2|webgpu [SCALE]
//
// Add `?viewer=0` to the URL to leave the 3D canvas out; SCALE is the device pixel ratio.
import { chromium } from 'playwright-core';

const [url, mode, scale] = process.argv.slice(2);
const common = ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
  '--disable-component-update', '--disable-sync'];
const gpu = mode === 'webgpu'
  ? ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=swiftshader']
  : ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: [...common, ...gpu] });
try {
  const page = await browser.newPage({ viewport: { width: 1500, height: 1300 }, deviceScaleFactor: Number(scale ?? 1) });
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.studio && window.studio.done !== null, null, { timeout: 90000 });
  const rate = async label => {
    const a = await page.evaluate(() => window.studio.timing.animationFrames);
    await page.waitForTimeout(2000);
    const b = await page.evaluate(() => window.studio.timing.animationFrames);
    console.log(`${label}: ${(b - a) / 2} animation frames/s`);
  };
  console.log(await page.evaluate(() => document.getElementById('backend').textContent));
  await rate('idle');
  await page.click('#play'); await rate('playing'); await page.click('#play');
  await page.evaluate(() => { document.getElementById('plots').style.display = 'none'; });
  await page.click('#play'); await rate('playing, plots hidden'); await page.click('#play');
  console.log('render scale', await page.evaluate(() => window.studio.renderScale));
} finally {
  await browser.close();
}
