// The page of `sabat serve` (docs/serve.md): a Leaflet map of a result
// file (GSHHG coastlines as the base layer, member tracks, landing points,
// the landing probability grid, the 50/90 % ellipses, recovery and
// forbidden zones), the altitude and vertical-speed bands, the candidate
// table of a window, a form that starts a run with a live progress bar.
// Its state is written as JSON into #sabat-status for the browser test.
'use strict';

const status = { ready: false, file: null, candidate: null, landings: 0, ellipses: 0, tracks: 0,
                 cells: 0, zones: 0, coastlines: 0, run: null, errors: [] };
function publish() {
  const el = document.getElementById('sabat-status');
  el.textContent = JSON.stringify(status);
  el.dataset.ready = String(status.ready);
}
const consoleError = console.error.bind(console);
console.error = (...args) => { status.errors.push(args.map(String).join(' ')); publish(); consoleError(...args); };
window.addEventListener('error', (e) => { status.errors.push('error: ' + e.message); publish(); });
window.addEventListener('unhandledrejection', (e) => { status.errors.push('rejection: ' + e.reason); publish(); });

async function getJSON(url, options) {
  const r = await fetch(url, options);
  const body = await r.json();
  if (!r.ok) throw new Error((body.error && (body.error.message || body.error.description)) || r.statusText);
  return body;
}
function esc(s) { return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c])); }
function fmt(x, d) { return x === null || x === undefined ? '–' : (typeof x === 'number' ? (Number.isInteger(x) ? String(x) : x.toFixed(d === undefined ? 1 : d)) : esc(x)); }

// ------------------------------------------------------------------ map
const map = L.map('map', { preferCanvas: true }).setView([78.9, 11.9], 4);
const coastLayer = L.layerGroup().addTo(map);
const layers = {
  tracks: L.layerGroup().addTo(map),
  landings: L.layerGroup().addTo(map),
  cells: L.layerGroup().addTo(map),
  ellipses: L.layerGroup().addTo(map),
  zones: L.layerGroup().addTo(map),
};
L.control.layers(null, {
  'coastlines (GSHHG)': coastLayer, 'member tracks': layers.tracks, 'landing points': layers.landings,
  'landing probability': layers.cells, '50/90 % ellipses': layers.ellipses, 'recovery / forbidden zones': layers.zones,
}).addTo(map);
L.control.scale().addTo(map);

async function drawCoastlines(bbox, resolution) {
  const q = bbox ? `bbox=${bbox.join(',')}&resolution=${resolution}` : 'resolution=c';
  const g = await getJSON('/api/coastlines?' + q);
  coastLayer.clearLayers();
  L.geoJSON(g, { style: (f) => ({ color: f.properties.level === 1 ? '#555' : '#6a9fc9', weight: 1, interactive: false }) }).addTo(coastLayer);
  status.coastlines = g.features.length;
  publish();
}

let members = new Map();
const markers = new Map();  // member id -> its landing marker
function showMember(id) {
  const m = members.get(id);
  const el = document.getElementById('member');
  if (!m) { el.textContent = `member ${id}`; return; }
  let rows = '';
  for (const [k, v] of Object.entries(m)) if (k !== 'sampled') rows += `<tr><td>${esc(k)}</td><td>${fmt(v, 3)}</td></tr>`;
  for (const [k, v] of Object.entries(m.sampled || {})) rows += `<tr><td>${esc(k)}</td><td>${fmt(v, 4)}</td></tr>`;
  el.innerHTML = `<table>${rows}</table>`;
  status.member_shown = id;
  publish();
}

