// Opens a mocap-view page in headless Chromium (driven by npm playwright-core, offline: every
// request that leaves the page is refused and counted), sets a frame, takes a screenshot and
// checks that it shows the body: enough non-background pixels, and skin-coloured ones, in the
// middle of the picture. As a control, the same picture with the body, skeleton and truth
// hidden must be empty there (so the check can fail).
// Usage: node viewer_check.mjs NPM_PREFIX CHROMIUM PAGE.html SCREENSHOT.png [EXPECT_CAMERAS]
// Exit 0 when every check holds, 1 otherwise.
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'fs';
import { createRequire } from 'module';
import { tmpdir } from 'os';
import { join, resolve } from 'path';
import { pathToFileURL } from 'url';

const [npmPrefix, chromiumPath, page, screenshotPath, cameraText] = process.argv.slice(2);
const require = createRequire(join(npmPrefix, 'node_modules', 'noop.js'));
const { chromium } = require('playwright-core');
const { PNG } = require('pngjs');

let failures = 0;
const fail = (message) => { console.error('FAIL ' + message); failures++; };

const profile = mkdtempSync(join(tmpdir(), 'mocap-view-chromium-'));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: chromiumPath,
  headless: true,
  viewport: { width: 1024, height: 768 },
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
         '--disable-component-update', '--disable-sync', '--no-first-run',
         // WebGL on the CPU (SwiftShader): there is no GPU in headless test runs.
         '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
let requests = 0;
await context.route('**/*', (route) => {
  const url = route.request().url();
  if (url.startsWith('file:') || url.startsWith('data:')) return route.continue();
  requests++;
  return route.abort();
});
const tab = await context.newPage();
const errors = [];
tab.on('pageerror', (error) => errors.push(String(error)));
tab.on('console', (message) => { if (message.type() === 'error') errors.push(message.text()); });
try {
  await tab.goto(pathToFileURL(resolve(page)).href);
  await tab.waitForFunction(() => window.mocapViewer && window.mocapViewer.ready, null, { timeout: 60000 });
  const info = await tab.evaluate(() => ({
    frames: window.mocapViewer.frames, hasMesh: window.mocapViewer.hasMesh,
    cameras: window.mocapViewer.cameras, hasTruth: window.mocapViewer.hasTruth,
    webgl: !!document.getElementById('view').getContext('webgl2'),
  }));
  console.log(`page: ${info.frames} frames, mesh ${info.hasMesh}, ${info.cameras} cameras, truth ${info.hasTruth}`);
  if (!info.hasMesh) fail('the page has no body mesh');
  if (cameraText !== undefined && info.cameras !== Number(cameraText)) {
    fail(`${info.cameras} cameras drawn, expected ${cameraText}`);
  }

  const shoot = async (layers, panel = true) => {
    await tab.evaluate(([layers, panel]) => {
      document.getElementById('panel').style.display = panel ? '' : 'none';
      const viewer = window.mocapViewer;
      viewer.show(layers);
      viewer.setFrame(Math.floor(viewer.frames / 2));
      viewer.render();
    }, [layers, panel]);
    await tab.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    return await tab.screenshot({ type: 'png' });
  };
  // The middle of the picture: a third of the width, the middle 70 % of the height.
  const analyse = (buffer) => {
    const png = PNG.sync.read(buffer);
    const at = (x, y) => { const i = 4 * (y * png.width + x); return [png.data[i], png.data[i + 1], png.data[i + 2]]; };
    const background = at(png.width - 5, png.height - 5);  // a corner: background colour
    let changed = 0, skin = 0, total = 0;
    for (let y = Math.floor(0.15 * png.height); y < 0.85 * png.height; ++y) {
      for (let x = Math.floor(png.width / 3); x < (2 * png.width) / 3; ++x) {
        const [r, g, b] = at(x, y);
        total++;
        if (Math.abs(r - background[0]) + Math.abs(g - background[1]) + Math.abs(b - background[2]) > 60) changed++;
        // The body's warm skin tone as lit (not the yellow skeleton, green joints or grey lines).
        if (r > 100 && r - g >= 15 && r - g <= 70 && g - b >= 5 && g - b <= 55) skin++;
      }
    }
    return { changed: changed / total, skin: skin / total, width: png.width, height: png.height };
  };
  const all = { body: true, skeleton: true, truth: true, cameras: true, floor: true };
  writeFileSync(screenshotPath, await shoot(all));  // the picture for people, with the panel
  // The checks on the 3-D view alone (the panel can overlap the middle third).
  const shown = analyse(await shoot(all, false));
  const empty = analyse(await shoot({ body: false, skeleton: false, truth: false, cameras: false, floor: false }, false));
  console.log(`screenshot ${shown.width}x${shown.height}: middle ${(100 * shown.changed).toFixed(1)} % ` +
              `non-background, ${(100 * shown.skin).toFixed(1)} % skin; hidden: ${(100 * empty.changed).toFixed(2)} %`);
  if (!(shown.changed > 0.04)) fail('the middle of the picture shows too little of the body');
  if (!(shown.skin > 0.02)) fail('no skin-coloured body pixels in the middle of the picture');
  if (!(empty.changed < 0.002)) fail('the control picture (everything hidden) is not empty');
} catch (error) {
  fail(String(error));
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
}
if (errors.length) fail('the page reported errors: ' + errors.slice(0, 3).join(' | '));
if (requests) fail(`the page asked the network ${requests} times`);
process.exit(failures > 0 ? 1 : 0);
