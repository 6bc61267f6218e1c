// reachmap fleet dashboard: the live fleet (GET /v1/fleet/stream), each vehicle's reach and
// footprint, the landing sites and the reachable-height tiles on an offline base map.
// Everything comes from the server that serves this page; the state the page shows is kept in
// `state` and drawn by `render` (list, detail, map sources), at most once per animation frame.
import * as maplibregl from '/web/maplibre-gl.mjs';

const FT_M = 0.3048;
const KT_MPS = 1852 / 3600;
// Join heights above the site of the three circuit legs (method §10: 500, 1000, 2000 ft).
const JOIN_HEIGHT_M = { final: 152.4, base: 304.8, downwind: 609.6 };
// Footprints are fetched for every vehicle while the fleet is this small, else only for the
// selected one; each at most once per FOOTPRINT_EVERY_MS (they are solved exactly).
const FOOTPRINT_ALL_UP_TO = 20;
const FOOTPRINTS_AT_ONCE = 2;
const FOOTPRINT_EVERY_MS = 10000;
const LABEL_MIN_ZOOM = 11;
const SITES_MIN_ZOOM = 5;

const hash = new URLSearchParams(location.hash.slice(1));
const state = {
  vehicles: new Map(), // id -> { view, receivedAt }
  selected: hash.get('v') || null,
  aircraft: hash.get('ac') || 'c182',
  windCase: hash.get('wc') || 'calm',
  len: hash.get('len') === 'ft' ? 'ft' : 'm',
  speed: hash.get('speed') === 'kt' ? 'kt' : 'mps',
  staleAfterS: 30,
  footprints: new Map(), // id -> { at, feature }
  sites: new Map(), // site id -> GeoJSON feature
  connected: false,
  snapshot: false,
};
window.dashboard = { state, loaded: false };

const [z0, lat0, lon0] = (hash.get('map') || '9/52.83/-1.33').split('/').map(Number);
const map = new maplibregl.Map({
  container: 'map',
  center: [Number.isFinite(lon0) ? lon0 : -1.33, Number.isFinite(lat0) ? lat0 : 52.83],
  zoom: Number.isFinite(z0) ? z0 : 9,
  minZoom: 2,
  maxZoom: 16,
  attributionControl: { compact: false },
  fadeDuration: 0,
  style: {
    version: 8,
    sources: {
      countries: {
        type: 'geojson',
        data: '/web/countries-50m.geojson',
        attribution: 'Natural Earth (public domain) via world-atlas',
      },
    },
    layers: [
      { id: 'sea', type: 'background', paint: { 'background-color': '#b8d2df' } },
      { id: 'land', type: 'fill', source: 'countries', paint: { 'fill-color': '#eef0e4' } },
      { id: 'borders', type: 'line', source: 'countries',
        paint: { 'line-color': '#8c917c', 'line-width': ['interpolate', ['linear'], ['zoom'], 3, 0.5, 10, 1.5] } },
    ],
  },
});
window.dashboard.map = map;
map.addControl(new maplibregl.NavigationControl({ showCompass: false }), 'top-right');
map.addControl(new maplibregl.ScaleControl({ unit: state.len === 'ft' ? 'imperial' : 'metric' }), 'bottom-left');

// ---------- formatting ----------
const fmtLen = (m) => (m == null || !Number.isFinite(m) ? '–'
  : state.len === 'ft' ? `${Math.round(m / FT_M).toLocaleString('en')} ft` : `${Math.round(m).toLocaleString('en')} m`);
const fmtSpeed = (mps) => (mps == null || !Number.isFinite(mps) ? '–'
  : state.speed === 'kt' ? `${(mps / KT_MPS).toFixed(0)} kt` : `${mps.toFixed(1)} m/s`);
const fmtAge = (s) => (s < 90 ? `${Math.max(0, s).toFixed(0)} s` : `${(s / 60).toFixed(0)} min`);
const esc = (s) => String(s).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);

