// armctl scope's page. Data comes by polling /api/frames?since=SEQ every 100 ms (see
// scope_server.cpp for why polling, not server-sent events) and /api/status about once a
// second; control requests carry the token from the URL in X-Armctl-Token.
'use strict';

const KEEP_S = 60;         // what the page holds, as the scope does [s]
const FRAME_POLL_MS = 100;
const STATUS_POLL_MS = 1000;

const scope = {
  token: new URLSearchParams(location.search).get('token') || '',
  session: null, lastSeq: 0, columns: [],
  t: [], data: {},        // data[column][i] belongs to t[i] (the loop's time [s])
  frozen: null,           // {t, data} while frozen: what the plots keep showing
  windowS: 10, trailS: 3,
  status: null, uMax: null, connected: false, control: false,
  polls: 0, framesReceived: 0, draws: 0, lastReply: null, events: [],
};
window.armctlScope = scope;  // for a person's console and the end-to-end test

const $ = (id) => document.getElementById(id);

function controlHeaders() {
  return {'Content-Type': 'application/json', 'X-Armctl-Token': scope.token};
}

// ---- data -----------------------------------------------------------------------------------

function resetBuffers(columns) {
  scope.columns = columns;
  scope.t = [];
  scope.data = {};
  for (const c of columns) scope.data[c] = [];
}

function appendFrames(reply) {
  if (reply.session !== scope.session) {  // a new stream: a restarted daemon's time restarts
    scope.session = reply.session;
    resetBuffers(reply.columns);
  }
  for (const row of reply.frames) {
    scope.t.push(row[0]);
    scope.columns.forEach((c, i) => scope.data[c].push(row[i + 1]));
  }
  scope.framesReceived += reply.frames.length;
  scope.lastSeq = reply.last_seq;
  const newest = scope.t.length ? scope.t[scope.t.length - 1] : 0;
  let drop = 0;
  while (drop < scope.t.length && newest - scope.t[drop] > KEEP_S) drop++;
  if (drop > 0) {
    scope.t.splice(0, drop);
    for (const c of scope.columns) scope.data[c].splice(0, drop);
  }
  for (const e of reply.events) addEvent(e.event);
  if (reply.events.length) pollStatus();
  $('frames-info').textContent = `${scope.t.length} frames held, ${reply.dropped} dropped`;
}

function addEvent(ev) {
  if (!ev) return;
  const t = typeof ev.time_s === 'number' ? ev.time_s.toFixed(3) + ' s ' : '';
  const text = ev.type === 'state'
    // from is null in a subscription's first event: the state it found.
    ? (ev.from === null ? `${t}state ${ev.to}` : `${t}${ev.from} → ${ev.to}`) +
      (ev.fault && ev.fault !== 'none' ? ` (fault: ${ev.fault})` : '')
    : ev.type === 'reload' ? `${t}reload: config version ${ev.config_version}` : JSON.stringify(ev);
  scope.events.push(text);
  const li = document.createElement('li');
  li.textContent = text;
  $('events').prepend(li);
  while ($('events').children.length > 100) $('events').lastChild.remove();
}

async function pollFrames() {
  try {
    const r = await fetch(`api/frames?since=${scope.lastSeq}`, {cache: 'no-store'});
    if (r.ok) appendFrames(await r.json());
    scope.polls++;
    draw();
  } catch (e) {
    setConnection(false, 'the scope does not answer: ' + e);
  }
  setTimeout(pollFrames, FRAME_POLL_MS);
}

// The frames of the window ending at the newest one (or at the frozen instant).
function windowView() {
  const src = scope.frozen || scope;
  const t = src.t;
  const end = t.length;
  const from = end ? t[end - 1] - scope.windowS : 0;
  let lo = 0, hi = end;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (t[mid] < from) lo = mid + 1; else hi = mid;
  }
  return {t, data: src.data, begin: lo, end};
}

// ---- plots ----------------------------------------------------------------------------------

let errorsChart = null, voltagesChart = null;