function drawResult(g) {
  for (const l of Object.values(layers)) l.clearLayers();
  markers.clear();
  let maxP = 0;
  for (const f of g.features) if (f.properties.kind === 'probability_cell') maxP = Math.max(maxP, f.properties.probability);
  const counts = { landings: 0, ellipses: 0, tracks: 0, cells: 0, zones: 0 };
  const bounds = L.latLngBounds([]);
  for (const f of g.features) {
    const p = f.properties;
    const one = { type: 'FeatureCollection', features: [f] };
    if (p.kind === 'landing') {
      const c = f.geometry.coordinates;
      const mk = L.circleMarker([c[1], c[0]], { radius: 4, color: '#d55e00', weight: 1, fillOpacity: 0.8, className: 'landing-marker' });
      mk.bindTooltip(p.description || p.name);
      mk.on('click', () => showMember(p.member));
      mk.addTo(layers.landings);
      markers.set(p.member, mk);
      bounds.extend(mk.getLatLng());
      counts.landings++;
    } else if (p.kind === 'track') {
      const l = L.geoJSON(one, { style: { color: '#0072b2', weight: 1, opacity: 0.6 } });
      l.on('click', () => showMember(p.member));
      l.addTo(layers.tracks);
      bounds.extend(l.getBounds());
      counts.tracks++;
    } else if (p.kind === 'ellipse' && p.probability !== undefined) {
      L.geoJSON(one, { style: { color: p.probability < 0.7 ? '#cc79a7' : '#7a3b66', weight: 2, fill: false, dashArray: p.probability < 0.7 ? null : '5 4' } })
        .bindTooltip(p.name).addTo(layers.ellipses);
      counts.ellipses++;
    } else if (p.kind === 'probability_cell') {
      L.geoJSON(one, { style: { stroke: false, fillColor: '#e69f00', fillOpacity: 0.15 + 0.6 * p.probability / (maxP || 1) } })
        .bindTooltip(p.description).addTo(layers.cells);
      counts.cells++;
    } else if (p.kind === 'recovery_area' || p.kind === 'forbidden_zone') {
      L.geoJSON(one, { style: { color: p.kind === 'forbidden_zone' ? '#c00' : '#009e73', weight: 1, fillOpacity: 0.08 } })
        .bindTooltip(p.description).addTo(layers.zones);
      counts.zones++;
    } else if (p.kind === 'launch' || p.kind === 'mean_landing') {
      const c = f.geometry.coordinates;
      const mk = L.circleMarker([c[1], c[0]], { radius: 6, color: '#000', weight: 2, fillColor: p.kind === 'launch' ? '#fff' : '#f0e442', fillOpacity: 1 });
      mk.bindTooltip(p.kind === 'launch' ? 'launch' : 'mean landing point').addTo(layers.landings);
      bounds.extend(mk.getLatLng());
    }
  }
  Object.assign(status, counts);
  if (bounds.isValid()) map.fitBounds(bounds.pad(0.15));
  return bounds;
}

// ---------------------------------------------------------------- chart
function chart(svg, t_s, mean, pcs, percentiles, scale, unit) {
  const W = 340, H = 150, L0 = 34, R0 = 6, T0 = 8, B0 = 20;
  const xs = t_s.map((t) => t / 3600);
  const all = [];
  for (const a of [mean, ...pcs]) for (const v of a) if (v !== null) all.push(v * scale);
  if (!all.length) { svg.innerHTML = ''; return; }
  let lo = Math.min(...all), hi = Math.max(...all);
  if (hi === lo) hi = lo + 1;
  const x = (v) => L0 + (W - L0 - R0) * (v - xs[0]) / ((xs[xs.length - 1] - xs[0]) || 1);
  const y = (v) => T0 + (H - T0 - B0) * (1 - (v * scale - lo) / (hi - lo));
  const path = (a) => a.map((v, i) => (v === null ? null : `${x(xs[i]).toFixed(1)},${y(v).toFixed(1)}`)).filter(Boolean).join(' ');
  const band = (a, b) => {
    const up = [], dn = [];
    a.forEach((v, i) => { if (v !== null && b[i] !== null) { up.push(`${x(xs[i]).toFixed(1)},${y(b[i]).toFixed(1)}`); dn.unshift(`${x(xs[i]).toFixed(1)},${y(v).toFixed(1)}`); } });
    return up.concat(dn).join(' ');
  };
  let s = '';
  const n = pcs.length;
  if (n >= 2) s += `<polygon points="${band(pcs[0], pcs[n - 1])}" fill="#0072b2" fill-opacity="0.18"/>`;
  if (n >= 4) s += `<polygon points="${band(pcs[1], pcs[n - 2])}" fill="#0072b2" fill-opacity="0.3"/>`;
  s += `<polyline points="${path(mean)}" fill="none" stroke="#0072b2" stroke-width="1.5"/>`;
  for (let k = 0; k <= 4; k++) {
    const v = lo + (hi - lo) * k / 4, yy = T0 + (H - T0 - B0) * (1 - k / 4);
    s += `<line x1="${L0}" x2="${W - R0}" y1="${yy}" y2="${yy}" stroke="#eee"/><text x="2" y="${yy + 3}">${v.toFixed(Math.abs(hi - lo) < 10 ? 1 : 0)}</text>`;
  }
  const tEnd = xs[xs.length - 1];
  for (let k = 0; k <= 4; k++) {
    const v = xs[0] + (tEnd - xs[0]) * k / 4;
    s += `<text x="${x(v) - 6}" y="${H - 6}">${v.toFixed(1)}</text>`;
  }
  const pl = n >= 2 ? `${percentiles[0]}–${percentiles[n - 1]} %` : '';
  s += `<text x="${L0 + 4}" y="${T0 + 8}">${unit} (mean, ${pl}${n >= 4 ? `, ${percentiles[1]}–${percentiles[n - 2]} %` : ''}) vs h</text>`;
  svg.innerHTML = s;
}

