// rheoview's page: one EventSource on /events, each `update` a JSON object (client/rheoview/
// state.c, rv_compose): conn (the link to rheod), status / stress / hist (the latest replies
// of status, get-stress, get-hist, only when they changed), points (new series points:
// [step, time, strain, gdot, sxy, p, target]) and events (new lines of the event log).
// `reset` says the series starts again (a new connection to rheod, a new sample).
'use strict';
(function () {
  const MAXPTS = 4096; // points kept per series: beyond, every other one is dropped
  const MAXLOG = 300;
  const S = { step: [], time: [], strain: [], gdot: [], sxy: [], p: [], target: [], mu: [] };
  let switches = []; // {epoch, strain, time, to}
  let epoch = 0; // of the series on the plots
  let xmode = 'strain';
  let conn = null, status = null, stress = null, hist = null;
  let streamUp = false, freshStream = true, updates = 0;
  const plots = {};
  const $ = (id) => document.getElementById(id);

  // ---- numbers ----
  function fmt(x, digits) {
    digits = digits || 4;
    if (x === null || x === undefined || typeof x !== 'number' || !isFinite(x)) return '\u2013';
    if (x === 0) return '0';
    const a = Math.abs(x);
    if (a >= 1e-3 && a < 1e5) return x.toPrecision(digits);
    return x.toExponential(digits - 1);
  }
  // Sets a value cell: its text rounded for the eye, data-value the number as received.
  function setVal(id, x, text) {
    const el = $(id);
    el.textContent = text !== undefined ? text : fmt(x);
    el.dataset.value = x === null || x === undefined ? '' : String(x);
  }
  function clock(t) {
    return new Date(t * 1000).toTimeString().slice(0, 8);
  }

  // ---- the series ----
  function clearSeries() {
    for (const k in S) S[k].length = 0;
    switches = [];
  }
  function halve() {
    for (const k in S) S[k] = S[k].filter((_, i) => i % 2 === 0);
  }
  function addPoints(pts) {
    for (const q of pts) {
      S.step.push(q[0]); S.time.push(q[1]); S.strain.push(q[2]); S.gdot.push(q[3]);
      S.sxy.push(q[4]); S.p.push(q[5]); S.target.push(q[6]);
      S.mu.push(q[4] !== null && q[5] ? q[4] / q[5] : null);
    }
    while (S.step.length > MAXPTS) halve();
  }
  function xs() {
    return xmode === 'strain' ? S.strain : S.time;
  }
  function xrange() {
    const x = xs();
    let lo = Infinity, hi = -Infinity;
    for (const v of x) if (v !== null) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (!isFinite(lo)) return [0, 1];
    if (hi - lo <= Math.abs(hi) * 1e-12) { const d = Math.abs(hi) * 1e-3 || 1e-9; return [lo - d, hi + d]; }
    return [lo, hi];
  }

  // ---- plots (uPlot) ----
  const markers = {
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx, b = u.bbox;
        ctx.save();
        ctx.lineWidth = 1.5 * devicePixelRatio;
        ctx.setLineDash([5 * devicePixelRatio, 4 * devicePixelRatio]);
        for (const s of switches) {
          if (s.epoch !== epoch) continue; // of an earlier series (before a reset)
          const x = xmode === 'strain' ? s.strain : s.time;
          if (x === null || x === undefined) continue;
          const px = u.valToPos(x, 'x', true);
          if (!(px >= b.left && px <= b.left + b.width)) continue;
          ctx.strokeStyle = s.to === 'solid' ? '#c0392b' : '#2471a3';
          ctx.beginPath();
          ctx.moveTo(px, b.top);
          ctx.lineTo(px, b.top + b.height);
          ctx.stroke();
        }
        ctx.restore();
      }],
    },
  };
  function plotOpts(el, series, axes, scales) {
    return {
      width: Math.max(300, el.parentElement.clientWidth - 12),
      height: 220,
      legend: { live: false },
      cursor: { drag: { x: false, y: false } },
      scales: Object.assign({ x: { time: false, range: () => xrange() } }, scales || {}),
      series: [{ label: xmode }].concat(series),
      axes: [{ label: xmode, size: 40 }].concat(axes),
      plugins: [markers],
    };
  }
  function build() {
    for (const k in plots) plots[k].destroy();
    const a = (label, scale, side) => ({ label: label, scale: scale, side: side, size: 70,
      values: (u, v) => v.map((x) => fmt(x, 3)) });
    let el = $('plot-sxy');
    plots.sxy = new uPlot(plotOpts(el,
      [{ label: 'sxy', stroke: '#333', width: 1 },
       { label: 'target', stroke: '#e67e22', width: 1.5, dash: [6, 4] }],
      [a('sxy', 'y', 3)]), [xs(), S.sxy, S.target], el);
    el = $('plot-rate');
    plots.rate = new uPlot(plotOpts(el,
      [{ label: 'rate', stroke: '#3a7bd5', width: 1 }], [a('rate', 'y', 3)]),
      [xs(), S.gdot], el);
    el = $('plot-p');
    plots.p = new uPlot(plotOpts(el,
      [{ label: 'p', stroke: '#16a085', width: 1, scale: 'y' },
       { label: 'mu_eff', stroke: '#8e44ad', width: 1, scale: 'mu' }],
      [a('p', 'y', 3), Object.assign(a('mu_eff', 'mu', 1), { grid: { show: false } })]),
      [xs(), S.p, S.mu], el);
  }
  function redraw() {
    plots.sxy.setData([xs(), S.sxy, S.target]);
    plots.rate.setData([xs(), S.gdot]);
    plots.p.setData([xs(), S.p, S.mu]);
  }

  // ---- histogram (a canvas of its own) ----
  function gauss(x, mu, sd) {
    return Math.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * Math.sqrt(2 * Math.PI));
  }
  function drawHist() {
    const cv = $('hist'), dpr = devicePixelRatio || 1;
    const W = cv.clientWidth, H = cv.clientHeight;
    cv.width = W * dpr; cv.height = H * dpr;
    const ctx = cv.getContext('2d');
    ctx.scale(dpr, dpr);
    ctx.clearRect(0, 0, W, H);
    const verdict = $('hist-verdict'), note = $('hist-note');
    if (!hist || !hist.ok || !hist.rows || !hist.rows.length) {
      verdict.textContent = '';
      verdict.dataset.value = '';
      note.textContent = hist && hist.error ? hist.error : 'no distribution yet';
      return;
    }
    const rows = hist.rows; // lo, hi, centre, count, density, err
    const L = 50, R = 28, T = 10, B = 30, pw = W - L - R, ph = H - T - B;
    const x0 = rows[0][0], x1 = rows[rows.length - 1][1];
    let ymax = 0;
    for (const r of rows) ymax = Math.max(ymax, r[4] + (r[5] > 0 ? r[5] : 0));
    const fit = hist.log === 0 && [hist.mu1, hist.sigma1, hist.w1, hist.mu2, hist.sigma2, hist.w2]
      .every((v) => typeof v === 'number' && isFinite(v)) && hist.sigma1 > 0 && hist.sigma2 > 0;
    const X = (x) => L + (x - x0) / (x1 - x0 || 1) * pw;
    const Y = (y) => T + ph - y / (ymax || 1) * ph;
    ctx.fillStyle = '#9bb8de';
    for (const r of rows) ctx.fillRect(X(r[0]), Y(r[4]), Math.max(1, X(r[1]) - X(r[0]) - 1), T + ph - Y(r[4]));
    if (fit) {
      ctx.strokeStyle = '#c0392b'; ctx.lineWidth = 1.5; ctx.beginPath();
      for (let i = 0; i <= 200; i++) {
        const x = x0 + (x1 - x0) * i / 200;
        const y = hist.w1 * gauss(x, hist.mu1, hist.sigma1) + hist.w2 * gauss(x, hist.mu2, hist.sigma2);
        const py = Math.max(T, Y(y));
        if (i) ctx.lineTo(X(x), py); else ctx.moveTo(X(x), py);
      }
      ctx.stroke();
    }
    ctx.strokeStyle = '#888'; ctx.lineWidth = 1; ctx.beginPath();
    ctx.moveTo(L, T); ctx.lineTo(L, T + ph); ctx.lineTo(L + pw, T + ph); ctx.stroke();
    ctx.fillStyle = '#444'; ctx.font = '11px sans-serif'; ctx.textAlign = 'center';
    for (let i = 0; i <= 4; i++) {
      const x = x0 + (x1 - x0) * i / 4;
      ctx.fillText(fmt(x, 3), X(x), T + ph + 14);
    }
    ctx.fillText('sxy', L + pw / 2, T + ph + 27);
    ctx.textAlign = 'right';
    ctx.fillText(fmt(ymax, 3), L - 4, T + 8);
    ctx.fillText('0', L - 4, T + ph);
    const bim = hist.bimodal === 1;
    verdict.textContent = bim ? 'bimodal' : 'not bimodal';
    verdict.className = bim ? 'solid' : '';
    verdict.dataset.value = String(hist.bimodal);
    note.textContent = 'n = ' + hist.n + ', Ashman D = ' + fmt(hist.ashman_d, 3) + ', BC = ' +
      fmt(hist.bc, 3) + (fit ? ', two-Gaussian fit in red' : '') + ' (step ' + hist.step +
      (conn && conn.hist_period ? '; refreshed every ' + fmt(conn.hist_period, 2) + ' s, get-hist takes ' +
        fmt(1000 * conn.hist_cost, 2) + ' ms' : '') + ')';
  }

  // ---- values and status ----
  function showValues() {
    if (stress && stress.ok) {
      for (const k of ['sxy', 'p', 'eta', 'mu_eff']) {
        setVal('v-' + k, stress[k]);
        $('e-' + k).textContent = stress[k + '_err'] !== undefined ? '\u00b1 ' + fmt(stress[k + '_err'], 2) : '';
      }
      setVal('v-sxy_now', stress.sxy_now);
      setVal('v-p_now', stress.p_now);
      $('stats-note').textContent = 'means over ' + stress.samples + ' steps since the last reset' +
        (stress.reliable ? '' : ' (error estimate not yet converged)') + (stress.steady ? ', steady' : '');
    } else {
      for (const k of ['sxy', 'p', 'eta', 'mu_eff', 'sxy_now', 'p_now']) setVal('v-' + k, null);
      $('stats-note').textContent = stress && stress.error ? stress.error : '';
    }
    if (status && status.ok) {
      setVal('v-strain', status.strain);
      setVal('v-gdot', status.gdot);
      setVal('v-step', status.step, String(status.step));
      let prog = status.prog;
      if (prog !== 'idle' && status.until !== 'none')
        prog += status.until === 'forever' ? ' (forever)' : ' (' + status.until + ' ' +
          (status.until === 'steps' ? String(status.amount) : fmt(status.amount, 3)) + ')';
      setVal('v-prog', status.prog, prog);
      let st = status.state + ', N = ' + status.n + ', phi = ' + fmt(status.phi, 3);
      if (status.target !== undefined) st += ', target ' + fmt(status.target) + ', motor ' + status.motor;
      setVal('v-state', status.state, st);
      const done = typeof status.done === 'number' ? status.done : 0;
      setVal('v-done', status.done, status.until === 'forever' || status.prog === 'idle' ? '' : (100 * done).toFixed(1) + ' %');
      $('v-done-bar').style.width = (100 * Math.min(1, Math.max(0, done))) + '%';
    }
  }
  function showStatus() {
    const el = $('status-line');
    if (!streamUp) {
      el.textContent = 'rheoview is not answering: retrying';
      el.className = 'status away';
      el.dataset.state = 'no-rheoview';
      return;
    }
    if (!conn) return;
    if (conn.connected) {
      el.textContent = 'connected to rheod at ' + conn.socket + (status && status.ok ? ' \u00b7 ' + status.state : '') +
        ' \u00b7 since ' + clock(conn.since) + ' \u00b7 ' + conn.viewers + ' viewer' + (conn.viewers === 1 ? '' : 's') +
        (conn.connects > 1 ? ' \u00b7 reconnected' : '') + (conn.dropped ? ' \u00b7 ' + conn.dropped + ' records dropped' : '');
      el.className = 'status ok';
      el.dataset.state = 'connected';
    } else {
      el.textContent = 'rheod at ' + conn.socket + ' is away' + (conn.connects ? ' since ' + clock(conn.since) : '') +
        ': ' + conn.msg + ' \u2014 reconnecting';
      el.className = 'status away';
      el.dataset.state = 'away';
    }
    el.dataset.connects = String(conn.connects);
    $('control').hidden = !conn.control;
    $('points-note').textContent = '(' + S.step.length + ' points on the plots; a record every ' + conn.every +
      ' steps, ' + conn.records + ' read)';
  }

  // ---- the event log ----
  function kv(line) {
    const o = {};
    for (const w of line.split(' ')) { const i = w.indexOf('='); if (i > 0) o[w.slice(0, i)] = w.slice(i + 1); }
    return o;
  }
  function addEvents(evs) {
    const log = $('log');
    for (const e of evs) {
      const words = e.line.split(' ');
      const name = words[0] === 'event' ? words[1] : 'rheoview';
      const li = document.createElement('li');
      li.className = name;
      li.dataset.event = name;
      li.textContent = clock(e.t) + '  ' + e.line;
      li.title = e.line;
      log.insertBefore(li, log.firstChild);
      if (name === 'switch') {
        const k = kv(e.line);
        switches.push({ epoch: e.epoch, strain: parseFloat(k.strain), time: parseFloat(k.time), to: k.to });
      }
    }
    while (log.children.length > MAXLOG) log.removeChild(log.lastChild);
  }

  // ---- the stream ----
  function onUpdate(m) {
    const u = JSON.parse(m.data);
    updates++;
    if (freshStream) { $('log').textContent = ''; freshStream = false; clearSeries(); }
    if (u.reset) { for (const k in S) S[k].length = 0; }
    epoch = u.epoch; // switch markers of an earlier series are not drawn (markers)
    conn = u.conn;
    if (u.status) status = u.status;
    if (u.stress) stress = u.stress;
    if (u.hist) { hist = u.hist; drawHist(); }
    addPoints(u.points);
    addEvents(u.events);
    showValues();
    showStatus();
    redraw();
  }
  function connect() {
    const es = new EventSource('/events');
    es.onopen = () => { streamUp = true; freshStream = true; };
    es.addEventListener('update', onUpdate);
    es.onerror = () => { streamUp = false; showStatus(); };
  }

  // ---- control ----
  async function control(cmd, input) {
    const out = $('control-reply');
    const body = input ? $(input).value.trim() : '';
    const shown = cmd + (body ? ' ' + body : '');
    try {
      const r = await fetch('/api/' + cmd, { method: 'POST', headers: { 'X-Rheoview': '1', 'Content-Type': 'text/plain' }, body: body });
      const text = await r.text();
      let ok = r.ok, reply = text.trim();
      if (r.ok) { const j = JSON.parse(text); ok = j.ok; reply = j.reply; }
      else reply = 'HTTP ' + r.status + ': ' + reply;
      out.textContent = '> ' + shown + '\n< ' + reply;
      out.className = ok ? 'ok' : 'err';
      out.dataset.ok = String(ok);
    } catch (e) {
      out.textContent = '> ' + shown + '\n< ' + e;
      out.className = 'err';
      out.dataset.ok = 'false';
    }
  }

  document.querySelectorAll('#control button').forEach((b) =>
    b.addEventListener('click', () => control(b.dataset.cmd, b.dataset.input)));
  document.querySelectorAll('input[name=xaxis]').forEach((r) =>
    r.addEventListener('change', () => { xmode = r.value; build(); }));
  let resizeTimer = null;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { build(); drawHist(); }, 150);
  });
  // for tests and the curious: what the page holds
  window.rheoview = {
    points: () => S.step.length,
    updates: () => updates,
    switches: () => switches.filter((s) => s.epoch === epoch).length,
    last: () => ({ step: S.step[S.step.length - 1], sxy: S.sxy[S.sxy.length - 1] }),
  };
  build();
  drawHist();
  connect();
  window.addEventListener('load', () => { build(); redraw(); drawHist(); });
})();