function ageOf(entry) {
  return entry.view.age_s + (performance.now() - entry.receivedAt) / 1000;
}
function isStale(entry) {
  return entry.view.stale || ageOf(entry) > state.staleAfterS;
}
/** 0 = nothing reachable (or not known yet), then the smallest excess first. */
function riskKey(entry) {
  const r = entry.view.reach;
  if (!r || r.reachable === 0) return [0, r && r.excess_m != null ? r.excess_m : -Infinity];
  return [1, r.excess_m];
}
function colourOf(entry) {
  if (isStale(entry)) return '#8b949a';
  const r = entry.view.reach;
  if (!r || r.reachable === 0) return '#d62728';
  if (r.excess_m < 1000) return '#f28e2b';
  return '#2ca02c';
}
/** The runway of a reach option, e.g. "EGNX 27" (the site name's ICAO code and the landing direction). */
function runwayOf(option) {
  const icao = (option.name.match(/\(([A-Z0-9]{3,4})\)/) || [])[1];
  const site = state.sites.get(option.site_id);
  let ident = null;
  if (site) {
    const end = site.properties.ends.find((e) => Math.abs(((e.landing_heading_deg - option.landing_heading_deg + 540) % 360) - 180) < 1);
    ident = end && end.ident;
  }
  ident = ident || `${Math.round(option.landing_heading_deg)}°`;
  return `${icao || option.name.replace(/\s+\S+\/\S+$/, '')} ${ident}`;
}

// ---------- URL hash ----------
function writeHash() {
  const c = map.getCenter();
  const h = new URLSearchParams();
  h.set('map', `${map.getZoom().toFixed(2)}/${c.lat.toFixed(5)}/${c.lng.toFixed(5)}`);
  h.set('ac', state.aircraft);
  h.set('wc', state.windCase);
  if (state.selected) h.set('v', state.selected);
  if (state.len === 'ft') h.set('len', 'ft');
  if (state.speed === 'kt') h.set('speed', 'kt');
  history.replaceState(null, '', `#${h.toString().replace(/%2F/g, '/')}`);
}

// ---------- status ----------
function setStatus(text, error = false) {
  const el = document.getElementById('status');
  el.textContent = text;
  el.classList.toggle('error', error);
}

// ---------- the reach tiles ----------
function tileUrl() {
  return `/v1/tiles/${encodeURIComponent(state.aircraft)}/${encodeURIComponent(state.windCase)}/tilejson.json`;
}
function setTiles() {
  if (map.getLayer('reach')) map.removeLayer('reach');
  if (map.getSource('reach')) map.removeSource('reach');
  map.addSource('reach', { type: 'raster', url: new URL(tileUrl(), location.href).href, tileSize: 256 });
  map.addLayer({ id: 'reach', type: 'raster', source: 'reach', paint: { 'raster-opacity': 0.6, 'raster-fade-duration': 0 } }, 'borders');
  document.getElementById('legend-what').textContent = `${state.aircraft}, wind case ${state.windCase}`;
}

// ---------- hillshade of the server's DEM ----------
/** A hillshade under the reach tiles from the server's terrain tiles, if it has a DEM (else its
 * TileJSON is a 404 and the base map stays flat). */
async function addHillshade() {
  const url = new URL('/v1/terrain/tilejson.json', location.href).href;
  const r = await fetch(url);
  if (!r.ok) return;
  const doc = await r.json();
  map.addSource('terrain', { type: 'raster-dem', url, encoding: doc.encoding, tileSize: doc.tileSize });
  map.addLayer({ id: 'hillshade', type: 'hillshade', source: 'terrain',
    paint: { 'hillshade-exaggeration': 0.6, 'hillshade-shadow-color': '#59604a',
      'hillshade-highlight-color': '#ffffff', 'hillshade-accent-color': '#59604a' } }, 'borders');
  window.dashboard.terrain = true;
}

async function fillSelectors() {
  const [aircraft, cases] = await Promise.all([
    fetch('/v1/aircraft').then((r) => r.json()),
    fetch('/v1/wind-cases').then((r) => r.json()),
  ]);
  const fill = (el, items, current) => {
    el.innerHTML = items.map((i) => `<option value="${esc(i.id)}">${esc(i.id)}</option>`).join('');
    el.value = items.some((i) => i.id === current) ? current : items[0] && items[0].id;
    return el.value;
  };
  state.aircraft = fill(document.getElementById('aircraft'), aircraft.aircraft, state.aircraft);
  state.windCase = fill(document.getElementById('wind-case'), cases.wind_cases, state.windCase);
}