function drawBands(b) {
  chart(document.getElementById('chart-alt'), b.t_s, b.altitude_mean, b.altitude_percentiles, b.percentiles, 1e-3, 'altitude km');
  chart(document.getElementById('chart-vz'), b.t_s, b.v_up_mean, b.v_up_percentiles, b.percentiles, 1, 'vertical speed m/s');
}

// -------------------------------------------------------------- results
function showSummary(s) {
  const rows = [['file', s.file], ['type', s.file_type], ['name', s.name]];
  if (s.file_type === 'sabat-ensemble') {
    rows.push(['members (kept / failed)', `${s.n_members} (${s.n_kept} / ${s.n_failed})`]);
    const d = s.distributions || {};
    if (d.float_altitude_m) rows.push(['float altitude', `${fmt(d.float_altitude_m.mean / 1000, 2)} ± ${fmt(d.float_altitude_m.std / 1000, 2)} km`]);
    if (s.landing && s.landing.n) rows.push(['landings, CEP50 / CEP90', `${s.landing.n}, ${fmt(s.landing.cep50_km)} / ${fmt(s.landing.cep90_km)} km`]);
  } else {
    rows.push(['candidates', s.n_candidates], ['members per candidate', s.members_per_candidate]);
  }
  document.getElementById('summary').innerHTML = '<table>' + rows.map(([k, v]) => `<tr><td>${esc(k)}</td><td>${fmt(v)}</td></tr>`).join('') + '</table>';
}

function showCandidates(s, selected) {
  const sec = document.getElementById('candidates-section');
  if (s.file_type !== 'sabat-window') { sec.hidden = true; return; }
  sec.hidden = false;
  const tb = document.querySelector('#candidates tbody');
  tb.innerHTML = '';
  for (const c of s.candidates) {
    const tr = document.createElement('tr');
    tr.className = (c.go ? 'go' : 'nogo') + (c.candidate === selected ? ' selected' : '');
    const p = c.p[c.deciding_risk];
    tr.innerHTML = `<td>${esc(c.launch_time.replace(':00:00Z', 'Z'))}</td><td>${c.go ? 'go' : 'no-go'}</td><td>${esc(c.deciding_risk)}</td><td>${fmt(p, 3)}</td>`;
    tr.addEventListener('click', () => openFile(status.file, c.candidate));
    tb.appendChild(tr);
  }
}

async function openFile(path, candidate) {
  status.ready = false;
  status.file = path;
  publish();
  const q = `path=${encodeURIComponent(path)}` + (candidate !== undefined && candidate !== null ? `&candidate=${candidate}` : '');
  const [s, g, b, m] = await Promise.all([
    getJSON('/api/files/summary?' + q), getJSON('/api/files/geojson?' + q),
    getJSON('/api/files/bands?' + q), getJSON('/api/files/members?' + q)]);
  members = new Map(m.members.map((r) => [r.id, r]));
  status.candidate = m.candidate;
  showSummary(s);
  showCandidates(s, m.candidate);
  const bounds = drawResult(g);
  drawBands(b);
  if (bounds.isValid()) {
    const pad = bounds.pad(0.6);
    const bb = [Math.max(-90, pad.getSouth()), Math.min(90, pad.getNorth()), Math.max(-180, pad.getWest()), Math.min(180, pad.getEast())];
    await drawCoastlines(bb, (bb[1] - bb[0]) * (bb[3] - bb[2]) < 2000 ? 'i' : 'l');
  }
  document.getElementById('file-select').value = path;
  status.ready = true;
  publish();
}