function makeCharts() {
  const common = {xlabel: 't [s]', legend: 'always', labelsSeparateLines: false,
    connectSeparatedPoints: false, animatedZooms: false, drawPoints: false};
  errorsChart = new Dygraph($('errors'), [[0, null, null]], {...common,
    labels: ['t', 'e_c [mm]', '|y_d - y| [mm]'], colors: ['#d81b60', '#1e88e5'], ylabel: 'mm'});
  voltagesChart = new Dygraph($('voltages'), [[0, null, null]], {...common,
    labels: ['t', 'u1 [V]', 'u2 [V]'], colors: ['#e65100', '#2e7d32'], ylabel: 'V',
    underlayCallback: drawVoltageLimits});
}

function drawVoltageLimits(ctx, area, g) {
  if (!scope.uMax) return;
  const colors = ['#e65100', '#2e7d32'];
  ctx.save();
  ctx.setLineDash([6, 4]);
  scope.uMax.forEach((limit, j) => {
    ctx.strokeStyle = colors[j];
    for (const v of [limit, -limit]) {
      const y = g.toDomYCoord(v);
      ctx.beginPath();
      ctx.moveTo(area.x, y);
      ctx.lineTo(area.x + area.w, y);
      ctx.stroke();
    }
  });
  ctx.restore();
}

function rows(view, columns, scale) {
  const out = [];
  for (let i = view.begin; i < view.end; i++) {
    const row = [view.t[i]];
    for (const c of columns) {
      const v = view.data[c] ? view.data[c][i] : null;
      row.push(v === null || v === undefined ? null : v * scale);
    }
    out.push(row);
  }
  return out.length ? out : [[0, null, null]];
}

function draw() {
  if (!errorsChart) return;
  const view = windowView();
  errorsChart.updateOptions({file: rows(view, ['ec', 'etrack'], 1000)});
  const lim = scope.uMax ? Math.max(...scope.uMax) * 1.1 : null;
  voltagesChart.updateOptions({file: rows(view, ['u1', 'u2'], 1),
    valueRange: lim ? [-lim, lim] : [null, null]});
  drawPath(view);
  scope.draws++;
}

// The XY plot: equal axes over what the window holds; the tip's trail fades with age.
function drawPath(view) {
  const canvas = $('xy'), ctx = canvas.getContext('2d');
  const {t, data, begin, end} = view;
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (end - begin < 2 || !data.y1) return;
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (let i = begin; i < end; i++) {
    for (const [x, y] of [[data.y1[i], data.y2[i]], [data.yd1[i], data.yd2[i]]]) {
      if (x === null || y === null) continue;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    }
  }
  if (!isFinite(x0)) return;
  const pad = 30, span = Math.max(x1 - x0, y1 - y0, 1e-3);
  const s = Math.min(canvas.width - 2 * pad, canvas.height - 2 * pad) / span;
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const px = (x) => canvas.width / 2 + (x - cx) * s;
  const py = (y) => canvas.height / 2 - (y - cy) * s;
  drawPathAxes(ctx, canvas, px, py, x0, x1, y0, y1);
  ctx.strokeStyle = 'rgba(30, 136, 229, 0.8)';
  ctx.lineWidth = 1;
  ctx.beginPath();
  for (let i = begin; i < end; i++) {
    if (data.yd1[i] === null) continue;
    i === begin ? ctx.moveTo(px(data.yd1[i]), py(data.yd2[i]))
                : ctx.lineTo(px(data.yd1[i]), py(data.yd2[i]));
  }
  ctx.stroke();
  const now = t[end - 1];
  ctx.lineWidth = 2;
  for (let i = Math.max(begin + 1, 1); i < end; i++) {
    const age = now - t[i];
    if (age > scope.trailS || data.y1[i] === null || data.y1[i - 1] === null) continue;
    ctx.strokeStyle = `rgba(216, 27, 96, ${(1 - age / scope.trailS).toFixed(3)})`;
    ctx.beginPath();
    ctx.moveTo(px(data.y1[i - 1]), py(data.y2[i - 1]));
    ctx.lineTo(px(data.y1[i]), py(data.y2[i]));
    ctx.stroke();
  }
  ctx.fillStyle = '#d81b60';
  ctx.beginPath();
  ctx.arc(px(data.y1[end - 1]), py(data.y2[end - 1]), 4, 0, 2 * Math.PI);
  ctx.fill();
}