// ---------- landing sites ----------
let sitesTimer = null;
function loadSitesSoon() {
  clearTimeout(sitesTimer);
  sitesTimer = setTimeout(loadSites, 150);
}
async function loadSites() {
  if (map.getZoom() < SITES_MIN_ZOOM) return;
  const b = map.getBounds();
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  const bbox = [clamp(b.getWest(), -180, 180), clamp(b.getSouth(), -90, 90), clamp(b.getEast(), -180, 180), clamp(b.getNorth(), -90, 90)]
    .map((v) => v.toFixed(4)).join(',');
  let offset = 0;
  for (let page = 0; page < 5 && offset != null; page++) {
    const r = await fetch(`/v1/sites?bbox=${bbox}&limit=1000&offset=${offset}`);
    if (!r.ok) break;
    const fc = await r.json();
    for (const f of fc.features) state.sites.set(f.id, f);
    offset = fc.next_offset;
  }
  const points = [];
  const lines = [];
  for (const f of state.sites.values()) {
    const p = f.properties;
    const label = `${(p.name.match(/\(([A-Z0-9]{3,4})\)/) || [])[1] || ''} ${p.ends.map((e) => e.ident).join('/')}`.trim();
    points.push({ type: 'Feature', id: undefined, properties: { id: f.id, name: p.name, label },
      geometry: { type: 'Point', coordinates: p.aiming_point } });
    if (f.geometry) lines.push({ type: 'Feature', properties: { id: f.id }, geometry: f.geometry });
  }
  map.getSource('sites').setData({ type: 'FeatureCollection', features: points });
  map.getSource('runways').setData({ type: 'FeatureCollection', features: lines });
  drawRunwayLabels();
}

const labelMarkers = [];
function drawRunwayLabels() {
  for (const m of labelMarkers.splice(0)) m.remove();
  if (map.getZoom() < LABEL_MIN_ZOOM) return;
  const b = map.getBounds();
  for (const f of state.sites.values()) {
    if (labelMarkers.length >= 200) break;
    const [lon, lat] = f.properties.aiming_point;
    if (!b.contains([lon, lat])) continue;
    const el = document.createElement('div');
    el.className = 'rwy-label';
    el.textContent = f.properties.ends.map((e) => e.ident).join('/');
    el.title = f.properties.name;
    labelMarkers.push(new maplibregl.Marker({ element: el, anchor: 'bottom', offset: [0, -6] }).setLngLat([lon, lat]).addTo(map));
  }
}

// ---------- the fleet stream ----------
let stream = null;
function connect() {
  if (stream) stream.close();
  stream = new EventSource('/v1/fleet/stream');
  stream.addEventListener('open', () => { state.connected = true; setStatus('live'); });
  stream.addEventListener('error', () => { state.connected = false; setStatus('connection lost: reconnecting…', true); });
  stream.addEventListener('snapshot', (e) => {
    const d = JSON.parse(e.data);
    state.staleAfterS = d.stale_after_s;
    state.vehicles.clear();
    for (const v of d.vehicles) upsert(v);
    state.snapshot = true;
    renderSoon();
  });
  stream.addEventListener('vehicle', (e) => { upsert(JSON.parse(e.data)); renderSoon(); });
  stream.addEventListener('removed', (e) => {
    const { id } = JSON.parse(e.data);
    state.vehicles.delete(id);
    state.footprints.delete(id);
    renderSoon();
  });
  // This page fell too far behind the stream and missed events: start again from a snapshot.
  stream.addEventListener('lagged', () => connect());
}
function upsert(view) {
  const before = state.vehicles.get(view.id);
  state.vehicles.set(view.id, { view, receivedAt: performance.now() });
  const moved = !before || before.view.report.time !== view.report.time;
  if (moved || !state.footprints.has(view.id)) footprintSoon(view.id);
}

// ---------- footprints ----------
let footprintsInFlight = 0;
function wantsFootprint(id) {
  return state.vehicles.size <= FOOTPRINT_ALL_UP_TO || id === state.selected;
}
async function footprintSoon(id) {
  const entry = state.vehicles.get(id);
  const known = state.footprints.get(id);
  if (!entry || !wantsFootprint(id) || !entry.view.reach || !entry.view.reach.best) return;
  if (known && (known.busy || performance.now() - known.at < FOOTPRINT_EVERY_MS)) return;
  // At most FOOTPRINTS_AT_ONCE in flight: the others are asked for on a later tick.
  if (footprintsInFlight >= FOOTPRINTS_AT_ONCE) return;
  const r = entry.view.report;
  const best = entry.view.reach.best;
  // Drawn at the elevation of the vehicle's best landing site (its join altitude less the leg's height).
  const floor = best.join_alt_m - (JOIN_HEIGHT_M[best.join] || 0);
  if (!(floor < r.alt_m)) return;
  const q = new URLSearchParams({ lat: r.lat, lon: r.lon, alt_m: r.alt_m, heading_deg: r.heading_deg,
    aircraft: r.aircraft, floor_m: floor.toFixed(1), step_deg: 10 });
  if (r.wind) q.set('wind', r.wind);
  if (r.wind_case) q.set('wind_case', r.wind_case);
  if (r.eas_mps != null) q.set('eas_mps', r.eas_mps);
  state.footprints.set(id, { at: performance.now(), busy: true, feature: known && known.feature, time: known && known.time });
  footprintsInFlight += 1;
  try {
    const resp = await fetch(`/v1/footprint?${q}`);
    const feature = resp.ok ? await resp.json() : null;
    // A refused footprint keeps the previous one, drawn as not current.
    state.footprints.set(id, { at: performance.now(), busy: false, feature: feature || (known && known.feature),
      time: feature ? r.time : known && known.time });
  } catch (_) {
    state.footprints.set(id, { at: performance.now(), busy: false, feature: known && known.feature });
  }
  footprintsInFlight -= 1;
  renderSoon();
}

