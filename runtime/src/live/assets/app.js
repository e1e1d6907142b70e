// The operators' page: follows /events (a snapshot, then an update per
// tick) and draws each bridge. Read-only. No library: a trackside box is
// offline.
"use strict";

const WINDOW_S = 60;
const ACTIONS = ["Continue", "Caution", "ServiceBrake", "EmergencyBrake"];
const bridges = [];
const token = new URLSearchParams(location.search).get("token");

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  for (const c of children) e.append(c);
  return e;
}

function fmt(v, digits) {
  if (v === null || v === undefined || Number.isNaN(v)) return "–";
  return Math.abs(v) >= 1000 ? v.toFixed(0) : v.toPrecision(digits || 3);
}

// One bridge's card: headings, traces, tables, history.
function card(info) {
  const b = { info, points: [], changes: [], state: null, charts: [] };
  b.root = el("section", { class: "bridge", "data-bridge": info.name });
  b.level = el("span", { class: "badge level off" }, "no advisory yet");
  b.health = el("span", { class: "badge health off" }, "–");
  b.time = el("span", { class: "muted" });
  b.root.append(el("h2", {}, info.name, b.level, b.health, b.time));
  b.reactive = el("span");
  b.predicted = el("span");
  b.root.append(el("div", { class: "row" }, b.reactive, b.predicted));
  b.reasons = el("div", { class: "reasons" });
  b.root.append(b.reasons);
  b.train = el("canvas", { class: "train" });
  b.trainText = el("span", { class: "muted" });
  b.root.append(el("div", { class: "row" }, el("strong", {}, "Train on the bridge"), b.trainText), b.train);
  const charts = el("div", { class: "charts" });
  info.traced.forEach((k, i) => {
    const c = el("canvas", { class: "trace", "data-indicator": info.indicators[k], "data-points": "0" });
    charts.append(c);
    b.charts.push({ canvas: c, title: `${info.indicators[k]} [${info.units[k]}]`, limit: info.limits[k], series: [p => p.v[i]] });
  });
  const g = el("canvas", { class: "trace", "data-indicator": "ground", "data-points": "0" });
  charts.append(g);
  b.charts.push({ canvas: g, title: "ground a_x, a_y, a_z [m/s²]", limit: null, series: [p => p.g[0], p => p.g[1], p => p.g[2]] });
  b.root.append(charts);
  b.stations = el("tbody");
  b.forecast = el("tbody");
  b.indicators = el("tbody");
  b.recommended = el("div", { class: "muted" });
  b.history = el("div", { class: "history" });
  b.root.append(el("div", { class: "cols" },
    el("div", {}, el("strong", {}, "Stations"),
      el("table", { class: "stations" }, el("thead", {}, el("tr", {}, el("th", {}, "station"), el("th", {}, "status"), el("th", {}, "in use"))), b.stations)),
    el("div", {}, el("strong", {}, "Forecast in force"), b.recommended,
      el("table", {}, el("thead", {}, el("tr", {}, el("th", {}, "action"), el("th", {}, "P(exceedance)"))), b.forecast)),
    el("div", {}, el("strong", {}, "Advisory history"), b.history)));
  b.root.append(el("div", {}, el("strong", {}, "Indicators (value, peak, limit)"),
    el("table", {}, el("thead", {}, el("tr", {}, el("th", {}, "indicator"), el("th", {}, "now"), el("th", {}, "peak"), el("th", {}, "limit"), el("th", {}, "peak/limit"))), b.indicators)));
  return b;
}

function showState(b) {
  const s = b.state;
  if (!s) return;
  b.level.textContent = s.level;
  b.level.className = `badge level ${s.level}`;
  b.health.textContent = s.health;
  b.health.className = `badge health ${s.health}`;
  b.time.textContent = `t = ${s.t.toFixed(2)} s · decided on the ${s.decided_on} forms`;
  b.reactive.textContent = `reactive: ${s.reactive}`;
  b.predicted.textContent = s.predicted ? `predicted: ${s.predicted} (${s.prediction_source}, ${s.members} members)` : `prediction: ${s.prediction}`;
  b.reasons.textContent = s.reasons ? `reasons: ${s.reasons}` : "";
  b.stations.replaceChildren(...s.stations.map(st =>
    el("tr", { class: st.healthy ? "ok" : "fault", "data-station": String(st.id) },
      el("td", {}, String(st.id)), el("td", {}, st.status), el("td", {}, st.active ? "yes" : ""))));
  b.recommended.textContent = s.predicted ? `recommended: ${s.predicted}` : "no outlook in force";
  b.forecast.replaceChildren(...(s.p_danger || []).map((p, k) =>
    el("tr", {}, el("td", {}, ACTIONS[k]), el("td", {}, fmt(p, 2)))));
  const info = b.info;
  b.indicators.replaceChildren(...info.indicators.map((name, k) => {
    const ratio = s.peak[k] / info.limits[k];
    return el("tr", { class: ratio >= 1 ? "over" : "" },
      el("td", {}, `${name} [${info.units[k]}]`), el("td", {}, fmt(s.current[k])),
      el("td", {}, fmt(s.peak[k])), el("td", {}, fmt(info.limits[k])), el("td", {}, fmt(ratio, 2)));
  }));
  const [head, kmh] = s.train;
  b.trainText.textContent = `head at ${fmt(head, 4)} m of ${fmt(info.track_length_m, 4)} m, ${fmt(kmh, 3)} km/h`;
}

