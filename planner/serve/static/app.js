/* omniplan serve: the browser side.
 *
 * Two modes:
 *   server mode  (no window.OMNIPLAN_REPORT): edits a problem and plans it through the JSON API of
 *                `omniplan serve` (/api/files, /api/file, /api/parse, /api/plan, /api/yaml,
 *                /api/export, WebSocket /api/live);
 *   report mode  (window.OMNIPLAN_REPORT = {problem_data, robot_name, problem_name, summary, view}):
 *                shows a saved plan, no network at all.
 *
 * Units: lengths in metres, times in seconds, angles in degrees where the name says _deg, else
 * radians. The field is drawn in screen pixels from the world frame (x right, y up) through one
 * camera {x0, y0, scale}; robots are drawn in their body frame (metres) inside a transformed group.
 *
 * All mutable state lives in the one `state` object; `window.omniplan` exposes it for tests.
 */
(function () {
  "use strict";

  // ============================================================================ constants

  const SVG_NS = "http://www.w3.org/2000/svg";
  const REPORT = window.OMNIPLAN_REPORT || null;
  const PLAN_DEBOUNCE_MS = 300;        // form edits -> one full plan after this quiet time
  const LIVE_TIMEOUT_MS = 15000;       // a live request without a reply is given up after this
  const BIND_FRACTION = 0.99;          // a sample within 1 % of its limit binds
  const CLEARANCE_BIND_M = 0.005;      // a clearance this close to 0 binds (the obstacle constraint is active)
  const DRAG_THRESHOLD_PX = 3;         // a press that moves less than this is a click
  const SPEED_BINS = 24;               // colour steps of the speed-coloured path
  const WHEEL_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
                         "#17becf", "#bcbd22", "#7f7f7f"];
  const SPEED_STOPS = ["#3b4cc0", "#2c7bb6", "#0096b4", "#2ca25f", "#c9a400", "#f28e1c", "#e2571a", "#c81e1e"];
  const ARROW_COLOURS = {dark: "#1d2430", blue: "#2563eb", brown: "#9a3f12"};   // arrowheads by name
  const DEFAULT_FILENAMES = {csv: "trajectory.csv", json: "summary.json", bag: "plan_bag.zip"};

  // ============================================================================ state

  const state = {
    mode: REPORT ? "report" : "server",
    files: {robots: [], problems: []},
    robotText: "",            // the robot file's YAML text, sent with every plan request
    robotName: "",
    problemName: "",
    problemPath: null,
    problemData: null,        // the problem file as a JSON object (edited in place)
    robot: null,              // robot view: {name, footprint_radius_m, wheel_radius_m, wheels: [...]}
    view: null,               // the VIEW drawn now
    summary: null,            // the last full plan's summary (`omniplan solve --json`, without view)
    status: null,             // what the status bar shows: {verified, reasons, duration_s, ...}
    selection: null,          // {kind, index} of the selected item, or null
    t_s: 0,                   // playback time
    playing: false,
    lastFrameMs: 0,
    camera: {x0: -3, y0: 2, scale: 100},   // world point at the SVG's top-left [m]; pixels per metre
    editSeq: 0,               // incremented on every change of the problem
    drawnSeq: -1,             // the editSeq of the plan drawn now
    planId: 0,                // incremented each time a plan is drawn
    plan: {inFlight: false, pending: false, timer: null, requestedSeq: -1},
    live: {socket: null, open: false, inFlight: null, sentSeq: -1, nextId: 1, timer: null, failures: 0},
    drag: null,               // the pointer gesture in progress on the field
  };

  // The interface for tests (and the browser console).
  const api = {
    state,
    problemData: () => state.problemData,
    view: () => state.view,
    setTime: (t) => setTime(t),
    problemYaml: () => fetchProblemYaml(),
    liveReplies: [],
    ready: false,
    lastSavedYaml: null,
  };
  window.omniplan = api;

  // ============================================================================ small helpers

  const $ = (id) => document.getElementById(id);
  const isNum = (v) => typeof v === "number" && Number.isFinite(v);
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  const round3 = (v) => Math.round(v * 1000) / 1000;
  const deepCopy = (v) => JSON.parse(JSON.stringify(v));
  const DEG = 180 / Math.PI;

  /** Creates an SVG element with attributes, appended to parent when given. */
  function svgEl(tag, attrs, parent) {
    const el = document.createElementNS(SVG_NS, tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v !== undefined && v !== null) el.setAttribute(k, v);
    }
    if (parent) parent.appendChild(el);
    return el;
  }

  /** Creates an HTML element with attributes and text, appended to parent when given. */
  function htmlEl(tag, attrs, parent, text) {
    const el = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v !== undefined && v !== null) el.setAttribute(k, v);
    }
    if (text !== undefined) el.textContent = text;
    if (parent) parent.appendChild(el);
    return el;
  }

  /** A number as the form shows it: exact, but without floating-point noise (12 digits). */
  function exactText(v) {
    return isNum(v) ? String(Number(v.toPrecision(12))) : "";
  }

  const fmt = (v, digits = 2) => (isNum(v) ? v.toFixed(digits) : "–");

  /** The colour of a speed fraction f in [0, 1] on the SPEED_STOPS ramp. */
  function rampColour(f) {
    const x = clamp(f, 0, 1) * (SPEED_STOPS.length - 1);
    const i = Math.min(Math.floor(x), SPEED_STOPS.length - 2);
    const a = hexRgb(SPEED_STOPS[i]), b = hexRgb(SPEED_STOPS[i + 1]), u = x - i;
    const mix = (k) => Math.round(a[k] + (b[k] - a[k]) * u);
    return `rgb(${mix(0)},${mix(1)},${mix(2)})`;
  }

  function hexRgb(hex) {
    const n = parseInt(hex.slice(1), 16);
    return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
  }

  const wheelColour = (i) => WHEEL_COLOURS[i % WHEEL_COLOURS.length];
  const baseName = (path) => String(path || "").split(/[\\/]/).pop();

  // ============================================================================ API client

  class ApiError extends Error {}

  /** One JSON request to the server; throws ApiError with the server's message on failure.
   *  With raw = true, returns the Response (for file downloads). */
  async function request(method, url, body, raw = false) {
    let resp;
    try {
      resp = await fetch(url, {
        method,
        headers: body !== undefined ? {"Content-Type": "application/json"} : {},
        body: body !== undefined ? JSON.stringify(body) : undefined,
      });
    } catch (err) {
      throw new ApiError(`the server does not answer (${err.message})`);
    }
    if (!resp.ok) throw new ApiError(await errorMessage(resp));
    return raw ? resp : resp.json();
  }

  /** The message of an error response: error.message of the JSON body, else the HTTP status. */
  async function errorMessage(resp) {
    if (resp.status === 413) return "the request is too large (HTTP 413)";
    let text = "";
    try {
      text = await resp.text();
      const body = JSON.parse(text);
      if (body && body.error && body.error.message) return String(body.error.message);
    } catch (err) { /* not JSON: fall through */ }
    return `HTTP ${resp.status}${text ? ": " + text.slice(0, 200) : ""}`;
  }

  /** The body of /api/plan, /api/export and the live messages: the problem as JSON text. */
  function planBody() {
    return {
      robot: state.robotText,
      problem: JSON.stringify(state.problemData),
      robot_name: state.robotName,
      problem_name: state.problemName,
    };
  }

  /** Saves a Blob as a file through a temporary <a download>. */
  function saveBlob(blob, filename) {
    const url = URL.createObjectURL(blob);
    const a = htmlEl("a", {href: url, download: filename}, document.body);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 2000);
  }

  /** The filename of a Content-Disposition header, else the fallback. */
  function dispositionName(resp, fallback) {
    const cd = resp.headers.get("Content-Disposition") || "";
    const m = /filename\*?=(?:UTF-8'')?"?([^";]+)"?/i.exec(cd);
    return m ? decodeURIComponent(m[1]) : fallback;
  }

  // ============================================================================ status bar

  /** Writes state.status and the request state into #status (text and data attributes). */
  function renderStatus() {
    const el = $("status"), s = state.status;
    el.dataset.planId = String(state.planId);
    const verdict = $("status-verdict");
    if (s) {
      el.dataset.verified = String(!!s.verified);
      el.dataset.durationS = isNum(s.duration_s) ? String(s.duration_s) : "";
      el.dataset.source = s.source;
      verdict.className = "verdict";
      verdict.textContent = s.verified ? "verified"
        : "NOT verified: " + (s.reasons && s.reasons.length ? s.reasons.join("; ") : "no reason given");
      verdict.title = verdict.textContent;          // the bar is one line: the whole verdict on hover
      let dur = isNum(s.duration_s) ? `${s.duration_s.toFixed(2)} s` : "no duration";
      if (isNum(s.duration_s) && isNum(s.baseline_s)) {
        const kind = String(s.baseline_kind || "cubic").split(" ")[0];   // "cubic (stop at each waypoint)" -> "cubic"
        dur += ` (${kind} ${s.baseline_s.toFixed(2)} s, ${(s.baseline_s / s.duration_s).toFixed(2)}x)`;
      }
      $("status-duration").textContent = dur;
      $("status-solve").textContent = isNum(s.solve_time_s) ? `solve ${s.solve_time_s.toFixed(2)} s` : "";
      $("status-source").textContent = s.source === "replan" ? "live re-plan" : "full solve";
    } else {
      verdict.className = "verdict none";
      verdict.textContent = "no plan yet";
    }
    renderBusy();
  }

  /** data-busy and "planning..." while a full plan or a live reply is awaited. */
  function renderBusy() {
    const p = state.plan;
    const busy = p.inFlight || p.pending || p.timer !== null || state.live.inFlight !== null;
    $("status").dataset.busy = String(busy);
    $("status-busy").hidden = !busy;
  }

  /** A message in the status bar: kind "error" (red), "info" or "" (clears it). */
  function showMessage(text, kind = "error") {
    const el = $("status-message");
    el.textContent = text || "";
    el.title = text || "";
    el.className = "message " + (text ? kind : "");
    $("status").dataset.error = kind === "error" && text ? "true" : "false";
  }

  /** The status of a full plan response (the `solve --json` object with its view). */
  function statusFromSummary(resp) {
    const opt = resp.optimal || {}, plan = resp.view && resp.view.plan, base = resp.baseline || {};
    const check = opt.check || {};
    const reasons = (plan && plan.reasons && plan.reasons.length ? plan.reasons : check.reasons) ||
                    (opt.status ? [String(opt.status)] : []);
    return {
      verified: plan ? !!plan.verified : !!opt.verified,
      reasons,
      duration_s: plan && isNum(plan.duration_s) ? plan.duration_s : opt.duration_s,
      solve_time_s: isNum(opt.solve_time_s) ? opt.solve_time_s : plan && plan.solve_time_s,
      baseline_s: isNum(base.duration_s) ? base.duration_s : baselineOf(resp.view).duration_s,
      baseline_kind: base.kind || baselineOf(resp.view).kind,
      source: "solve",
    };
  }

  const baselineOf = (view) => (view && view.baseline) || {};

  // ============================================================================ problem data access

  const problem = () => state.problemData || {};

  /** The (x, y) of a start/goal/waypoint object (start and goal default to 0). */
  const pointXY = (p) => [isNum(p && p.x) ? p.x : 0, isNum(p && p.y) ? p.y : 0];

  /** The angle key ("phi" or "heading") of an object in degrees, from key_deg or key [rad]; null
   *  when not given or "free". */
  function angleDeg(obj, key) {
    if (!obj) return null;
    if (isNum(obj[key + "_deg"])) return obj[key + "_deg"];
    if (isNum(obj[key])) return obj[key] * DEG;
    return null;
  }

  /** Writes an angle in degrees as key_deg and removes key [rad]; null removes both. */
  function setAngleDeg(obj, key, deg) {
    delete obj[key];
    if (deg === null) delete obj[key + "_deg"];
    else obj[key + "_deg"] = deg;
  }

  /** The object of an item: start, goal, a waypoint, an obstacle or a keep-in vertex ([x, y]). */
  function itemOf(kind, index) {
    const pd = problem();
    switch (kind) {
      case "start": return pd.start || null;
      case "goal": return pd.goal || null;
      case "waypoint": return (pd.waypoints || [])[index] || null;
      case "obstacle": return (pd.obstacles || [])[index] || null;
      case "keepin-vertex": return pd.keep_in && pd.keep_in.polygon ? pd.keep_in.polygon[index] || null : null;
      default: return null;
    }
  }

  /** A copy of what a drag of the item moves, taken when the drag starts. */
  function dragOrigin(kind, item) {
    if (kind === "obstacle") return item.circle ? [item.circle.x, item.circle.y] : deepCopy(item.polygon);
    if (kind === "keepin-vertex") return [item[0], item[1]];
    return pointXY(item);
  }

  /** Moves an item to its drag origin plus (dx, dy) [m], rounded to the millimetre. */
  function moveItem(kind, item, origin, dx, dy) {
    if (kind === "obstacle" && item.circle) {
      item.circle.x = round3(origin[0] + dx);
      item.circle.y = round3(origin[1] + dy);
    } else if (kind === "obstacle") {
      item.polygon = origin.map(([x, y]) => [round3(x + dx), round3(y + dy)]);
    } else if (kind === "keepin-vertex") {
      item[0] = round3(origin[0] + dx);
      item[1] = round3(origin[1] + dy);
    } else {
      item.x = round3(origin[0] + dx);
      item.y = round3(origin[1] + dy);
    }
  }

  /** A circle obstacle's centre at time t: c + v s + a s^2 / 2, s = min(t, until_s), s >= 0. */
  function obstacleCentreAt(ob, t) {
    const c = ob.circle;
    if (!ob.velocity) return [c.x, c.y];
    let s = Math.max(0, t);
    if (isNum(ob.until_s)) s = Math.min(s, ob.until_s);
    const a = ob.acceleration || {x: 0, y: 0};
    return [c.x + ob.velocity.x * s + 0.5 * a.x * s * s, c.y + ob.velocity.y * s + 0.5 * a.y * s * s];
  }

  /** Marks the problem changed: redraws the field and plans it (debounced unless immediate). */
  function problemChanged({immediate = false, structure = false} = {}) {
    state.editSeq += 1;
    renderScene();
    if (structure) { renderSegments(); renderForm(); }
    if (immediate) requestFullPlan(); else schedulePlan();
  }

  // ============================================================================ editing: add and delete

  /** Adds a waypoint after the selected one (or the start), else at the end, halfway between its
   *  neighbours; the segment it splits keeps its limits on both halves. */
  function addWaypoint() {
    const pd = problem();
    if (!pd.start || !pd.goal) return;
    pd.waypoints = pd.waypoints || [];
    const wps = pd.waypoints, sel = state.selection;
    let at = wps.length;
    if (sel && sel.kind === "waypoint") at = sel.index + 1;
    else if (sel && sel.kind === "start") at = 0;
    const prev = at === 0 ? pointXY(pd.start) : pointXY(wps[at - 1]);
    const next = at < wps.length ? pointXY(wps[at]) : pointXY(pd.goal);
    wps.splice(at, 0, {x: round3((prev[0] + next[0]) / 2), y: round3((prev[1] + next[1]) / 2)});
    if (pd.segments) {
      pd.segments = pd.segments.flatMap((s) => s.index > at ? [{...s, index: s.index + 1}]
        : s.index === at ? [s, {...deepCopy(s), index: at + 1}] : [s]);
    }
    state.selection = {kind: "waypoint", index: at};
    problemChanged({structure: true});
  }

  /** Deletes waypoint j; its two segments merge into one (the first's limits win). */
  function deleteWaypoint(j) {
    const pd = problem();
    pd.waypoints.splice(j, 1);
    if (pd.waypoints.length === 0) delete pd.waypoints;
    if (pd.segments) {
      const hasJ = pd.segments.some((s) => s.index === j);
      pd.segments = pd.segments.flatMap((s) => {
        if (s.index === j + 1) return hasJ ? [] : [{...s, index: j}];
        return s.index > j + 1 ? [{...s, index: s.index - 1}] : [s];
      });
      if (pd.segments.length === 0) delete pd.segments;
    }
    state.selection = null;
    problemChanged({structure: true});
  }

  /** The world point at the middle of the field view [m]. */
  function viewCentre() {
    const [w, h] = fieldSize();
    return toWorld(w / 2, h / 2).map(round3);
  }

  function addCircleObstacle() {
    const [x, y] = viewCentre(), pd = problem();
    pd.obstacles = pd.obstacles || [];
    pd.obstacles.push({circle: {x, y, radius: 0.2}});
    state.selection = {kind: "obstacle", index: pd.obstacles.length - 1};
    problemChanged({structure: true});
  }

  function addSquareObstacle() {
    const [x, y] = viewCentre(), h = 0.2, pd = problem();
    pd.obstacles = pd.obstacles || [];
    pd.obstacles.push({polygon: [[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]].map((p) => p.map(round3))});
    state.selection = {kind: "obstacle", index: pd.obstacles.length - 1};
    problemChanged({structure: true});
  }

  function deleteObstacle(i) {
    const pd = problem();
    pd.obstacles.splice(i, 1);
    if (pd.obstacles.length === 0) delete pd.obstacles;
    state.selection = null;
    problemChanged({structure: true});
  }

  // ============================================================================ field: camera

  function fieldSize() {
    const r = $("field").getBoundingClientRect();
    return [Math.max(r.width, 1), Math.max(r.height, 1)];
  }

  /** World [m] -> SVG pixels (y flipped). */
  function toScreen(x, y) {
    const c = state.camera;
    return [(x - c.x0) * c.scale, (c.y0 - y) * c.scale];
  }

  /** SVG pixels -> world [m]. */
  function toWorld(sx, sy) {
    const c = state.camera;
    return [c.x0 + sx / c.scale, c.y0 - sy / c.scale];
  }

  /** The pointer's position in SVG pixels. */
  function localPoint(ev) {
    const r = $("field").getBoundingClientRect();
    return [ev.clientX - r.left, ev.clientY - r.top];
  }

  /** The world box [xmin, ymin, xmax, ymax] of everything on the field. */
  function sceneBounds() {
    const pd = problem(), xs = [], ys = [];
    const add = (x, y, r = 0) => { xs.push(x - r, x + r); ys.push(y - r, y + r); };
    const rf = state.robot ? state.robot.footprint_radius_m || 0 : 0;
    if (pd.keep_in && pd.keep_in.polygon) pd.keep_in.polygon.forEach(([x, y]) => add(x, y));
    if (pd.field) { add(pd.field.x[0], pd.field.y[0]); add(pd.field.x[1], pd.field.y[1]); }
    for (const p of [pd.start, pd.goal, ...(pd.waypoints || [])]) if (p) add(...pointXY(p), rf + (p.tolerance || 0));
    for (const ob of pd.obstacles || []) {
      if (ob.circle) add(ob.circle.x, ob.circle.y, ob.circle.radius);
      else (ob.polygon || []).forEach(([x, y]) => add(x, y));
    }
    const plan = state.view && state.view.plan;
    if (plan) plan.x_m.forEach((x, k) => add(x, plan.y_m[k], rf));
    if (!xs.length) return [-1, -1, 1, 1];
    return [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
  }

  /** Zooms and pans so that the whole scene fits the field view. */
  function fitView() {
    const [w, h] = fieldSize();
    const [x0, y0, x1, y1] = sceneBounds();
    const bw = Math.max(x1 - x0, 0.5), bh = Math.max(y1 - y0, 0.5);
    const scale = 0.9 * Math.min(w / bw, h / bh);
    state.camera = {scale, x0: (x0 + x1) / 2 - w / 2 / scale, y0: (y0 + y1) / 2 + h / 2 / scale};
    renderScene();
  }

  /** Zooms by factor around the screen point (sx, sy). */
  function zoomAt(sx, sy, factor) {
    const [wx, wy] = toWorld(sx, sy), c = state.camera;
    c.scale = clamp(c.scale * factor, 2, 20000);
    c.x0 = wx - sx / c.scale;
    c.y0 = wy + sy / c.scale;
    renderScene();
  }

  // ============================================================================ field: drawing

  const layers = {};

  /** Creates the SVG's defs and layers once (bottom to top). */
  function initField() {
    const svg = $("field");
    const defs = svgEl("defs", {}, svg);
    for (const [name, colour] of Object.entries(ARROW_COLOURS)) {
      const marker = svgEl("marker", {id: `arrow-${name}`, viewBox: "0 0 10 10", refX: 9, refY: 5, markerWidth: 7,
                                      markerHeight: 7, orient: "auto"}, defs);
      svgEl("path", {d: "M0,0 L10,5 L0,10 z", fill: colour}, marker);
    }
    for (const name of ["grid", "region", "obstacles", "baseline", "path", "ghosts", "robot", "markers"]) {
      layers[name] = svgEl("g", {class: `layer-${name}`}, svg);
    }
    layers.robot.id = "robot";
    $("speed-legend").querySelector(".ramp").style.background = `linear-gradient(to right, ${SPEED_STOPS.join(",")})`;
  }

  /** Redraws the whole field from state (cheap: a few hundred elements). */
  function renderScene() {
    for (const name of Object.keys(layers)) if (name !== "robot") layers[name].replaceChildren();
    if (!state.problemData) return;
    drawGrid();
    drawRegion();
    drawObstacles();
    drawBaseline();
    drawPlanPath();
    drawGhosts();
    drawMarkers();
    drawRobot();
    updateRobot();
  }

  /** A light grid at a round step of at least ~50 px, with the axes darker. */
  function drawGrid() {
    const [w, h] = fieldSize(), c = state.camera, g = layers.grid;
    const step = [0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50].find((s) => s * c.scale >= 50) || 100;
    const [xa, yb] = toWorld(0, h), [xb, ya] = toWorld(w, 0);
    for (let x = Math.ceil(xa / step) * step; x <= xb; x += step) {
      const [sx] = toScreen(x, 0);
      svgEl("line", {x1: sx, y1: 0, x2: sx, y2: h, class: Math.abs(x) < step / 2 ? "axis" : ""}, g);
    }
    for (let y = Math.ceil(yb / step) * step; y <= ya; y += step) {
      const [, sy] = toScreen(0, y);
      svgEl("line", {x1: 0, y1: sy, x2: w, y2: sy, class: Math.abs(y) < step / 2 ? "axis" : ""}, g);
    }
    $("grid-label").textContent = `grid ${step} m`;
  }

  const polyPoints = (pts) => pts.map(([x, y]) => toScreen(x, y).join(",")).join(" ");

  /** The keep-in polygon and the field rectangle. */
  function drawRegion() {
    const pd = problem();
    if (pd.keep_in && pd.keep_in.polygon) svgEl("polygon", {points: polyPoints(pd.keep_in.polygon), class: "region"}, layers.region);
    if (pd.field) {
      const [x0, x1] = pd.field.x, [y0, y1] = pd.field.y;
      svgEl("polygon", {points: polyPoints([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]), class: "field-rect"}, layers.region);
    }
  }

  /** Obstacles at the playback time; a moving circle's handle is its position at t = 0 (faded
   *  when t > 0, with the disc at t drawn solid) and its velocity an arrow (1 s of travel). */
  function drawObstacles() {
    const g = layers.obstacles, t = state.t_s, k = state.camera.scale;
    (problem().obstacles || []).forEach((ob, i) => {
      const selected = isSelected("obstacle", i) ? " selected" : "";
      const attrs = {"data-kind": "obstacle", "data-index": i};
      if (ob.polygon) {
        svgEl("polygon", {...attrs, points: polyPoints(ob.polygon), class: "handle obstacle" + selected}, g);
        return;
      }
      if (!ob.circle) return;
      const moving = !!ob.velocity && t > 0;
      const [sx, sy] = toScreen(ob.circle.x, ob.circle.y), r = ob.circle.radius * k;
      svgEl("circle", {...attrs, cx: sx, cy: sy, r, class: "handle obstacle" + selected + (moving ? " faded" : "")}, g);
      if (ob.velocity) {
        const [ex, ey] = toScreen(ob.circle.x + ob.velocity.x, ob.circle.y + ob.velocity.y);
        svgEl("line", {x1: sx, y1: sy, x2: ex, y2: ey, class: "velocity deco", "marker-end": "url(#arrow-brown)"}, g);
      }
      if (moving) {
        const [cx, cy] = toScreen(...obstacleCentreAt(ob, t));
        svgEl("circle", {cx, cy, r, class: "obstacle moving-now", "data-moving-index": i}, g);
      }
    });
  }

  /** The cubic (or trapezoid) baseline as a dashed grey line. */
  function drawBaseline() {
    const b = state.view && state.view.baseline;
    if (!b || !b.x_m || !b.x_m.length) return;
    svgEl("polyline", {points: polyPoints(b.x_m.map((x, k) => [x, b.y_m[k]])), class: "baseline"}, layers.baseline);
  }

  /** The plan's path, each segment coloured by its speed relative to the peak (binned into a few
   *  paths), and the legend's maximum. */
  function drawPlanPath() {
    const plan = state.view && state.view.plan, legend = $("speed-legend");
    legend.hidden = !plan;
    if (!plan || plan.x_m.length < 2) return;
    const speeds = plan.speed_m_s || [];
    const vmax = Math.max(1e-9, ...speeds.filter(isNum));
    const bins = Array.from({length: SPEED_BINS}, () => []);
    const pts = plan.x_m.map((x, k) => toScreen(x, plan.y_m[k]));
    for (let k = 0; k + 1 < pts.length; k++) {
      const v = ((speeds[k] || 0) + (speeds[k + 1] || 0)) / 2;
      const b = Math.min(SPEED_BINS - 1, Math.floor((v / vmax) * SPEED_BINS));
      bins[b].push(`M${pts[k][0].toFixed(1)},${pts[k][1].toFixed(1)}L${pts[k + 1][0].toFixed(1)},${pts[k + 1][1].toFixed(1)}`);
    }
    bins.forEach((segs, b) => {
      if (segs.length) svgEl("path", {d: segs.join(""), class: "path", stroke: rampColour((b + 0.5) / SPEED_BINS)}, layers.path);
    });
    $("speed-legend-max").textContent = `${vmax.toFixed(2)} m/s`;
  }

  /** Faded robots at the start and the goal poses. */
  function drawGhosts() {
    const pd = problem();
    for (const p of [pd.start, pd.goal]) {
      if (!p || !state.robot) continue;
      const g = svgEl("g", {}, layers.ghosts);
      drawRobotBody(g, state.robot);
      placeRobot(g, ...pointXY(p), (angleDeg(p, "phi") || 0) / DEG);
    }
  }

  /** The robot in its body frame [m]: footprint, nose line (body x) and each wheel as a small
   *  rectangle along drive_deg (colour = its plot colour), with a line along the rollers when
   *  roller_deg is not 0. */
  function drawRobotBody(g, robot) {
    const body = svgEl("g", {class: "body"}, g);
    const r = robot.footprint_radius_m || 0.1, wr = robot.wheel_radius_m || r / 4;
    svgEl("circle", {cx: 0, cy: 0, r, class: "footprint"}, body);
    svgEl("line", {x1: 0, y1: 0, x2: r, y2: 0, class: "nose"}, body);
    (robot.wheels || []).forEach((w, i) => {
      const wg = svgEl("g", {transform: `translate(${w.x_m} ${w.y_m}) rotate(${w.drive_deg || 0})`}, body);
      svgEl("rect", {x: -wr, y: -wr * 0.35, width: 2 * wr, height: 0.7 * wr, class: "wheel", fill: wheelColour(i)}, wg);
      if (w.roller_deg) {
        const a = w.roller_deg / DEG, dx = 0.9 * wr * Math.cos(a), dy = 0.9 * wr * Math.sin(a);
        svgEl("line", {x1: -dx, y1: -dy, x2: dx, y2: dy, class: "roller"}, wg);
      }
    });
  }

  /** Places a robot group at world pose (x, y, phi [rad]): body metres -> screen pixels. */
  function placeRobot(g, x, y, phi) {
    const [sx, sy] = toScreen(x, y), k = state.camera.scale;
    g.setAttribute("transform", `translate(${sx} ${sy}) scale(${k} ${-k}) rotate(${phi * DEG})`);
  }

  /** The playback robot #robot (its body is rebuilt when the robot changes). */
  function drawRobot() {
    const g = layers.robot;
    if (g.dataset.robotKey !== JSON.stringify(state.robot)) {
      g.replaceChildren();
      if (state.robot) drawRobotBody(g, state.robot);
      g.dataset.robotKey = JSON.stringify(state.robot);
    }
  }

  /** Start, goal and waypoints (tolerance circles, heading and velocity arrows, labels) and the
   *  keep-in vertices: the draggable handles, on top. */
  function drawMarkers() {
    const pd = problem(), g = layers.markers;
    const rf = ((state.robot && state.robot.footprint_radius_m) || 0.1) * state.camera.scale;
    const arrowLen = clamp(1.6 * rf, 26, 70);
    const point = (p, kind, index, label) => {
      const [sx, sy] = toScreen(...pointXY(p));
      if (isNum(p.tolerance) && p.tolerance > 0) {
        svgEl("circle", {cx: sx, cy: sy, r: p.tolerance * state.camera.scale, class: "tolerance deco"}, g);
      }
      const phi = angleDeg(p, "phi");
      if (phi !== null) arrow(g, sx, sy, phi, arrowLen, "heading-arrow", "dark");
      const vdir = angleDeg(p, "heading");
      if (vdir !== null && p.speed > 0) arrow(g, sx, sy, vdir, arrowLen * 0.8, "vel-arrow", "blue");
      svgEl("circle", {cx: sx, cy: sy, r: kind === "waypoint" ? 6.5 : 7.5, "data-kind": kind, "data-index": index,
                       class: "handle point" + (isSelected(kind, index) ? " selected" : "")}, g);
      svgEl("text", {x: sx + 9, y: sy - 9, class: "label"}, g).textContent = label;
    };
    if (pd.start) point(pd.start, "start", undefined, "start");
    (pd.waypoints || []).forEach((w, i) => point(w, "waypoint", i, String(i)));
    if (pd.goal) point(pd.goal, "goal", undefined, "goal");
    for (const seg of pd.segments || []) {          // the points a segment's body x axis aims at
      if (!seg.point_at || !isNum(seg.point_at.x) || !isNum(seg.point_at.y)) continue;
      const [sx, sy] = toScreen(seg.point_at.x, seg.point_at.y);
      svgEl("path", {d: `M${sx - 7},${sy}H${sx + 7}M${sx},${sy - 7}V${sy + 7}`, class: "aim deco"}, g);
      svgEl("text", {x: sx + 9, y: sy + 14, class: "label"}, g).textContent = `aim (segment ${seg.index})`;
    }
    if (pd.keep_in && pd.keep_in.polygon) {
      pd.keep_in.polygon.forEach(([x, y], i) => {
        const [sx, sy] = toScreen(x, y);
        svgEl("rect", {x: sx - 5, y: sy - 5, width: 10, height: 10, "data-kind": "keepin-vertex", "data-index": i,
                       class: "handle" + (isSelected("keepin-vertex", i) ? " selected" : "")}, g);
      });
    }
  }

  /** An arrow from screen (sx, sy) along a world angle [deg], len pixels long (head: ARROW_COLOURS). */
  function arrow(g, sx, sy, deg, len, cls, head) {
    const a = deg / DEG;
    svgEl("line", {x1: sx, y1: sy, x2: sx + len * Math.cos(a), y2: sy - len * Math.sin(a), class: cls + " deco",
                   "marker-end": `url(#arrow-${head})`}, g);
  }

  const isSelected = (kind, index) => !!state.selection && state.selection.kind === kind &&
    (state.selection.index === index || (state.selection.index === undefined && index === undefined));

  // ============================================================================ playback

  const currentPlan = () => (state.view && state.view.plan) || null;

  function planDuration() {
    const p = currentPlan();
    if (!p || !p.t_s || !p.t_s.length) return 0;
    return isNum(p.duration_s) ? p.duration_s : p.t_s[p.t_s.length - 1];
  }

  /** The plan's pose (x, y, phi) at time t, interpolated linearly between samples. */
  function poseAt(t) {
    const p = currentPlan();
    if (!p || !p.t_s.length) {
      const s = problem().start;
      return s ? [...pointXY(s), (angleDeg(s, "phi") || 0) / DEG] : [0, 0, 0];
    }
    const ts = p.t_s, n = ts.length;
    if (t <= ts[0]) return [p.x_m[0], p.y_m[0], p.phi_rad[0]];
    if (t >= ts[n - 1]) return [p.x_m[n - 1], p.y_m[n - 1], p.phi_rad[n - 1]];
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid; else hi = mid;
    }
    const u = (t - ts[lo]) / Math.max(ts[hi] - ts[lo], 1e-12);
    const lerp = (arr) => arr[lo] + (arr[hi] - arr[lo]) * u;
    return [lerp(p.x_m), lerp(p.y_m), lerp(p.phi_rad)];
  }

  /** Moves #robot to the pose at the playback time and records it in its data attributes. */
  function updateRobot() {
    const g = layers.robot;
    if (!g) return;
    const [x, y, phi] = poseAt(state.t_s);
    placeRobot(g, x, y, phi);
    g.dataset.xM = x.toFixed(4);
    g.dataset.yM = y.toFixed(4);
    g.dataset.tS = state.t_s.toFixed(3);
    g.style.display = state.robot ? "" : "none";
  }

  /** Sets the playback time [s] (clamped to the plan): robot, moving obstacles, plot cursors. */
  function setTime(t) {
    const dur = planDuration();
    state.t_s = clamp(isNum(t) ? t : 0, 0, dur);
    const scrub = $("scrub");
    scrub.max = String(dur);
    scrub.value = String(state.t_s);
    $("time").textContent = `t = ${state.t_s.toFixed(2)} s`;
    if ((problem().obstacles || []).some((ob) => ob.velocity)) {
      layers.obstacles.replaceChildren();
      drawObstacles();
    }
    updateRobot();
    plots.forEach((p) => p.setCursor(state.t_s));
  }

  function play() {
    const dur = planDuration();
    if (dur <= 0) return;
    if (state.t_s >= dur - 1e-6) setTime(0);
    if (state.playing) return;
    state.playing = true;
    state.lastFrameMs = performance.now();
    requestAnimationFrame(tick);
  }

  function pause() { state.playing = false; }

  /** One animation frame of real-time playback. */
  function tick(nowMs) {
    if (!state.playing) return;
    const dt = Math.max(0, nowMs - state.lastFrameMs) / 1000;
    state.lastFrameMs = nowMs;
    const dur = planDuration();
    const t = state.t_s + dt;
    if (t >= dur) state.playing = false;
    setTime(Math.min(t, dur));
    if (state.playing) requestAnimationFrame(tick);
  }

  // ============================================================================ field: pointer input

  /** Press: on a handle selects it and starts dragging it (server mode); on the background starts
   *  a pan (a click without movement clears the selection). */
  function onPointerDown(ev) {
    if (ev.button !== 0 || !state.problemData) return;
    const svg = $("field");
    const handle = ev.target.closest ? ev.target.closest(".handle") : null;
    const start = localPoint(ev);
    try { svg.setPointerCapture(ev.pointerId); } catch (err) { /* synthetic events: no capture */ }
    ev.preventDefault();
    if (handle) {
      const kind = handle.dataset.kind;
      const index = handle.dataset.index !== undefined ? Number(handle.dataset.index) : undefined;
      select(kind, index);
      const item = itemOf(kind, index);
      if (state.mode === "server" && item) {
        state.drag = {type: "item", kind, index, item, start, startWorld: toWorld(...start),
                      origin: dragOrigin(kind, item), moved: false};
      }
    } else {
      state.drag = {type: "pan", start, camera: {...state.camera}, moved: false};
      svg.classList.add("panning");
    }
  }

  /** Move: drags the item (and sends live re-plans) or pans the view. */
  function onPointerMove(ev) {
    const d = state.drag;
    if (!d) return;
    const p = localPoint(ev);
    if (!d.moved && Math.hypot(p[0] - d.start[0], p[1] - d.start[1]) < DRAG_THRESHOLD_PX) return;
    if (d.type === "pan") {
      d.moved = true;
      state.camera.x0 = d.camera.x0 - (p[0] - d.start[0]) / state.camera.scale;
      state.camera.y0 = d.camera.y0 + (p[1] - d.start[1]) / state.camera.scale;
      renderScene();
      return;
    }
    if (!d.moved) {
      d.moved = true;
      cancelScheduledPlan();
    }
    const [wx, wy] = toWorld(...p);
    moveItem(d.kind, d.item, d.origin, wx - d.startWorld[0], wy - d.startWorld[1]);
    state.editSeq += 1;
    renderScene();
    refreshFormValues();
    liveRequest();
  }

  /** Release: a moved item gets its full plan now; a background click clears the selection. */
  function onPointerUp(ev) {
    const d = state.drag;
    state.drag = null;
    const svg = $("field");
    svg.classList.remove("panning");
    try { svg.releasePointerCapture(ev.pointerId); } catch (err) { /* not captured */ }
    if (!d) return;
    if (d.type === "item" && d.moved) requestFullPlan();
    if (d.type === "pan" && !d.moved) select(null);
  }

  function onWheel(ev) {
    if (!state.problemData) return;
    ev.preventDefault();
    zoomAt(...localPoint(ev), Math.exp(-ev.deltaY * 0.0015));
  }

  function initFieldInput() {
    const svg = $("field");
    svg.addEventListener("pointerdown", onPointerDown);
    svg.addEventListener("pointermove", onPointerMove);
    svg.addEventListener("pointerup", onPointerUp);
    svg.addEventListener("pointercancel", onPointerUp);
    svg.addEventListener("wheel", onWheel, {passive: false});
  }

  // ============================================================================ side panel: the selected item's form

  /* The form fields per item kind: [path in the item, label, unit, type]. Types: "num" (a number;
     empty deletes the key), "req" (a required number), "angle" (an angle in degrees written back as
     key_deg), "bool" (a checkbox; false deletes the key), "vec" (a component of {x, y}). */
  const FIELDS = {
    start: [["x", "x", "m", "num"], ["y", "y", "m", "num"], ["phi", "heading φ", "deg", "angle"],
            ["speed", "speed", "m/s", "num"], ["heading", "velocity direction", "deg", "angle"],
            ["omega", "turn rate ω", "rad/s", "num"]],
    goal: [["x", "x", "m", "num"], ["y", "y", "m", "num"], ["phi", "heading φ", "deg", "angle"],
           ["phi_free", "heading free", "", "free"],
           ["speed", "speed", "m/s", "num"], ["heading", "velocity direction", "deg", "angle"],
           ["not_before_s", "not before", "s", "num"], ["not_after_s", "not after", "s", "num"]],
    waypoint: [["x", "x", "m", "req"], ["y", "y", "m", "req"], ["phi", "heading φ", "deg", "angle"],
               ["tolerance", "tolerance", "m", "num"], ["stop", "stop (at rest)", "", "bool"],
               ["speed", "speed", "m/s", "num"], ["heading", "velocity direction", "deg", "angle"],
               ["not_before_s", "not before", "s", "num"], ["not_after_s", "not after", "s", "num"]],
    circle: [["circle.x", "x", "m", "req"], ["circle.y", "y", "m", "req"], ["circle.radius", "radius", "m", "req"],
             ["velocity.x", "velocity x", "m/s", "vec"], ["velocity.y", "velocity y", "m/s", "vec"],
             ["acceleration.x", "acceleration x", "m/s²", "vec"], ["acceleration.y", "acceleration y", "m/s²", "vec"],
             ["until_s", "moves until", "s", "num"]],
    "keepin-vertex": [["0", "x", "m", "req"], ["1", "y", "m", "req"]],
  };

  function select(kind, index) {
    state.selection = kind ? {kind, index} : null;
    renderForm();
    renderScene();
  }

  /** The form field list of the selected item (circle and polygon obstacles differ). */
  function fieldsOf(kind, item) {
    if (kind === "obstacle") return item.circle ? FIELDS.circle : null;
    return FIELDS[kind] || null;
  }

  function selectionTitle(kind, index, item) {
    if (kind === "waypoint") return `waypoints[${index}]`;
    if (kind === "obstacle") return `obstacles[${index}] (${item.circle ? "circle" : "polygon"})`;
    if (kind === "keepin-vertex") return `keep_in.polygon[${index}]`;
    return kind;
  }

  /** Builds the form of the selected item (rebuilt on selection, refreshed while dragging). */
  function renderForm() {
    const box = $("selection-form"), sel = state.selection;
    const item = sel ? itemOf(sel.kind, sel.index) : null;
    box.replaceChildren();
    if (!sel || !item) {
      state.selection = null;
      $("selection-title").textContent = "nothing selected";
      htmlEl("p", {class: "hint"}, box, "Click a point, an obstacle or a keep-in corner to see its numbers; " +
             "drag it to move it. Drag the background to pan, use the wheel to zoom.");
      return;
    }
    $("selection-title").textContent = selectionTitle(sel.kind, sel.index, item);
    const readOnly = state.mode !== "server";
    const fields = fieldsOf(sel.kind, item);
    if (fields) {
      for (const [path, label, unit, type] of fields) addFormRow(box, item, path, label, unit, type, readOnly);
    } else {
      addPolygonEditor(box, item, readOnly);
    }
    const arrival = arrivalTime(sel.kind, sel.index);
    if (arrival !== null) htmlEl("div", {class: "note"}, box, `the plan arrives at t = ${arrival.toFixed(3)} s`);
    if (!readOnly && (sel.kind === "waypoint" || sel.kind === "obstacle")) {
      const actions = htmlEl("div", {class: "actions"}, box);
      const del = htmlEl("button", {id: "delete-selected", class: "danger"}, actions, "Delete");
      del.addEventListener("click", () => (sel.kind === "waypoint" ? deleteWaypoint : deleteObstacle)(sel.index));
    }
    if (!readOnly && sel.kind === "keepin-vertex") {
      const actions = htmlEl("div", {class: "actions"}, box);
      const add = htmlEl("button", {id: "add-vertex", title: "a corner half-way to the next one"}, actions,
                         "+ corner after it");
      add.addEventListener("click", () => addKeepInVertex(sel.index));
      const del = htmlEl("button", {id: "delete-selected", class: "danger"}, actions, "Delete");
      del.disabled = problem().keep_in.polygon.length <= 3;       // a polygon keeps three corners
      del.addEventListener("click", () => deleteKeepInVertex(sel.index));
    }
  }

  /** Inserts a keep-in corner half-way between corner i and the next (the polygon stays convex). */
  function addKeepInVertex(i) {
    const poly = problem().keep_in.polygon, a = poly[i], b = poly[(i + 1) % poly.length];
    poly.splice(i + 1, 0, [round3((a[0] + b[0]) / 2), round3((a[1] + b[1]) / 2)]);
    state.selection = {kind: "keepin-vertex", index: i + 1};
    problemChanged({structure: true});
  }

  function deleteKeepInVertex(i) {
    const poly = problem().keep_in.polygon;
    if (poly.length <= 3) return;
    poly.splice(i, 1);
    state.selection = null;
    problemChanged({structure: true});
  }

  /** The plan's arrival time at a waypoint or the goal, if known. */
  function arrivalTime(kind, index) {
    const p = currentPlan();
    if (!p) return null;
    if (kind === "goal") return planDuration();
    const wt = p.waypoint_times_s || [];
    return kind === "waypoint" && isNum(wt[index]) ? wt[index] : null;
  }

  /** One label + input row of the form. */
  function addFormRow(box, item, path, label, unit, type, readOnly) {
    const id = "f-" + path.replace(/\W/g, "-");
    const lab = htmlEl("label", {for: id}, box, label + " ");
    if (unit) htmlEl("span", {class: "unit"}, lab, `[${unit}]`);
    const isCheck = type === "bool" || type === "free";
    const input = htmlEl("input", {id, type: isCheck ? "checkbox" : "text", inputmode: isCheck ? null : "decimal",
                                   "data-path": path, "data-type": type}, box);
    input.disabled = readOnly;
    setInputValue(input, item);
    input.addEventListener(isCheck ? "change" : "input", () => applyFormInput(input));
  }

  /** The value of an item's path for the form. */
  function readPath(item, path, type) {
    const keys = path.split(".");
    if (type === "angle") return angleDeg(item, path);
    if (type === "free") return item.phi === "free";
    let v = item;
    for (const k of keys) v = v == null ? undefined : v[k];
    return v;
  }

  function setInputValue(input, item) {
    const {path, type} = input.dataset;
    const v = readPath(item, path, type);
    if (input.type === "checkbox") input.checked = !!v;
    else input.value = isNum(v) ? exactText(v) : "";
    if (path === "phi" && item.phi === "free") input.disabled = true;
    input.classList.remove("invalid");
  }

  /** Refreshes the form's values from the data (while dragging), leaving a focused input alone. */
  function refreshFormValues() {
    const sel = state.selection, item = sel ? itemOf(sel.kind, sel.index) : null;
    if (!item) return;
    for (const input of $("selection-form").querySelectorAll("input[data-path]")) {
      if (input !== document.activeElement) setInputValue(input, item);
    }
  }

  /** Parses a number input: {ok, value} with value null when empty. */
  function parseNumber(text) {
    const s = String(text).trim();
    if (s === "") return {ok: true, value: null};
    const v = Number(s);
    return {ok: Number.isFinite(v), value: v};
  }

  /** Writes one form input into the problem data and plans (debounced). */
  function applyFormInput(input) {
    const sel = state.selection, item = sel ? itemOf(sel.kind, sel.index) : null;
    if (!item || state.mode !== "server") return;
    const {path, type} = input.dataset;
    if (type === "bool") {
      if (input.checked) item[path] = true; else delete item[path];
    } else if (type === "free") {
      if (input.checked) { item.phi = "free"; delete item.phi_deg; } else delete item.phi;
      renderForm();
    } else {
      const {ok, value} = parseNumber(input.value);
      if (!ok || (value === null && type === "req")) { input.classList.add("invalid"); return; }
      input.classList.remove("invalid");
      if (type === "angle") setAngleDeg(item, path, value);
      else if (type === "vec") writeVectorComponent(item, path, value);
      else writePath(item, path, value);
    }
    problemChanged();
  }

  /** Writes a (possibly nested "a.b") key; null deletes it. */
  function writePath(item, path, value) {
    const keys = path.split(".");
    let obj = item;
    for (const k of keys.slice(0, -1)) obj = obj[k];
    const last = keys[keys.length - 1];
    if (value === null) delete obj[last]; else obj[last] = value;
  }

  /** Writes a component of velocity/acceleration {x, y}: an emptied component is 0 while the other
   *  is given; both empty remove the vector. */
  function writeVectorComponent(item, path, value) {
    const [vec, comp] = path.split(".");
    const other = comp === "x" ? "y" : "x";
    const cur = item[vec] || {};
    if (value === null && !isNum(cur[other])) { delete item[vec]; return; }
    if (value === null && cur[other] === 0) { delete item[vec]; return; }
    item[vec] = {x: 0, y: 0, ...cur, [comp]: value === null ? 0 : value};
  }

  /** A polygon obstacle's vertices as "x, y" lines (applied when the text is a valid list). */
  function addPolygonEditor(box, item, readOnly) {
    htmlEl("div", {class: "note"}, box, "vertices [m], one \"x, y\" per line:");
    const ta = htmlEl("textarea", {id: "f-polygon", spellcheck: "false"}, box);
    ta.value = item.polygon.map(([x, y]) => `${exactText(x)}, ${exactText(y)}`).join("\n");
    ta.disabled = readOnly;
    ta.addEventListener("change", () => {
      const rows = ta.value.split("\n").map((l) => l.trim()).filter(Boolean)
        .map((l) => l.split(/[\s,;]+/).map(Number));
      if (rows.length < 3 || rows.some((r) => r.length !== 2 || !r.every(Number.isFinite))) {
        ta.classList.add("invalid");
        return;
      }
      ta.classList.remove("invalid");
      item.polygon = rows;
      problemChanged();
    });
  }

  // ============================================================================ side panel: segment limits

  /** The table of problem_data.segments: index, max_speed, max_omega (point_at kept as is). */
  function renderSegments() {
    const body = $("segments-table").querySelector("tbody"), pd = problem();
    const readOnly = state.mode !== "server";
    body.replaceChildren();
    (pd.segments || []).forEach((seg, i) => {
      const tr = htmlEl("tr", {"data-index": i}, body);
      for (const key of ["index", "max_speed", "max_omega"]) {
        const td = htmlEl("td", {}, tr);
        const input = htmlEl("input", {type: "text", inputmode: "decimal", "data-key": key,
                                       title: key === "index" ? "0: start to waypoints[0], …, last: to the goal" : key}, td);
        input.value = isNum(seg[key]) ? exactText(seg[key]) : "";
        input.disabled = readOnly;
        input.addEventListener("input", () => applySegmentInput(seg, key, input));
      }
      for (const key of ["x", "y", "tolerance_deg"]) {      // point_at: the body x axis aims at (x, y)
        const td = htmlEl("td", {}, tr);
        const input = htmlEl("input", {type: "text", inputmode: "decimal", "data-key": `point_at.${key}`,
                                       title: `point_at.${key}: empty all three for none`}, td);
        input.value = seg.point_at && isNum(seg.point_at[key]) ? exactText(seg.point_at[key]) : "";
        input.disabled = readOnly;
        input.addEventListener("input", () => applyPointAtInput(seg, key, input, tr));
      }
      const td = htmlEl("td", {}, tr);
      if (!readOnly) {
        const del = htmlEl("button", {title: "delete this segment limit"}, td, "✕");
        del.addEventListener("click", () => {
          pd.segments.splice(i, 1);
          if (!pd.segments.length) delete pd.segments;
          problemChanged({structure: true});
        });
      }
    });
    const n = (pd.waypoints || []).length;
    $("add-segment").disabled = readOnly || !pd.start || (pd.segments || []).length > n;
  }

  function applySegmentInput(seg, key, input) {
    const {ok, value} = parseNumber(input.value);
    const isIndex = key === "index";
    if (!ok || (isIndex && (value === null || !Number.isInteger(value) || value < 0))) {
      input.classList.add("invalid");
      return;
    }
    input.classList.remove("invalid");
    if (value === null) delete seg[key]; else seg[key] = value;
    problemChanged();
  }

  /** A point_at entry of a segment: the three numbers together (x, y [m], tolerance [deg]), or none. */
  function applyPointAtInput(seg, key, input, row) {
    const {ok, value} = parseNumber(input.value);
    if (!ok) { input.classList.add("invalid"); return; }
    input.classList.remove("invalid");
    const p = {...(seg.point_at || {})};
    if (value === null) delete p[key]; else p[key] = value;
    const given = ["x", "y", "tolerance_deg"].filter((k) => isNum(p[k]));
    row.querySelectorAll("input[data-key^='point_at.']").forEach((el) => el.classList.toggle(
      "invalid", given.length > 0 && given.length < 3 && el.value.trim() === ""));
    if (given.length === 0) delete seg.point_at;
    else if (given.length === 3) seg.point_at = p;
    else return;                                   // wait for the other numbers
    problemChanged();
  }

  /** Adds a limit for the first segment without one (max_speed 1 m/s to start with). */
  function addSegment() {
    const pd = problem(), n = (pd.waypoints || []).length;
    const used = new Set((pd.segments || []).map((s) => s.index));
    let index = 0;
    while (used.has(index) && index <= n) index += 1;
    if (index > n) return;
    pd.segments = [...(pd.segments || []), {index, max_speed: 1.0}].sort((a, b) => a.index - b.index);
    problemChanged({structure: true});
  }

  // ============================================================================ side panel: plan facts

  function renderPlanInfo() {
    const box = $("plan-info"), s = state.status, plan = currentPlan(), sum = state.summary || {};
    box.replaceChildren();
    if (!s) { htmlEl("span", {class: "hint"}, box, "no plan yet"); return; }
    const table = htmlEl("table", {}, box);
    const row = (k, v, cls) => {
      const tr = htmlEl("tr", {}, table);
      htmlEl("td", {}, tr, k);
      htmlEl("td", {class: cls || null}, tr, v);
    };
    row("problem", state.problemName || "–");
    row("robot", (state.robot && state.robot.name) || state.robotName || "–");
    row("status", s.verified ? "verified" : "NOT verified", s.verified ? "ok" : "bad");
    if (!s.verified && s.reasons && s.reasons.length) row("reasons", s.reasons.join("; "), "bad");
    row("duration", `${fmt(s.duration_s, 3)} s`);
    if (isNum(s.baseline_s)) row(s.baseline_kind || "baseline", `${fmt(s.baseline_s, 3)} s`);
    if (isNum(s.baseline_s) && isNum(s.duration_s)) row("speedup", `${(s.baseline_s / s.duration_s).toFixed(3)}x`);
    row("solve time", `${fmt(s.solve_time_s, 3)} s (${s.source === "replan" ? "live re-plan" : "full solve"})`);
    if (isNum(sum.request_s) && s.source === "solve") row("request", `${fmt(sum.request_s, 3)} s`);
    if (plan && plan.clearance_m) row("min clearance", `${fmt(Math.min(...plan.clearance_m), 3)} m`);
    if (plan && plan.binding) {
      const on = Object.entries(plan.binding).filter(([, v]) => v).map(([k]) => k.replace("_", " "));
      row("binding", on.length ? on.join(", ") : "none");
    }
  }

  // ============================================================================ planning: full solves

  function cancelScheduledPlan() {
    if (state.plan.timer !== null) clearTimeout(state.plan.timer);
    state.plan.timer = null;
    renderBusy();
  }

  /** A full plan after PLAN_DEBOUNCE_MS without further edits. */
  function schedulePlan() {
    if (state.mode !== "server") return;
    cancelScheduledPlan();
    state.plan.timer = setTimeout(() => { state.plan.timer = null; requestFullPlan(); }, PLAN_DEBOUNCE_MS);
    renderBusy();
  }

  /** POST /api/plan?view=true with the problem now; one request at a time (a newer edit while one
   *  is out queues one more); a reply is drawn only if no edit happened since it was sent. */
  async function requestFullPlan() {
    const p = state.plan;
    if (state.mode !== "server" || !state.problemData) return;
    cancelScheduledPlan();
    if (p.inFlight) { p.pending = true; renderBusy(); return; }
    p.inFlight = true;
    p.pending = false;
    const seq = state.editSeq;
    p.requestedSeq = seq;
    renderBusy();
    try {
      const resp = await request("POST", "/api/plan?view=true", planBody());
      if (seq === state.editSeq) drawFullPlan(resp, seq);
    } catch (err) {
      if (seq === state.editSeq) showMessage(err.message, "error");
    } finally {
      p.inFlight = false;
      if (p.pending && !state.drag) requestFullPlan();
      else { p.pending = false; renderBusy(); }
    }
  }

  function drawFullPlan(resp, seq) {
    const {view, ...summary} = resp;
    state.summary = summary;
    state.view = view || null;
    state.drawnSeq = seq;
    state.status = statusFromSummary(resp);
    showMessage("");
    planDrawn();
  }

  /** After a new plan: status, field, plots, panel and the playback time. */
  function planDrawn() {
    state.planId += 1;
    if (state.view && state.view.robot) state.robot = state.view.robot;
    renderStatus();
    renderScene();
    renderPlots();
    renderPlanInfo();
    refreshFormValues();
    setTime(Math.min(state.t_s, planDuration()));
    api.ready = true;
  }

  // ============================================================================ planning: live re-plans over the WebSocket

  /** Opens the live socket (server mode); reconnects on the next drag after a close. */
  function liveConnect() {
    const live = state.live;
    if (state.mode !== "server" || live.socket || live.failures >= 3 || !window.WebSocket) return;
    const url = `${location.protocol === "https:" ? "wss:" : "ws:"}//${location.host}/api/live`;
    let ws;
    try { ws = new WebSocket(url); } catch (err) { live.failures += 1; return; }
    live.socket = ws;
    let opened = false;
    ws.onopen = () => { opened = true; live.open = true; live.failures = 0; liveSend(); };
    ws.onmessage = (ev) => onLiveReply(ev.data);
    ws.onclose = () => {
      live.socket = null;
      live.open = false;
      clearTimeout(live.timer);
      live.inFlight = null;
      if (!opened && ++live.failures >= 3) showMessage("live re-planning is unavailable (no WebSocket)", "info");
      renderBusy();
    };
  }

  /** Called on each drag step: sends the newest problem if nothing is in flight. */
  function liveRequest() {
    if (state.mode !== "server") return;
    if (!state.live.socket) liveConnect();
    liveSend();
  }

  /** Sends the problem now, at most one message in flight, only while dragging and only if it
   *  changed since the last one sent (intermediate states are dropped). */
  function liveSend() {
    const live = state.live;
    if (!state.drag || !live.open || live.inFlight !== null || live.sentSeq === state.editSeq) return;
    const id = live.nextId++;
    live.inFlight = {id, seq: state.editSeq};
    live.sentSeq = state.editSeq;
    live.socket.send(JSON.stringify({id, ...planBody()}));
    live.timer = setTimeout(() => { live.inFlight = null; renderBusy(); liveSend(); }, LIVE_TIMEOUT_MS);
    renderBusy();
  }

  /** A live reply: drawn unless a full plan was asked for since; then the newest state is sent. */
  function onLiveReply(text) {
    const live = state.live;
    let msg;
    try { msg = JSON.parse(text); } catch (err) { return; }
    const sent = live.inFlight;
    if (!sent || msg.id !== sent.id) return;            // a late reply to a timed-out request
    clearTimeout(live.timer);
    live.inFlight = null;
    const status = msg.status || {};
    api.liveReplies.push({t_ms: performance.now(), id: msg.id, ok: !!msg.ok, verified: !!(msg.ok && status.verified),
                          solve_time_s: msg.ok && isNum(status.solve_time_s) ? status.solve_time_s : null});
    if (!msg.ok) {
      showMessage(msg.reason || "the live re-plan failed", "info");
    } else if (msg.view && sent.seq > state.drawnSeq && sent.seq > state.plan.requestedSeq) {
      const base = baselineOf(msg.view);
      state.view = msg.view;
      state.drawnSeq = sent.seq;
      state.status = {
        verified: !!status.verified, reasons: status.reasons || [], duration_s: status.duration_s,
        solve_time_s: status.solve_time_s, source: "replan",
        baseline_s: isNum(base.duration_s) ? base.duration_s : state.status && state.status.baseline_s,
        baseline_kind: base.kind || (state.status && state.status.baseline_kind),
      };
      showMessage("");
      planDrawn();
    }
    liveSend();
    renderBusy();
  }

  // ============================================================================ plots

  /** A small time plot in SVG: lines, constant or time-varying limits, shaded binding bands,
   *  waypoint times and a time cursor; a click (or drag) sets the playback time. */
  class TimePlot {
    constructor(parent, id, title, yLabel) {
      this.root = htmlEl("div", {class: "plot", id}, parent);
      this.heading = htmlEl("h3", {}, this.root);
      this.title = title;
      this.yLabel = yLabel;
      this.legend = htmlEl("div", {class: "plot-legend"}, this.root);
      this.svg = svgEl("svg", {}, this.root);
      this.margin = {l: 58, r: 12, t: 8, b: 34};
      this.tMax = 0;
      this.cursor = null;
      let pressed = false;
      const seek = (ev) => {
        if (this.tMax <= 0) return;
        const r = this.svg.getBoundingClientRect();
        const u = (ev.clientX - r.left - this.margin.l) / Math.max(1, r.width - this.margin.l - this.margin.r);
        setTime(clamp(u, 0, 1) * this.tMax);
      };
      this.svg.addEventListener("pointerdown", (ev) => { pressed = true; this.svg.setPointerCapture(ev.pointerId); seek(ev); });
      this.svg.addEventListener("pointermove", (ev) => { if (pressed) seek(ev); });
      this.svg.addEventListener("pointerup", () => { pressed = false; });
    }

    /** Draws the plot. spec: {t, lines: [{y, color, dash, label}], limits: [{y (array or number),
     *  color, label}], bands: [[t0, t1]], binds, waypointTimes, tMax}; null spec: "no plan". */
    draw(spec) {
      const svg = this.svg;
      svg.replaceChildren();
      this.legend.replaceChildren();
      const w = Math.max(200, this.root.clientWidth - 12), h = 190, m = this.margin;
      svg.setAttribute("viewBox", `0 0 ${w} ${h}`);
      this.w = w; this.h = h;
      this.heading.replaceChildren(document.createTextNode(this.title));
      this.root.dataset.binds = String(!!(spec && spec.binds));
      if (!spec) {
        this.tMax = 0;
        svgEl("text", {x: w / 2, y: h / 2, "text-anchor": "middle", class: "empty"}, svg).textContent = "no plan";
        return;
      }
      if (spec.binds) htmlEl("span", {class: "binds"}, this.heading, "binds");
      this.tMax = spec.tMax;
      const t = spec.t, all = [];
      for (const l of spec.lines) all.push(...l.y.filter(isNum));
      for (const l of spec.limits || []) all.push(...(Array.isArray(l.y) ? l.y : [l.y]).filter(isNum));
      let lo = Math.min(...all), hi = Math.max(...all);
      if (!all.length) { lo = 0; hi = 1; }
      if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
      const pad = 0.06 * (hi - lo);
      lo -= pad; hi += pad;
      const X = (tt) => m.l + (tt / Math.max(spec.tMax, 1e-9)) * (w - m.l - m.r);
      const Y = (v) => m.t + (1 - (v - lo) / (hi - lo)) * (h - m.t - m.b);
      this.X = X;
      this.drawAxes(X, Y, lo, hi, spec.tMax);
      for (const [t0, t1] of spec.bands || []) {
        const x0 = X(t0), x1 = X(t1);
        svgEl("rect", {x: Math.min(x0, x1 - 2), y: m.t, width: Math.max(2, x1 - x0), height: h - m.t - m.b, class: "band"}, svg);
      }
      for (const wt of spec.waypointTimes || []) {
        if (isNum(wt)) svgEl("line", {x1: X(wt), x2: X(wt), y1: m.t, y2: h - m.b, class: "wp-line"}, svg);
      }
      for (const l of spec.limits || []) {
        const ys = Array.isArray(l.y) ? l.y : t.map(() => l.y);
        svgEl("path", {d: linePath(t, ys, X, Y), fill: "none", stroke: l.color || "#c81e1e", "stroke-width": 1.3,
                       "stroke-dasharray": "5 3"}, svg);
      }
      for (const l of spec.lines) {
        svgEl("path", {d: linePath(t, l.y, X, Y), fill: "none", stroke: l.color, "stroke-width": 1.6,
                       "stroke-dasharray": l.dash || null}, svg);
      }
      for (const item of spec.legend || []) {
        const s = htmlEl("span", {}, this.legend);
        const key = htmlEl("i", {}, s);
        key.style.borderTopColor = item.color;
        if (item.dash) key.style.borderTopStyle = "dashed";
        s.appendChild(document.createTextNode(item.label));
      }
      this.cursor = svgEl("line", {y1: m.t, y2: h - m.b, class: "cursor"}, svg);
      this.setCursor(state.t_s);
    }

    /** Axes with round ticks and the labels "t [s]" and yLabel. */
    drawAxes(X, Y, lo, hi, tMax) {
      const svg = this.svg, m = this.margin, w = this.w, h = this.h;
      const ax = svgEl("g", {class: "axis"}, svg);
      for (const v of niceTicks(lo, hi, 5)) {
        svgEl("line", {x1: m.l, x2: w - m.r, y1: Y(v), y2: Y(v), class: "gridline"}, ax);
        svgEl("text", {x: m.l - 5, y: Y(v) + 4, "text-anchor": "end"}, ax).textContent = tickText(v);
      }
      for (const v of niceTicks(0, tMax, 8)) {
        svgEl("line", {x1: X(v), x2: X(v), y1: h - m.b, y2: h - m.b + 4}, ax);
        svgEl("text", {x: X(v), y: h - m.b + 16, "text-anchor": "middle"}, ax).textContent = tickText(v);
      }
      svgEl("path", {d: `M${m.l},${m.t}V${h - m.b}H${w - m.r}`, fill: "none"}, ax);
      svgEl("text", {x: w - m.r, y: h - 3, "text-anchor": "end", class: "axis-label"}, svg).textContent = "t [s]";
      svgEl("text", {x: 12, y: (m.t + h - m.b) / 2, "text-anchor": "middle", class: "axis-label",
                     transform: `rotate(-90 12 ${(m.t + h - m.b) / 2})`}, svg).textContent = this.yLabel;
    }

    setCursor(t) {
      if (!this.cursor || !this.X) return;
      const x = this.X(clamp(t, 0, this.tMax));
      this.cursor.setAttribute("x1", x);
      this.cursor.setAttribute("x2", x);
    }

    show(on) { this.root.hidden = !on; }
  }

  /** An SVG path through (t, y) with gaps at non-finite values. */
  function linePath(t, ys, X, Y) {
    let d = "", pen = false;
    for (let k = 0; k < t.length; k++) {
      if (!isNum(ys[k])) { pen = false; continue; }
      d += `${pen ? "L" : "M"}${X(t[k]).toFixed(1)},${Y(ys[k]).toFixed(1)}`;
      pen = true;
    }
    return d;
  }

  /** About `count` round tick values in [lo, hi]. */
  function niceTicks(lo, hi, count) {
    const span = hi - lo;
    if (!(span > 0)) return [lo];
    const raw = span / count, mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((f) => f * mag).find((s) => s >= raw) || 10 * mag;
    const out = [];
    for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
    return out;
  }

  const tickText = (v) => String(Number(v.toPrecision(6)));

  /** Time ranges [t0, t1] where flags[k] holds (a lone sample spans half its neighbours). */
  function flagRuns(t, flags) {
    const runs = [];
    let k = 0;
    while (k < t.length) {
      if (!flags[k]) { k++; continue; }
      const a = k;
      while (k + 1 < t.length && flags[k + 1]) k++;
      runs.push([a > 0 ? (t[a - 1] + t[a]) / 2 : t[a], k + 1 < t.length ? (t[k] + t[k + 1]) / 2 : t[k]]);
      k++;
    }
    return runs;
  }

  const column = (rows, j) => rows.map((r) => (r ? r[j] : NaN));
  const wheelCount = (p) => (p.voltages_V && p.voltages_V[0] ? p.voltages_V[0].length : 0);

  const plots = [];
  const plotById = {};

  function initPlots() {
    const box = $("plots");
    const defs = [
      ["plot-speed", "speed and its Velocity Cone limit", "v [m/s]"],
      ["plot-voltage", "wheel voltages", "E [V]"],
      ["plot-traction", "traction used |T_i| / (μ N_i)", "ratio [–]"],
      ["plot-wheel-speed", "wheel speeds", "ω_i [rad/s]"],
      ["plot-clearance", "clearance to obstacles and keep-in edge", "clearance [m]"],
    ];
    for (const [id, title, yLabel] of defs) {
      const p = new TimePlot(box, id, title, yLabel);
      plots.push(p);
      plotById[id] = p;
    }
  }

  /** Draws all plots from the current plan. */
  function renderPlots() {
    const p = currentPlan();
    if (!p || !p.t_s || p.t_s.length < 2) {
      plots.forEach((pl) => { pl.show(pl !== plotById["plot-clearance"]); pl.draw(null); });
      return;
    }
    const t = p.t_s, tMax = planDuration(), wt = p.waypoint_times_s || [], bind = p.binding || {};
    const N = wheelCount(p), wheels = [...Array(N).keys()];
    const common = {t, tMax, waypointTimes: wt};
    const wheelLegend = wheels.map((j) => ({color: wheelColour(j), label: `wheel ${j + 1}`}));
    const anyRow = (rows, test) => rows.map((r) => (r || []).some(test));

    // (a) speed against the Velocity Cone's limit
    const spd = p.speed_m_s || [], lim = p.speed_limit_m_s || [];
    const spdFlags = spd.map((v, k) => isNum(lim[k]) && lim[k] > 0 && v >= BIND_FRACTION * lim[k]);
    plotById["plot-speed"].draw({...common, lines: [{y: spd, color: "#1f4fa8"}],
      limits: [{y: lim, color: "#c81e1e"}], bands: flagRuns(t, spdFlags),
      binds: !!bind.speed || spdFlags.some(Boolean),
      legend: [{color: "#1f4fa8", label: "speed"}, {color: "#c81e1e", label: "limit", dash: true}]});

    // (b) wheel voltages within +- the supply
    const V = p.voltages_V || [], Vlim = p.voltage_limit_V || [];
    const vFlags = V.map((r, k) => (r || []).some((v) => isNum(Vlim[k]) && Math.abs(v) >= BIND_FRACTION * Vlim[k]));
    plotById["plot-voltage"].draw({...common, lines: wheels.map((j) => ({y: column(V, j), color: wheelColour(j)})),
      limits: [{y: Vlim}, {y: Vlim.map((v) => -v)}], bands: flagRuns(t, vFlags),
      binds: !!bind.voltage || vFlags.some(Boolean), legend: [...wheelLegend, {color: "#c81e1e", label: "± limit", dash: true}]});

    // (c) traction used: |T_i| / (mu N_i) against 1
    const T = p.traction_N || [], Tlim = p.traction_limit_N || [];
    const ratio = T.map((r, k) => (r || []).map((v, j) => {
      const l = Tlim[k] ? Tlim[k][j] : NaN;
      return isNum(l) && l > 0 ? Math.abs(v) / l : NaN;
    }));
    const tFlags = anyRow(ratio, (v) => v >= BIND_FRACTION);
    plotById["plot-traction"].draw({...common, lines: wheels.map((j) => ({y: column(ratio, j), color: wheelColour(j)})),
      limits: [{y: 1}], bands: flagRuns(t, tFlags), binds: !!bind.traction || tFlags.some(Boolean),
      legend: [...wheelLegend, {color: "#c81e1e", label: "μ N_i (1)", dash: true}]});

    // (d) wheel speeds within +- the limit
    const W = p.wheel_speeds_rad_s || [], Wlim = p.wheel_speed_limit_rad_s;
    const wFlags = anyRow(W, (v) => isNum(Wlim) && Math.abs(v) >= BIND_FRACTION * Wlim);
    plotById["plot-wheel-speed"].draw({...common, lines: wheels.map((j) => ({y: column(W, j), color: wheelColour(j)})),
      limits: isNum(Wlim) ? [{y: Wlim}, {y: -Wlim}] : [], bands: flagRuns(t, wFlags),
      binds: !!bind.wheel_speed || wFlags.some(Boolean),
      legend: [...wheelLegend, {color: "#c81e1e", label: "± limit", dash: true}]});

    // (e) clearance against 0 (omitted without obstacles or keep-in)
    const clearancePlot = plotById["plot-clearance"];
    clearancePlot.show(!!p.clearance_m);
    if (p.clearance_m) {
      const cFlags = p.clearance_m.map((c) => isNum(c) && c <= CLEARANCE_BIND_M);
      clearancePlot.draw({...common, lines: [{y: p.clearance_m, color: "#2f7d4f"}], limits: [{y: 0}],
        bands: flagRuns(t, cFlags), binds: cFlags.some(Boolean),
        legend: [{color: "#2f7d4f", label: "clearance"}, {color: "#c81e1e", label: "0", dash: true}]});
    }
  }

  // ============================================================================ files in and out

  /** GET /api/files: fills #problem-select. */
  async function loadFileList() {
    const files = await request("GET", "/api/files");
    state.files = {robots: files.robots || [], problems: files.problems || []};
    const sel = $("problem-select");
    sel.replaceChildren();
    for (const f of state.files.problems) htmlEl("option", {value: f.path}, sel, f.name);
    return files.initial || {};
  }

  /** Shows the problem now edited in #problem-select (an extra entry for a file from disk). */
  function syncProblemSelect() {
    const sel = $("problem-select");
    sel.querySelectorAll("option[data-opened]").forEach((o) => o.remove());
    if (state.problemPath && state.files.problems.some((f) => f.path === state.problemPath)) {
      sel.value = state.problemPath;
    } else {
      const o = htmlEl("option", {value: "", "data-opened": "true"}, sel, `${state.problemName} (opened)`);
      sel.value = o.value;
    }
  }

  /** Loads a shipped file (GET /api/file): a problem with its robot (or robotPath's instead), or a
   *  robot for the current problem; then parses and plans. */
  async function loadShippedFile(path, robotPath) {
    const f = await request("GET", "/api/file?path=" + encodeURIComponent(path));
    if (f.kind === "robot") {
      await parseAndPlan({robotText: f.text, robotName: baseName(f.path), problemText: JSON.stringify(state.problemData),
                          problemName: state.problemName, problemPath: state.problemPath, fit: false});
      return;
    }
    let robotText = f.robot_text, robotName = baseName(f.robot_path);
    if (robotPath && robotPath !== f.robot_path) {
      const r = await request("GET", "/api/file?path=" + encodeURIComponent(robotPath));
      robotText = r.text;
      robotName = baseName(r.path);
    }
    await parseAndPlan({robotText, robotName, problemText: f.text, problemName: baseName(f.path), problemPath: f.path, fit: true});
  }

  /** POST /api/parse, then takes the problem and the robot in and plans them. */
  async function parseAndPlan({robotText, robotName, problemText, problemName, problemPath, fit}) {
    showMessage("");
    const resp = await request("POST", "/api/parse", {robot: robotText, problem: problemText,
                                                     robot_name: robotName, problem_name: problemName});
    const newProblem = fit;
    state.robotText = robotText;
    state.robotName = resp.robot_name || robotName;
    state.problemName = resp.problem_name || problemName;
    state.problemPath = problemPath || null;
    state.problemData = resp.problem_data;
    state.robot = resp.robot;
    if (newProblem) {
      pause();
      state.view = null;
      state.status = null;
      state.selection = null;
      state.t_s = 0;
    }
    state.editSeq += 1;
    renderTitle();
    syncProblemSelect();
    renderForm();
    renderSegments();
    renderStatus();
    if (newProblem) { renderPlots(); renderPlanInfo(); fitView(); } else renderScene();
    setTime(state.t_s);
    requestFullPlan();
  }

  function renderTitle() {
    const robotName = (state.robot && state.robot.name) || state.robotName;
    $("title").textContent = `${state.problemName}${robotName ? " · " + robotName : ""}`;
    document.title = `omniplan: ${state.problemName}`;
  }

  /** Reads a chosen file as text (FileReader). */
  function readFileText(file) {
    return new Promise((resolve, reject) => {
      const reader = new FileReader();
      reader.onload = () => resolve(String(reader.result));
      reader.onerror = () => reject(new ApiError(`cannot read ${file.name}`));
      reader.readAsText(file);
    });
  }

  /** #open-problem: a problem from disk, planned with the current robot. */
  async function openProblemFile(file) {
    const text = await readFileText(file);
    await parseAndPlan({robotText: state.robotText, robotName: state.robotName, problemText: text,
                        problemName: file.name, problemPath: null, fit: true});
  }

  /** #open-robot: a robot from disk for the current problem. */
  async function openRobotFile(file) {
    const text = await readFileText(file);
    await parseAndPlan({robotText: text, robotName: file.name, problemText: JSON.stringify(state.problemData),
                        problemName: state.problemName, problemPath: state.problemPath, fit: false});
  }

  /** POST /api/yaml: the edited problem as YAML text. */
  async function fetchProblemYaml() {
    if (state.mode !== "server") throw new ApiError("no server in report mode");
    const resp = await request("POST", "/api/yaml", {problem_data: state.problemData});
    return resp.yaml;
  }

  /** #save: the problem as YAML, downloaded under the problem's file name. */
  async function saveProblem() {
    const text = await fetchProblemYaml();
    api.lastSavedYaml = text;
    const stem = (state.problemName || problem().name || "problem").replace(/\.(ya?ml|json)$/i, "");
    saveBlob(new Blob([text], {type: "application/x-yaml"}), `${stem}.yaml`);
  }

  /** #download-csv / -json / -bag: POST /api/export; in report mode JSON is the saved summary. */
  async function exportPlan(format) {
    if (state.mode !== "server") {
      if (format === "json") {
        saveBlob(new Blob([JSON.stringify(state.summary, null, 2)], {type: "application/json"}), "summary.json");
      }
      return;
    }
    const resp = await request("POST", "/api/export?format=" + format, planBody(), true);
    saveBlob(await resp.blob(), dispositionName(resp, DEFAULT_FILENAMES[format]));
  }

  /** Runs an async UI action, showing any failure in the status bar (the page never crashes). */
  function guarded(action) {
    return async (...args) => {
      try { await action(...args); } catch (err) {
        showMessage(err && err.message ? err.message : String(err), "error");
        if (!(err instanceof ApiError)) console.warn(err);
      }
    };
  }

  function initControls() {
    $("play").addEventListener("click", play);
    $("pause").addEventListener("click", pause);
    $("scrub").addEventListener("input", (ev) => { pause(); setTime(Number(ev.target.value)); });
    $("fit").addEventListener("click", fitView);
    $("add-waypoint").addEventListener("click", addWaypoint);
    $("add-circle").addEventListener("click", addCircleObstacle);
    $("add-polygon").addEventListener("click", addSquareObstacle);
    $("add-segment").addEventListener("click", addSegment);
    $("problem-select").addEventListener("change", guarded(async (ev) => {
      if (ev.target.value) await loadShippedFile(ev.target.value);
    }));
    const onFile = (handler) => guarded(async (ev) => {
      const file = ev.target.files && ev.target.files[0];
      ev.target.value = "";
      if (file) await handler(file);
    });
    $("open-problem").addEventListener("change", onFile(openProblemFile));
    $("open-robot").addEventListener("change", onFile(openRobotFile));
    $("save").addEventListener("click", guarded(saveProblem));
    $("download-csv").addEventListener("click", guarded(() => exportPlan("csv")));
    $("download-json").addEventListener("click", guarded(() => exportPlan("json")));
    $("download-bag").addEventListener("click", guarded(() => exportPlan("bag")));
    let resizeTimer = null;
    window.addEventListener("resize", () => {
      clearTimeout(resizeTimer);
      resizeTimer = setTimeout(() => { renderScene(); renderPlots(); }, 100);
    });
  }

  // ============================================================================ start

  /** Server mode: the file list, then the initial problem (or the first), then its plan. */
  async function startServer() {
    const initial = await loadFileList();
    const path = initial.problem || (state.files.problems[0] && state.files.problems[0].path);
    liveConnect();
    if (!path) { showMessage("no problem files to open", "info"); return; }
    await loadShippedFile(path, initial.robot || null);
  }

  /** Report mode: the saved problem, robot, summary and view; no network. */
  function startReport() {
    document.body.classList.add("report");
    state.problemData = REPORT.problem_data || {};
    state.problemName = REPORT.problem_name || (REPORT.problem_data && REPORT.problem_data.name) || "";
    state.robotName = REPORT.robot_name || "";
    state.summary = REPORT.summary || null;
    state.view = REPORT.view || null;
    state.robot = (state.view && state.view.robot) || null;
    state.status = statusFromSummary({...(state.summary || {}), view: state.view});
    renderTitle();
    renderForm();
    renderSegments();
    fitView();
    planDrawn();
  }

  function start() {
    initField();
    initFieldInput();
    initPlots();
    initControls();
    renderStatus();
    renderPlots();
    renderPlanInfo();
    if (state.mode === "report") guarded(async () => startReport())();
    else guarded(startServer)();
  }

  start();
})();