// ---------- drawing ----------
let renderQueued = false;
function renderSoon() {
  if (renderQueued) return;
  renderQueued = true;
  requestAnimationFrame(() => { renderQueued = false; render(); });
}

function sorted() {
  return [...state.vehicles.values()].sort((a, b) => {
    const [ka, kb] = [riskKey(a), riskKey(b)];
    return ka[0] - kb[0] || ka[1] - kb[1] || a.view.id.localeCompare(b.view.id);
  });
}

function render() {
  renderList();
  renderDetail();
  renderMap();
}

function renderList() {
  const list = document.getElementById('list');
  const entries = sorted();
  document.getElementById('count').textContent = `(${entries.length})`;
  // One element per vehicle, kept across renders (a click never lands on a replaced element).
  const keep = new Set(entries.map((e) => e.view.id));
  for (const li of [...list.children]) if (!keep.has(li.dataset.id)) li.remove();
  const byId = new Map([...list.children].map((li) => [li.dataset.id, li]));
  entries.forEach((e, i) => {
    const v = e.view;
    const r = v.reach;
    const stale = isStale(e);
    let li = byId.get(v.id);
    if (!li) {
      li = document.createElement('li');
      li.dataset.id = v.id;
    }
    const what = !r ? (v.reach_error ? esc(v.reach_error.detail || v.reach_error.title) : 'computing…')
      : r.best ? `${esc(runwayOf(r.best))} · ${r.reachable} reachable` : 'no site in range';
    const excess = r && r.excess_m != null ? fmtLen(r.excess_m) : '–';
    li.className = `vehicle${stale ? ' stale' : ''}${v.id === state.selected ? ' selected' : ''}`;
    li.dataset.stale = String(stale);
    const html = `<span class="dot" style="background:${colourOf(e)}"></span>
      <span class="id">${esc(v.id)}</span><span class="excess">${excess}</span>
      <span class="sub">${what} · ${fmtLen(v.report.alt_m)} · ${fmtAge(ageOf(e))} ago</span>`;
    if (li.rendered !== html) {
      li.innerHTML = html;
      li.rendered = html;
    }
    if (list.children[i] !== li) list.insertBefore(li, list.children[i] || null);
  });
}

function renderDetail() {
  const el = document.getElementById('detail');
  const entry = state.selected && state.vehicles.get(state.selected);
  if (!entry) { el.hidden = true; return; }
  el.hidden = false;
  const v = entry.view;
  const r = v.reach;
  const stale = isStale(entry);
  el.classList.toggle('stale', stale);
  const notes = [];
  if (stale) notes.push(`stale: last report ${fmtAge(ageOf(entry))} ago — this is not the current situation`);
  if (r && !r.current) notes.push('reach of an earlier report; the latest is being computed');
  if (v.reach_error) notes.push(esc(v.reach_error.detail || v.reach_error.title));
  const rows = r && r.options ? r.options.slice(0, 6).map((o) => `<tr class="option" data-site-id="${esc(o.site_id)}"
      data-landing-heading-deg="${o.landing_heading_deg}" data-excess-m="${o.excess_after_margins_m}">
      <td>${esc(runwayOf(o))}</td><td>${esc(o.circuit)}</td><td>${esc(o.join)}</td>
      <td class="num">${fmtLen(o.join_alt_m)}</td><td class="num excess">${fmtLen(o.excess_after_margins_m)}</td>
      <td>${o.reachable ? 'yes' : 'no'}</td></tr>`).join('') : '';
  const rep = v.report;
  el.innerHTML = `<h3>${esc(v.id)} <small>${esc(rep.aircraft)}</small></h3>
    <div>alt <span class="alt">${fmtLen(rep.alt_m)}</span> · hdg ${Math.round(rep.heading_deg)}° ·
      EAS <span class="speed">${fmtSpeed(rep.eas_mps != null ? rep.eas_mps : null)}</span> ·
      wind ${esc(rep.wind || rep.wind_case || 'calm')} · ${fmtAge(ageOf(entry))} ago</div>
    ${notes.map((n) => `<div class="note">${n}</div>`).join('')}
    ${rows ? `<table><thead><tr><th>runway</th><th>circuit</th><th>join</th><th>join alt</th><th>excess</th><th>ok</th></tr></thead>
      <tbody>${rows}</tbody></table>` : '<div>no reach yet</div>'}
    ${r && r.best ? `<div>headwind on landing <span class="headwind">${fmtSpeed(r.best.headwind_mps)}</span></div>` : ''}`;
}