function showHistory(b) {
  b.history.replaceChildren(...b.changes.slice(-50).reverse().map(c =>
    el("div", {}, `${c.t.toFixed(2)} s  ${c.level} (${c.health})${c.reasons ? ": " + c.reasons : ""}`)));
}

// A trace: the last minute against its limit, with its axes labelled.
function drawChart(b, ch) {
  const c = ch.canvas;
  const w = c.clientWidth, h = c.clientHeight;
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  const x = c.getContext("2d");
  x.clearRect(0, 0, w, h);
  const pts = b.points;
  c.dataset.points = String(pts.length);
  // The last minute, or from the first bin while there is less.
  const t1 = pts.length ? pts[pts.length - 1].t : 0;
  const t0 = pts.length ? Math.max(pts[0].t, t1 - WINDOW_S) : -WINDOW_S;
  const span = Math.max(t1 - t0, 1);
  let lo = 0, hi = ch.limit ? ch.limit * 1.1 : 0.1;
  for (const p of pts) for (const f of ch.series) { const v = f(p); if (v !== null) { hi = Math.max(hi, v); lo = Math.min(lo, v); } }
  const L = 44, R = 6, T = 16, B = 16;
  const X = t => L + (t - t0) / span * (w - L - R);
  const Y = v => h - B - (v - lo) / (hi - lo || 1) * (h - T - B);
  x.font = "11px system-ui"; x.fillStyle = "#1b1f24";
  x.fillText(ch.title, L, 11);
  x.fillStyle = "#5b6470";
  x.fillText(fmt(hi, 2), 2, T + 4); x.fillText(fmt(lo, 2), 2, h - B);
  x.fillText(`${t0.toFixed(0)} s`, L, h - 3); x.fillText(`${t1.toFixed(0)} s`, w - R - 30, h - 3);
  x.strokeStyle = "#d6dae0"; x.strokeRect(L, T, w - L - R, h - T - B);
  if (ch.limit) {
    x.strokeStyle = "#c62828"; x.setLineDash([4, 3]);
    x.beginPath(); x.moveTo(L, Y(ch.limit)); x.lineTo(w - R, Y(ch.limit)); x.stroke();
    x.setLineDash([]); x.fillStyle = "#c62828"; x.fillText(`limit ${fmt(ch.limit, 3)}`, w - R - 70, Y(ch.limit) - 2);
  }
  const colours = ["#1565c0", "#6a1b9a", "#00838f"];
  ch.series.forEach((f, i) => {
    x.strokeStyle = colours[i]; x.beginPath();
    let started = false;
    for (const p of pts) {
      const v = f(p);
      if (v === null) { started = false; continue; }
      if (started) x.lineTo(X(p.t), Y(v)); else { x.moveTo(X(p.t), Y(v)); started = true; }
    }
    x.stroke();
  });
}

// The bridge as a bar, the train as a block at its position.
function drawTrain(b) {
  const c = b.train, w = c.clientWidth, h = c.clientHeight;
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  const x = c.getContext("2d");
  x.clearRect(0, 0, w, h);
  const len = b.info.track_length_m, L = 10, R = 10;
  const X = s => L + Math.min(Math.max(s / len, -0.05), 1.05) * (w - L - R) / 1.1 + (w - L - R) * 0.05 / 1.1;
  x.fillStyle = "#90a4ae"; x.fillRect(X(0), h - 14, X(len) - X(0), 6);
  x.fillStyle = "#5b6470"; x.font = "11px system-ui";
  x.fillText("0 m", X(0), h - 1); x.fillText(`${len.toFixed(0)} m`, X(len) - 30, h - 1);
  if (!b.state) return;
  const head = b.state.train[0], tail = head - b.info.train_length_m;
  x.fillStyle = "#1565c0";
  x.fillRect(X(tail), h - 30, Math.max(X(head) - X(tail), 2), 14);
}

function draw(b) {
  for (const ch of b.charts) drawChart(b, ch);
  drawTrain(b);
}

function onSnapshot(list) {
  const main = document.getElementById("bridges");
  main.replaceChildren();
  bridges.length = 0;
  for (const s of list) {
    const b = card(s.info);
    b.points = s.points; b.changes = s.changes; b.state = s.state;
    bridges.push(b);
    main.append(b.root);
    showState(b); showHistory(b); draw(b);
  }
}

function onUpdate(list) {
  list.forEach((u, k) => {
    const b = bridges[k];
    if (!b) return;
    if (u.points.length) {
      b.points.push(...u.points);
      const t1 = b.points[b.points.length - 1].t;
      while (b.points.length && b.points[0].t < t1 - WINDOW_S) b.points.shift();
    }
    if (u.changes.length) { b.changes.push(...u.changes); showHistory(b); }
    b.state = u.state;
    showState(b);
    draw(b);
  });
}

function connect() {
  const conn = document.getElementById("connection");
  const es = new EventSource("events" + (token ? "?token=" + encodeURIComponent(token) : ""));
  es.addEventListener("snapshot", e => { conn.textContent = "live"; conn.className = "badge Clear"; onSnapshot(JSON.parse(e.data)); });
  es.addEventListener("update", e => onUpdate(JSON.parse(e.data)));
  es.onerror = () => { conn.textContent = "disconnected: reconnecting"; conn.className = "badge EmergencyBrake"; };
}

connect();