function drawPathAxes(ctx, canvas, px, py, x0, x1, y0, y1) {
  ctx.strokeStyle = '#ccc';
  ctx.fillStyle = '#666';
  ctx.font = '11px sans-serif';
  ctx.lineWidth = 1;
  ctx.strokeRect(px(x0), py(y1), px(x1) - px(x0), py(y0) - py(y1));
  ctx.fillText(`x ${x0.toFixed(3)} … ${x1.toFixed(3)} m`, 6, canvas.height - 6);
  ctx.fillText(`y ${y0.toFixed(3)} … ${y1.toFixed(3)} m`, 6, 14);
}

// The wake-up latency histogram (status wake_latency_histogram: counts between edges, log
// count axis: the tail is what matters and holds few samples), its percentiles under it.
function drawLatency(timing, hist) {
  const canvas = $('latency'), ctx = canvas.getContext('2d');
  ctx.fillStyle = '#fff';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.font = '11px sans-serif';
  if (hist && Array.isArray(hist.counts) && Array.isArray(hist.edges_us)) {
    const counts = hist.counts.map(Number), n = counts.length;
    const top = Math.max(1, ...counts);
    const w = canvas.width / n, base = canvas.height - 34;
    counts.forEach((c, i) => {
      const h = c > 0 ? (base - 16) * Math.log1p(c) / Math.log1p(top) : 0;
      const lo = i === 0 ? 0 : hist.edges_us[i - 1];
      ctx.fillStyle = lo >= 100 ? '#c62828' : '#546e7a';
      ctx.fillRect(i * w + 2, base - h, w - 4, h);
      ctx.fillStyle = '#222';
      if (c > 0) ctx.fillText(String(c), i * w + 2, base - h - 3);
      ctx.fillText(i < n - 1 ? `<${hist.edges_us[i]}` : `≥${lo}`, i * w + 2, base + 12);
    });
    scope.latencyBins = counts;
  }
  if (timing) {
    ctx.fillStyle = '#222';
    ctx.fillText(`µs: p50 ${Number(timing.p50).toFixed(0)}  p99 ${Number(timing.p99).toFixed(0)}  ` +
                 `p99.9 ${Number(timing.p999).toFixed(0)}  max ${Number(timing.max).toFixed(0)}`,
                 4, canvas.height - 6);
  }
}

// ---- status ---------------------------------------------------------------------------------

function setConnection(connected, why) {
  scope.connected = connected;
  $('conn').textContent = connected ? 'connected' : 'disconnected';
  $('conn').className = 'badge ' + (connected ? 'good' : 'bad');
  $('conn-error').textContent = connected ? '' : why || '';
}

async function pollStatus() {
  try {
    const r = await fetch('api/status', {cache: 'no-store', headers: controlHeaders()});
    const s = await r.json();
    scope.control = s.control;
    scope.uMax = Array.isArray(s.u_max_V) ? s.u_max_V : null;
    setConnection(s.connected, s.error && `daemon at ${s.socket}: ${s.error}`);
    if (s.status) showStatus(s.status);
    showControl();
  } catch (e) {
    setConnection(false, 'the scope does not answer: ' + e);
  }
}

function statusPoller() {
  pollStatus().finally(() => setTimeout(statusPoller, STATUS_POLL_MS));
}

function showStatus(s) {
  scope.status = s;
  $('state').textContent = s.state;
  $('fault').textContent = s.fault;
  $('warning').textContent = s.warning ? `warning: ${s.warning}` : '';
  $('hash').textContent = s.config_hash;
  $('version').textContent = s.config_version;
  $('config-file').textContent = s.config_file;
  $('controller').textContent = s.controller;
  $('overruns').textContent = s.overruns;
  $('missed').textContent = s.missed_periods;
  $('umax').textContent = scope.uMax ? scope.uMax.map((v) => `${v} V`).join(', ') : 'unknown';
  const reason = [];
  if (s.fault && s.fault !== 'none') reason.push(`fault: ${s.fault}`);
  if (s.start_refusal) reason.push(`last start refused: ${s.start_refusal}`);
  $('reason').textContent = reason.join(' · ');
  drawLatency(s.wake_latency_us, s.wake_latency_histogram);
  showGains(s.controller, s.gains || {});
}