async function listFiles() {
  const sel = document.getElementById('file-select');
  const f = await getJSON('/api/files');
  sel.innerHTML = '<option value="">(choose a result file)</option>';
  for (const r of f.files) {
    if (!r.file_type) continue;
    const o = document.createElement('option');
    o.value = r.path;
    o.textContent = `${r.path} (${r.file_type.replace('sabat-', '')})`;
    sel.appendChild(o);
  }
}

// ------------------------------------------------------------ run form
let currentRun = null;
function showRun(j) {
  status.run = { id: j.id, state: j.state, done: j.done, total: j.total, fraction: j.fraction };
  document.getElementById('progress-bar').style.width = `${(100 * j.fraction).toFixed(1)}%`;
  let t = `${j.state}: ${j.done}/${j.total} (${(100 * j.fraction).toFixed(0)} %)`;
  if (j.rate_per_s) t += `, ${j.rate_per_s.toFixed(1)} ${j.rate_unit}`;
  if (j.eta_s) t += `, ETA ${j.eta_s.toFixed(0)} s`;
  if (j.message) t += ` — ${j.message}`;
  document.getElementById('progress-text').textContent = t;
  publish();
}

async function startRun(ev) {
  if (ev) ev.preventDefault();
  const sel = document.getElementById('example-select');
  const opt = sel.options[sel.selectedIndex];
  if (!opt) return;
  const body = { kind: opt.dataset.kind, example: opt.value, config: { members: Number(document.getElementById('members').value) } };
  status.ready = false;
  let j;
  try {
    j = await getJSON('/api/runs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  } catch (e) {
    document.getElementById('progress-text').textContent = 'refused: ' + e.message;
    status.run = { state: 'refused', message: e.message };
    publish();
    return;
  }
  currentRun = j.id;
  document.getElementById('run-cancel').disabled = false;
  showRun(j);
  // Long polling: each request returns when the run changes (or after 2 s).
  while (!['done', 'failed', 'cancelled'].includes(j.state)) {
    j = await getJSON(`/api/runs/${j.id}?wait=2`);
    showRun(j);
  }
  document.getElementById('run-cancel').disabled = true;
  currentRun = null;
  if (j.state === 'done') {
    await listFiles();
    await openFile(j.result.file);
  } else {
    status.ready = true;
    publish();
  }
}

async function cancelRun() {
  if (currentRun) await getJSON(`/api/runs/${currentRun}`, { method: 'DELETE' });
}

async function listExamples() {
  const e = await getJSON('/api/examples');
  const sel = document.getElementById('example-select');
  for (const x of e.examples) {
    const o = document.createElement('option');
    o.value = x.example;
    o.dataset.kind = x.kind;
    o.textContent = `${x.example.replace('ensembles/', '')} (${x.kind})`;
    sel.appendChild(o);
  }
}

async function main() {
  document.getElementById('run-form').addEventListener('submit', startRun);
  document.getElementById('run-cancel').addEventListener('click', cancelRun);
  document.getElementById('file-select').addEventListener('change', (e) => { if (e.target.value) openFile(e.target.value); });
  await Promise.all([listFiles(), listExamples()]);
  const q = new URLSearchParams(location.search);
  if (q.get('file')) {
    await openFile(q.get('file'), q.get('candidate'));
    // ?click=ID: a click on that member's landing marker (the browser test).
    if (q.get('click') && markers.has(Number(q.get('click')))) markers.get(Number(q.get('click'))).fire('click');
  } else if (q.get('autorun')) {
    document.getElementById('example-select').value = q.get('autorun');
    if (q.get('members')) document.getElementById('members').value = q.get('members');
    await startRun();
  } else {
    await drawCoastlines(null, 'c');
    status.ready = true;
    publish();
  }
}
main().catch((e) => console.error('sabat page: ' + e.message));