function renderMap() {
  if (!window.dashboard.loaded) return;
  const vehicles = [];
  const lines = [];
  const footprints = [];
  for (const e of state.vehicles.values()) {
    const v = e.view;
    const stale = isStale(e);
    vehicles.push({ type: 'Feature', properties: { id: v.id, heading: v.report.heading_deg, colour: colourOf(e), stale },
      geometry: { type: 'Point', coordinates: [v.report.lon, v.report.lat] } });
    const options = (v.reach && v.reach.options) || [];
    for (const o of options.filter((o) => o.reachable)) {
      lines.push({ type: 'Feature', properties: { id: v.id, excess: o.excess_after_margins_m, stale },
        geometry: { type: 'LineString', coordinates: [[v.report.lon, v.report.lat], [o.join_lon, o.join_lat]] } });
    }
    const fp = state.footprints.get(v.id);
    if (fp && fp.feature && fp.feature.geometry) {
      // Greyed when the vehicle is stale or the footprint is older than its refresh allows.
      const old = performance.now() - fp.at > 1.5 * FOOTPRINT_EVERY_MS;
      footprints.push({ type: 'Feature', properties: { id: v.id, stale: stale || old }, geometry: fp.feature.geometry });
    }
  }
  map.getSource('vehicles').setData({ type: 'FeatureCollection', features: vehicles });
  map.getSource('reach-lines').setData({ type: 'FeatureCollection', features: lines });
  map.getSource('footprints').setData({ type: 'FeatureCollection', features: footprints });
}

function select(id, fly) {
  state.selected = id;
  const e = state.vehicles.get(id);
  if (e && fly) map.flyTo({ center: [e.view.report.lon, e.view.report.lat], zoom: Math.max(map.getZoom(), 10), duration: 600 });
  if (e) footprintSoon(id);
  writeHash();
  render();
}

/** A north-pointing aircraft arrow as an SDF icon (coloured per vehicle by `icon-color`). */
function arrowIcon() {
  const size = 48;
  const c = document.createElement('canvas');
  c.width = c.height = size;
  const g = c.getContext('2d');
  g.fillStyle = '#000';
  g.beginPath();
  g.moveTo(24, 3); g.lineTo(41, 44); g.lineTo(24, 35); g.lineTo(7, 44); g.closePath();
  g.fill();
  return { width: size, height: size, data: new Uint8Array(g.getImageData(0, 0, size, size).data.buffer) };
}

