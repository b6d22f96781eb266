// The report page in a real browser (Debian's chromium, headless, driven by Playwright-core):
//   node web/viewer_test.cjs REPORT/index.html [SCREENSHOT.png]
// Passes when the page loads with no console errors and no request beyond the file itself
// (it is self-contained), every figure decodes, the viewer's canvas draws the mesh (pixels
// that are not background), and a drag turns the view (the camera moves, the pixels change).
const path = require('path');
const { pathToFileURL } = require('url');
const { chromium } = require('playwright-core');

const [page_path, screenshot] = process.argv.slice(2);
if (!page_path) {
  console.error('usage: node viewer_test.cjs REPORT/index.html [SCREENSHOT.png]');
  process.exit(2);
}

// Pixels of the viewer's canvas unlike its background, and how many differ from the
// picture kept by the previous call.
function canvasStats() {
  const canvas = document.querySelector('#viewer canvas');
  const copy = document.createElement('canvas');
  copy.width = canvas.width;
  copy.height = canvas.height;
  const context = copy.getContext('2d');
  context.drawImage(canvas, 0, 0);
  const data = context.getImageData(0, 0, copy.width, copy.height).data;
  const background = [244, 244, 242];
  let drawn = 0, changed = 0;
  const before = window.__previousPixels;
  for (let i = 0; i < data.length; i += 4) {
    const d = Math.abs(data[i] - background[0]) + Math.abs(data[i + 1] - background[1]) +
      Math.abs(data[i + 2] - background[2]);
    if (d > 24) ++drawn;
    if (before && Math.abs(data[i] - before[i]) + Math.abs(data[i + 1] - before[i + 1]) +
      Math.abs(data[i + 2] - before[i + 2]) > 24) ++changed;
  }
  window.__previousPixels = data;
  const p = window.semfieldViewer.camera.position;
  return { pixels: data.length / 4, drawn, changed, camera: [p.x, p.y, p.z] };
}

(async () => {
  const failures = [];
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--ignore-gpu-blocklist'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
    const url = pathToFileURL(path.resolve(page_path)).href;
    page.on('console', (m) => { if (m.type() === 'error') failures.push('console error: ' + m.text()); });
    page.on('pageerror', (e) => failures.push('page error: ' + e.message));
    page.on('request', (r) => {
      if (r.url() !== url && !r.url().startsWith('data:')) failures.push('request beyond the page: ' + r.url());
    });
    await page.goto(url);
    try {
      await page.waitForFunction(() => window.semfieldViewer && window.semfieldViewer.ready, null,
        { timeout: 60000 });
    } catch (e) {
      failures.push('the viewer never became ready: ' + e.message);
      throw e;
    }
    const images = await page.evaluate(() => Array.from(document.images).map(
      (img) => ({ alt: img.alt, ok: img.complete && img.naturalWidth > 0 })));
    if (images.length === 0) failures.push('the page shows no figure');
    for (const img of images) if (!img.ok) failures.push('figure does not decode: ' + img.alt);

    const first = await page.evaluate(canvasStats);
    console.log(`viewer: ${first.drawn} of ${first.pixels} pixels drawn`);
    if (first.drawn < 0.02 * first.pixels) failures.push('the viewer draws (almost) nothing');

    const box = await page.locator('#viewer canvas').boundingBox();
    const x = box.x + box.width / 2, y = box.y + box.height / 2;
    await page.mouse.move(x, y);
    await page.mouse.down();
    await page.mouse.move(x + 180, y + 40, { steps: 12 });
    await page.mouse.up();
    await page.waitForTimeout(300);
    const turned = await page.evaluate(canvasStats);
    const moved = Math.hypot(...turned.camera.map((c, k) => c - first.camera[k]));
    console.log(`drag: camera moved ${moved.toPrecision(3)}, ${turned.changed} pixels changed`);
    if (!(moved > 0)) failures.push('a drag does not move the camera');
    if (turned.changed < 0.01 * turned.pixels) failures.push('a drag does not change the picture');
    if (screenshot) await page.screenshot({ path: screenshot });
  } catch (e) {
    if (!failures.length) failures.push(e.message);
  } finally {
    await browser.close();
  }
  for (const f of failures) console.error('FAIL: ' + f);
  process.exit(failures.length ? 1 : 0);
})();