function showControl() {
  const allowed = scope.control && scope.connected;
  for (const b of document.querySelectorAll('[data-cmd], #gains-apply')) b.disabled = !allowed;
  $('readonly').textContent = scope.control ? ''
    : 'read-only: open the URL armctl scope printed (with ?token=) to control the arm';
}

// ---- gains editor ---------------------------------------------------------------------------

let gainsLayout = '';

function showGains(controller, gains) {
  const layout = controller + ':' + Object.keys(gains).join(',');
  const body = $('gains').tBodies[0];
  if (layout !== gainsLayout) {
    gainsLayout = layout;
    body.textContent = '';
    for (const key of Object.keys(gains)) {
      const tr = body.insertRow();
      tr.insertCell().textContent = key;
      for (const j of [0, 1]) {
        const input = document.createElement('input');
        input.type = 'number';
        input.step = 'any';
        input.id = `gain-${key}-${j}`;
        input.addEventListener('input', () => input.classList.add('dirty'));
        tr.insertCell().append(input);
      }
      tr.insertCell().id = `gain-${key}-now`;
    }
  }
  for (const [key, v] of Object.entries(gains)) {
    $(`gain-${key}-now`).textContent = `[${v[0]}, ${v[1]}]`;
    for (const j of [0, 1]) {
      const input = $(`gain-${key}-${j}`);
      if (!input.classList.contains('dirty')) input.value = v[j];
    }
  }
}

function showReply(reply) {
  scope.lastReply = reply;
  const lines = [];
  if (reply.ok) {
    lines.push(reply.message || `${reply.command || 'ok'}: ok`);
    if (reply.file) lines.push(`from ${reply.file}`);
  } else {
    lines.push(reply.error || JSON.stringify(reply));
    if (Array.isArray(reply.errors)) lines.push(...reply.errors.filter((e) => e !== reply.error));
  }
  $('reply').textContent = lines.join('\n');
  $('reply').className = reply.ok ? '' : 'refused';
}

// Replies come back in any order (each request is its own connection, and an apply waits for
// the daemon's reload): the page shows the reply to the latest request only, so that a late
// reply to an earlier one (a start) never overwrites what the latest (an apply) said.
let postsSent = 0;

async function post(path, body) {
  const mine = ++postsSent;
  const show = (reply) => { if (mine === postsSent) showReply(reply); };
  try {
    const r = await fetch(path, {method: 'POST', headers: controlHeaders(),
      body: JSON.stringify(body)});
    const reply = await r.json();
    show(reply);
    return reply;
  } catch (e) {
    show({ok: false, error: 'the scope does not answer: ' + e});
    return null;
  } finally {
    pollStatus();
  }
}

async function applyGains() {
  const gains = {};
  for (const key of Object.keys(scope.status ? scope.status.gains : {})) {
    gains[key] = [0, 1].map((j) => Number($(`gain-${key}-${j}`).value));
  }
  const reply = await post('api/gains', {gains});
  if (reply && reply.ok) revertGains();  // the fields follow the gains in force again
}

function revertGains() {
  for (const input of $('gains').querySelectorAll('input')) input.classList.remove('dirty');
  if (scope.status) showGains(scope.status.controller, scope.status.gains || {});
}

// ---- set-up ---------------------------------------------------------------------------------

function setUp() {
  for (const b of document.querySelectorAll('[data-cmd]')) {
    b.addEventListener('click', () => post('api/command', {cmd: b.dataset.cmd}));
  }
  $('gains-apply').addEventListener('click', applyGains);
  $('gains-revert').addEventListener('click', revertGains);
  $('window').addEventListener('change', (e) => { scope.windowS = Number(e.target.value); draw(); });
  $('trail').addEventListener('change', (e) => { scope.trailS = Number(e.target.value); draw(); });
  $('freeze').addEventListener('click', () => {
    // Frozen: the plots keep this instant's copy; frames still arrive and are kept.
    scope.frozen = scope.frozen ? null : {t: scope.t.slice(), data: Object.fromEntries(
      Object.entries(scope.data).map(([c, v]) => [c, v.slice()]))};
    $('freeze').textContent = scope.frozen ? 'run' : 'freeze';
    draw();
  });
  makeCharts();
  showControl();
  statusPoller();
  pollFrames();
}

document.addEventListener('DOMContentLoaded', setUp);