map.on('load', async () => {
  map.addImage('arrow', arrowIcon(), { sdf: true });
  const empty = { type: 'FeatureCollection', features: [] };
  map.addSource('sites', { type: 'geojson', data: empty, cluster: true, clusterMaxZoom: 8, clusterRadius: 36,
    attribution: 'Landing sites: OurAirports (public domain)' });
  map.addSource('runways', { type: 'geojson', data: empty });
  map.addSource('footprints', { type: 'geojson', data: empty });
  map.addSource('reach-lines', { type: 'geojson', data: empty });
  map.addSource('vehicles', { type: 'geojson', data: empty });
  map.addLayer({ id: 'footprint-fill', type: 'fill', source: 'footprints',
    paint: { 'fill-color': ['case', ['get', 'stale'], '#9aa3a8', '#1f6feb'], 'fill-opacity': 0.12 } });
  map.addLayer({ id: 'footprint-line', type: 'line', source: 'footprints',
    paint: { 'line-color': ['case', ['get', 'stale'], '#9aa3a8', '#1f6feb'], 'line-width': 1.5,
      'line-dasharray': ['case', ['get', 'stale'], ['literal', [2, 2]], ['literal', [1, 0]]] } });
  map.addLayer({ id: 'runway-lines', type: 'line', source: 'runways', minzoom: 10,
    paint: { 'line-color': '#39444c', 'line-width': ['interpolate', ['linear'], ['zoom'], 10, 2, 15, 8] } });
  map.addLayer({ id: 'site-clusters', type: 'circle', source: 'sites', filter: ['has', 'point_count'],
    paint: { 'circle-color': '#5b6b75', 'circle-opacity': 0.85, 'circle-stroke-color': '#fff', 'circle-stroke-width': 1.5,
      'circle-radius': ['step', ['get', 'point_count'], 7, 10, 10, 50, 14, 200, 18] } });
  map.addLayer({ id: 'site-points', type: 'circle', source: 'sites', filter: ['!', ['has', 'point_count']],
    paint: { 'circle-color': '#2b3a44', 'circle-radius': ['interpolate', ['linear'], ['zoom'], 6, 2.5, 12, 4],
      'circle-stroke-color': '#fff', 'circle-stroke-width': 1 } });
  map.addLayer({ id: 'reach-lines', type: 'line', source: 'reach-lines',
    paint: { 'line-width': 2, 'line-opacity': ['case', ['get', 'stale'], 0.35, 0.9],
      'line-color': ['case', ['get', 'stale'], '#8b949a',
        ['interpolate', ['linear'], ['get', 'excess'], 0, '#d62728', 1000, '#f28e2b', 3000, '#bcbd22', 6000, '#2ca02c']] } });
  map.addLayer({ id: 'vehicle-symbols', type: 'symbol', source: 'vehicles',
    layout: { 'icon-image': 'arrow', 'icon-size': 0.55, 'icon-rotate': ['get', 'heading'],
      'icon-rotation-alignment': 'map', 'icon-allow-overlap': true, 'icon-ignore-placement': true },
    paint: { 'icon-color': ['get', 'colour'], 'icon-halo-color': '#fff', 'icon-halo-width': 1.5 } });
  map.on('click', 'vehicle-symbols', (e) => select(e.features[0].properties.id, false));
  map.on('click', 'site-clusters', (e) => map.easeTo({ center: e.features[0].geometry.coordinates, zoom: map.getZoom() + 2 }));
  for (const layer of ['vehicle-symbols', 'site-clusters']) {
    map.on('mouseenter', layer, () => { map.getCanvas().style.cursor = 'pointer'; });
    map.on('mouseleave', layer, () => { map.getCanvas().style.cursor = ''; });
  }
  try {
    await fillSelectors();
  } catch (err) {
    setStatus(`aircraft / wind cases not loaded: ${err}`, true);
  }
  try {
    await addHillshade();
  } catch (err) {
    setStatus(`hillshade not loaded: ${err}`, true);
  }
  setTiles();
  window.dashboard.loaded = true;
  loadSites();
  connect();
  render();
});
map.on('moveend', () => { writeHash(); loadSitesSoon(); drawRunwayLabels(); });
map.on('error', (e) => {
  // A tile outside the data is a 404 by design (MapLibre then overscales its parent).
  if (e && e.error && e.error.status === 404) return;
  console.warn('map:', e && e.error ? e.error.message : e);
});

document.getElementById('list').addEventListener('click', (e) => {
  const li = e.target.closest('li[data-id]');
  if (li) select(li.dataset.id, true);
});
document.getElementById('aircraft').addEventListener('change', (e) => { state.aircraft = e.target.value; setTiles(); writeHash(); });
document.getElementById('wind-case').addEventListener('change', (e) => { state.windCase = e.target.value; setTiles(); writeHash(); });
const lenButton = document.getElementById('units-len');
const speedButton = document.getElementById('units-speed');
const showUnits = () => { lenButton.textContent = state.len; speedButton.textContent = state.speed === 'kt' ? 'kt' : 'm/s'; };
lenButton.addEventListener('click', () => { state.len = state.len === 'm' ? 'ft' : 'm'; showUnits(); writeHash(); render(); });
speedButton.addEventListener('click', () => { state.speed = state.speed === 'kt' ? 'mps' : 'kt'; showUnits(); writeHash(); render(); });
showUnits();
// Ages grow and vehicles turn stale between events; footprints not fetched yet are asked for.
setInterval(() => {
  for (const id of state.vehicles.keys()) footprintSoon(id);
  renderSoon();
}, 1000);
