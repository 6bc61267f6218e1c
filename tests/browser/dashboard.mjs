// The fleet dashboard in headless Chromium (Debian's `chromium`, or $CHROMIUM; WebGL through
// SwiftShader), against the reachmap server given as the first argument, with its write key as
// the second. Prints one JSON line of findings for tests/fleet.rs to judge:
//   - console errors and page errors (a 404 of a tile outside the data is by design and left out);
//   - pixels: the map screenshot with and without each layer (base map, hillshade of the
//     server's DEM, reach tiles, sites);
//   - a vehicle PUT: ms until it is in the list and on the map;
//   - its best option as the page shows it after a click (compared by the Rust test with
//     GET /v1/reach), the displayed excess before and after the m/ft toggle, and the speed
//     before and after the m/s/kt toggle;
//   - a stale vehicle: greyed in the list;
//   - the URL hash after the selection.
// With a third argument (a folder) it also writes the screenshots there.
import puppeteer from 'puppeteer-core';
import { writeFileSync } from 'node:fs';

const [base, key, shots] = process.argv.slice(2);
const A = { lat: 52.884909, lon: -1.328115, alt_m: 1088, heading_deg: 20, aircraft: 'c182', eas_mps: 55 };

async function put(id, report) {
  const r = await fetch(`${base}/v1/fleet/${id}`, {
    method: 'PUT',
    headers: { authorization: `Bearer ${key}`, 'content-type': 'application/json' },
    body: JSON.stringify(report),
  });
  if (r.status >= 300) throw new Error(`PUT ${id}: ${r.status} ${await r.text()}`);
  return r.json();
}

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-dev-shm-usage', '--enable-unsafe-swiftshader', '--use-angle=swiftshader',
    '--ignore-gpu-blocklist'],
});
const out = { errors: [] };
try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 800 });
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const url = (m.location() && m.location().url) || '';
    if (/\/v1\/(tiles|terrain)\//.test(url) && /404/.test(m.text())) return;
    out.errors.push(`${m.text()} ${url}`);
  });
  page.on('pageerror', (e) => out.errors.push(`pageerror: ${e.message}`));
  await page.goto(`${base}/#map=10/52.86/-1.33`);
  await page.waitForFunction('window.dashboard && window.dashboard.loaded && window.dashboard.state.snapshot',
    { timeout: 120000 });
  // Settled: the base map, tile and site sources loaded and the camera still (the fleet's own
  // sources change every second, so the map as a whole need never be idle), then two frames.
  const settle = async () => {
    await page.waitForFunction(() => {
      const m = window.dashboard.map;
      const sources = ['countries', 'reach', 'sites', 'runways'].concat(window.dashboard.terrain ? ['terrain'] : []);
      return !m.isMoving() && sources.every((s) => m.getSource(s) && m.isSourceLoaded(s));
    }, { timeout: 120000 });
    await new Promise((r) => setTimeout(r, 800));
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  };
  await page.waitForFunction('window.dashboard.state.sites.size > 0', { timeout: 60000 });
  await settle();

  // Pixels: the map with each layer group turned off in turn.
  const shot = async () => (await page.screenshot({ clip: await page.$eval('#map', (el) => {
    const r = el.getBoundingClientRect();
    return { x: r.x, y: r.y, width: r.width, height: r.height };
  }), encoding: 'base64' }));
  // A visibility change, then a frame drawn after it (on a loaded machine the next two
  // screenshots could otherwise both show the map before the change, and agree).
  const visibility = async (layers, v) => {
    await page.evaluate((layers, v) => new Promise((drawn) => {
      const m = window.dashboard.map;
      for (const l of layers) m.setLayoutProperty(l, 'visibility', v);
      m.once('render', () => requestAnimationFrame(() => requestAnimationFrame(drawn)));
      m.triggerRepaint();
    }), layers, v);
    await settle();
  };
  const differing = (a, b) => page.evaluate(async (a, b) => {
    const load = (s) => new Promise((res) => { const i = new Image(); i.onload = () => res(i); i.src = `data:image/png;base64,${s}`; });
    const [ia, ib] = await Promise.all([load(a), load(b)]);
    const px = (img) => {
      const c = document.createElement('canvas');
      c.width = img.width; c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, img.width, img.height).data;
    };
    const [pa, pb] = [px(ia), px(ib)];
    let n = 0;
    for (let i = 0; i < pa.length; i += 4) {
      if (Math.abs(pa[i] - pb[i]) + Math.abs(pa[i + 1] - pb[i + 1]) + Math.abs(pa[i + 2] - pb[i + 2]) > 24) n++;
    }
    return { differing: n, pixels: pa.length / 4 };
  }, a, b);
  // A screenshot once two taken half a second apart agree (terrain tiles and their hillshade
  // arrive over several frames after the sources report loaded).
  const stableShot = async () => {
    let prev = await shot();
    for (let i = 0; i < 30; i++) {
      await new Promise((r) => setTimeout(r, 500));
      const next = await shot();
      if ((await differing(prev, next)).differing === 0) return next;
      prev = next;
    }
    throw new Error('the map never settled for a screenshot');
  };
  // The attribution lists the sources of the visible layers: hidden, so that only the layers'
  // own pixels are compared.
  await page.evaluate(() => { document.querySelector('.maplibregl-ctrl-attrib').style.visibility = 'hidden'; });
  const all = await stableShot();
  await visibility(['reach'], 'none');
  const noTiles = await stableShot();
  await visibility(['site-clusters', 'site-points', 'runway-lines'], 'none');
  const noSites = await stableShot();
  out.terrain = await page.evaluate(() => Boolean(window.dashboard.terrain && window.dashboard.map.getLayer('hillshade')));
  const shaded = out.terrain ? ['hillshade'] : [];
  await visibility([...shaded, 'land', 'borders'], 'none');
  const nothing = await stableShot();
  out.pixels = {
    tiles: await differing(all, noTiles),
    sites: await differing(noTiles, noSites),
    base: await differing(noSites, nothing),
  };
  await visibility(['reach', 'site-clusters', 'site-points', 'runway-lines', 'land', 'borders', ...shaded], 'visible');
  await page.evaluate(() => { document.querySelector('.maplibregl-ctrl-attrib').style.visibility = ''; });

  // A vehicle PUT appears in the list and on the map.
  const now = () => new Date().toISOString();
  const started = Date.now();
  await put('G-TEST', { ...A, time: now() });
  await page.waitForFunction(() => document.querySelector('#list li[data-id="G-TEST"]')
    && window.dashboard.map.querySourceFeatures('vehicles').some((f) => f.properties.id === 'G-TEST'), { timeout: 10000 });
  out.appear_ms = Date.now() - started;
  // Its reach arrives; click it and read the best option.
  await page.waitForFunction(() => {
    const v = window.dashboard.state.vehicles.get('G-TEST');
    return v && v.view.reach && v.view.reach.current;
  }, { timeout: 60000 });
  await page.click('#list li[data-id="G-TEST"]');
  await page.waitForSelector('#detail tr.option', { timeout: 10000 });
  const option = () => page.$eval('#detail tr.option', (tr) => ({
    site_id: tr.dataset.siteId,
    landing_heading_deg: Number(tr.dataset.landingHeadingDeg),
    excess_m: Number(tr.dataset.excessM),
    excess_text: tr.querySelector('.excess').textContent,
    speed_text: document.querySelector('#detail .speed').textContent,
  }));
  out.best = await option();
  out.query = A;
  await page.click('#units-len');
  await page.click('#units-speed');
  await page.waitForFunction(() => /ft/.test(document.querySelector('#detail tr.option .excess').textContent));
  const after = await option();
  out.excess_text_ft = after.excess_text;
  out.speed_text_kt = after.speed_text;
  out.list_excess_ft = await page.$eval('#list li[data-id="G-TEST"] .excess', (e) => e.textContent);
  out.hash = await page.evaluate(() => location.hash);
  await page.click('#units-len');
  await page.click('#units-speed');

  // A vehicle whose report is older than the stale age is greyed at once.
  const staleAfter = await page.evaluate(() => window.dashboard.state.staleAfterS);
  await put('G-STALE', { ...A, lat: 52.95, lon: -1.2, heading_deg: 250, time: new Date(Date.now() - (staleAfter + 5) * 1000).toISOString() });
  await page.waitForSelector('#list li[data-id="G-STALE"]', { timeout: 10000 });
  out.stale = await page.$eval('#list li[data-id="G-STALE"]', (li) => ({
    class: li.className,
    opacity: getComputedStyle(li).opacity,
  }));
  out.fresh_class = await page.$eval('#list li[data-id="G-TEST"]', (li) => li.className);

  if (out.terrain) {
    // The hillshade where the shipped DEM has relief (the 3″ Cumberland Mountains; the East
    // Midlands' 5′ cells are too gentle to show at zoom 10), then back; after the timed
    // checks, so that its tiles are not drawn while a vehicle's appearance is timed.
    const view = await page.evaluate(() => ({ center: window.dashboard.map.getCenter(), zoom: window.dashboard.map.getZoom() }));
    await page.evaluate(() => window.dashboard.map.jumpTo({ center: [-84.25, 36.6], zoom: 10 }));
    await settle();
    await page.evaluate(() => { document.querySelector('.maplibregl-ctrl-attrib').style.visibility = 'hidden'; });
    const hills = await stableShot();
    await visibility(shaded, 'none');
    out.pixels.hillshade = await differing(hills, await stableShot());
    await visibility(shaded, 'visible');
    await page.evaluate(() => { document.querySelector('.maplibregl-ctrl-attrib').style.visibility = ''; });
    await page.evaluate((v) => window.dashboard.map.jumpTo(v), view);
    await settle();
  }

  if (shots) {
    // The fleet over the East Midlands with footprints, then zoomed in with the runway labels.
    await page.evaluate(() => window.dashboard.map.jumpTo({ center: [-1.22, 52.93], zoom: 8.7 }));
    await new Promise((r) => setTimeout(r, 3000));
    await page.waitForFunction(() => [...window.dashboard.state.footprints.values()].every((f) => !f.busy), { timeout: 120000 });
    await settle();
    writeFileSync(`${shots}/dashboard_fleet.png`, await page.screenshot());
    await page.click('#list li[data-id="G-TEST"]');
    await page.evaluate(() => window.dashboard.map.jumpTo({ center: [-1.33, 52.845], zoom: 11.4 }));
    await page.waitForFunction(() => document.querySelectorAll('.rwy-label').length > 0, { timeout: 30000 });
    await settle();
    writeFileSync(`${shots}/dashboard_zoom.png`, await page.screenshot());
  }
} catch (e) {
  out.errors.push(`driver: ${e.stack || e}`);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
