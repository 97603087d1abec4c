/* omniplan serve, the page: app.js, the application: its state, the planning flow, playback and
 * start-up (load it last: it starts the page).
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
 * All mutable state lives in the one `state` object, created here and passed to the parts that
 * draw it (Omniplan.status, .field, .plots, .panel, .files: each create(state, hooks), the hooks
 * being this file's functions); `window.omniplan` exposes it for tests.
 * Needs: every other script (dom, api, problem, status, field, plots, panel, files). Adds nothing to
 * Omniplan; sets window.omniplan.
 */
(function (O) {
  "use strict";

  const {$, isNum, clamp} = O.dom;
  const P = O.problem;
  const REPORT = window.OMNIPLAN_REPORT || null;
  const PLAN_DEBOUNCE_MS = 300;        // form edits -> one full plan after this quiet time
  const FINAL_LIVE_WAIT_MS = 400;      // a released drag's full solve waits at most this for its last live re-plan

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
    finalLiveSeq: -1,         // the editSeq of a released drag: one last live re-plan of where it ended
    finalLiveTimer: null,     // the full solve's fallback timer while that last live re-plan is awaited
    planId: 0,                // incremented each time a plan is drawn
    plan: {inFlight: false, pending: false, timer: null, requestedSeq: -1},
    live: {socket: null, open: false, inFlight: null, sentSeq: -1, nextId: 1, timer: null, failures: 0},
    drag: null,               // the pointer gesture in progress on the field
  };

  // The interface for tests (and the browser console).
  const testApi = {
    state,
    problemData: () => state.problemData,
    view: () => state.view,
    setTime: (t) => setTime(t),
    drawnIsCurrent: () => state.drawnSeq === state.editSeq,   // the plan on screen is of the problem now
    problemYaml: () => files.fetchProblemYaml(),
    liveReplies: [],
    ready: false,
    lastSavedYaml: null,
  };
  window.omniplan = testApi;

  // ============================================================================ the parts

  const status = O.status.create(state);
  const field = O.field.create(state, {
    select,
    dragStarted: () => cancelScheduledPlan(),
    itemMoved: () => {
      state.editSeq += 1;
      field.renderScene();
      panel.refreshFormValues();
      liveRequest();
    },
    itemReleased: () => releaseDrag(),
  });
  const plots = O.plots.create(state, {setTime});
  const panel = O.panel.create(state, {changed: (opts) => problemChanged(opts), edit});
  const files = O.files.create(state, {
    showMessage: status.showMessage, guarded: status.guarded, pause, loaded,
    saved: (text) => { testApi.lastSavedYaml = text; },
  });
  const live = O.api.liveChannel(state.live, {
    wanted: () => (state.drag || state.finalLiveSeq === state.editSeq ? state.editSeq : null),  // dragging, released
    body: () => O.api.planBody(state),
    onReply: onLiveReply,
    onBusy: () => status.renderBusy(),
    onUnavailable: () => status.showMessage("live re-planning is unavailable (no WebSocket)", "info"),
  });

  // ============================================================================ editing

  /** Marks the problem changed: redraws the field and plans it (debounced unless immediate). */
  function problemChanged({immediate = false, structure = false} = {}) {
    state.editSeq += 1;
    field.renderScene();
    if (structure) { panel.renderSegments(); panel.renderForm(); }
    if (immediate) requestFullPlan(); else schedulePlan();
  }

  /** Runs an edit of Omniplan.problem (fn(problemData, selection, ...args)) and, if it changed
   *  something, takes its selection and redraws the panel and the field, then plans. */
  function edit(fn, ...args) {
    const selection = fn(state.problemData || {}, state.selection, ...args);
    if (selection === undefined) return;
    state.selection = selection;
    problemChanged({structure: true});
  }

  function select(kind, index) {
    state.selection = kind ? {kind, index} : null;
    panel.renderForm();
    field.renderScene();
  }

  // ============================================================================ planning: full solves

  function cancelScheduledPlan() {
    if (state.plan.timer !== null) clearTimeout(state.plan.timer);
    state.plan.timer = null;
    status.renderBusy();
  }

  /** A full plan after PLAN_DEBOUNCE_MS without further edits. */
  function schedulePlan() {
    if (state.mode !== "server") return;
    cancelScheduledPlan();
    state.plan.timer = setTimeout(() => { state.plan.timer = null; requestFullPlan(); }, PLAN_DEBOUNCE_MS);
    status.renderBusy();
  }

  /** POST /api/plan?view=true with the problem now; one request at a time (a newer edit while one
   *  is out queues one more); a reply is drawn only if no edit happened since it was sent. */
  async function requestFullPlan() {
    const p = state.plan;
    if (state.mode !== "server" || !state.problemData) return;
    cancelScheduledPlan();
    if (p.inFlight) { p.pending = true; status.renderBusy(); return; }
    p.inFlight = true;
    p.pending = false;
    const seq = state.editSeq;
    p.requestedSeq = seq;
    status.renderBusy();
    try {
      const resp = await O.api.request("POST", "/api/plan?view=true", O.api.planBody(state));
      if (seq === state.editSeq) drawFullPlan(resp, seq);
    } catch (err) {
      if (seq === state.editSeq) status.showMessage(err.message, "error");
    } finally {
      p.inFlight = false;
      if (p.pending && !state.drag) requestFullPlan();
      else { p.pending = false; status.renderBusy(); }
    }
  }

  function drawFullPlan(resp, seq) {
    const {view, ...summary} = resp;
    state.summary = summary;
    state.view = view || null;
    state.drawnSeq = seq;
    state.status = O.status.fromSummary(resp);
    status.showMessage("");
    planDrawn();
  }

  /** After a new plan: status, field, plots, panel and the playback time. */
  function planDrawn() {
    state.planId += 1;
    if (state.view && state.view.robot) state.robot = state.view.robot;
    status.render();
    field.renderScene();
    plots.render();
    status.renderPlanInfo();
    panel.refreshFormValues();
    setTime(Math.min(state.t_s, P.planDuration(P.planOf(state.view))));
    testApi.ready = true;
  }

  // ============================================================================ planning: live re-plans over the WebSocket

  /** Called on each drag step: sends the newest problem if nothing is in flight. */
  function liveRequest() {
    if (state.mode !== "server") return;
    if (!state.live.socket) live.connect();
    live.send();
  }

  /** A released drag: the live re-plan of the final position first (tens of milliseconds: a verified
   *  plan of where the item was let go, on screen at once), then the full solve, asked for when that
   *  reply comes (or after FINAL_LIVE_WAIT_MS), so that the solver thread does it second. */
  function releaseDrag() {
    const lv = state.live;
    const answered = lv.sentSeq === state.editSeq && lv.inFlight === null;   // its re-plan is in already
    if (!lv.open || answered) { requestFullPlan(); return; }
    state.finalLiveSeq = state.editSeq;
    clearTimeout(state.finalLiveTimer);
    state.finalLiveTimer = setTimeout(() => requestFullPlan(), FINAL_LIVE_WAIT_MS);
    live.send();
  }

  /** A live reply (to the message in flight, sent): drawn unless a newer plan is drawn or a full plan
   *  was asked for a later edit (the full solve of the released position replaces it when it comes). */
  function onLiveReply(msg, sent) {
    const st = msg.status || {};
    if (sent.seq === state.finalLiveSeq && state.finalLiveTimer !== null) {   // the released position's
      clearTimeout(state.finalLiveTimer);
      state.finalLiveTimer = null;
      setTimeout(() => requestFullPlan(), 0);        // after this reply is drawn
    }
    testApi.liveReplies.push({t_ms: performance.now(), id: msg.id, ok: !!msg.ok, verified: !!(msg.ok && st.verified),
                              solve_time_s: msg.ok && isNum(st.solve_time_s) ? st.solve_time_s : null});
    if (!msg.ok) {
      status.showMessage(msg.reason || "the live re-plan failed", "info");
    } else if (msg.view && sent.seq > state.drawnSeq && sent.seq >= state.plan.requestedSeq) {
      const base = O.status.baselineOf(msg.view);
      state.view = msg.view;
      state.drawnSeq = sent.seq;
      state.status = {
        verified: !!st.verified, reasons: st.reasons || [], duration_s: st.duration_s,
        solve_time_s: st.solve_time_s, source: "replan",
        baseline_s: isNum(base.duration_s) ? base.duration_s : state.status && state.status.baseline_s,
        baseline_kind: base.kind || (state.status && state.status.baseline_kind),
      };
      status.showMessage("");
      planDrawn();
    }
  }

  // ============================================================================ playback

  /** Sets the playback time [s] (clamped to the plan): robot, moving obstacles, plot cursors. */
  function setTime(t) {
    const dur = P.planDuration(P.planOf(state.view));
    state.t_s = clamp(isNum(t) ? t : 0, 0, dur);
    const scrub = $("scrub");
    scrub.max = String(dur);
    scrub.value = String(state.t_s);
    $("time").textContent = `t = ${state.t_s.toFixed(2)} s`;
    field.showTime();
    plots.setCursor(state.t_s);
  }

  function play() {
    const dur = P.planDuration(P.planOf(state.view));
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
    const dur = P.planDuration(P.planOf(state.view));
    const t = state.t_s + dt;
    if (t >= dur) state.playing = false;
    setTime(Math.min(t, dur));
    if (state.playing) requestAnimationFrame(tick);
  }

  // ============================================================================ start

  /** A problem and robot taken in (Omniplan.files): everything redrawn, then its plan asked for. */
  function loaded(newProblem) {
    panel.renderForm();
    panel.renderSegments();
    status.render();
    if (newProblem) { plots.render(); status.renderPlanInfo(); field.fitView(); } else field.renderScene();
    setTime(state.t_s);
    requestFullPlan();
  }

  function initControls() {
    $("play").addEventListener("click", play);
    $("pause").addEventListener("click", pause);
    $("scrub").addEventListener("input", (ev) => { pause(); setTime(Number(ev.target.value)); });
    $("fit").addEventListener("click", () => field.fitView());
    $("add-waypoint").addEventListener("click", () => edit(P.addWaypoint));
    $("add-circle").addEventListener("click", () => edit(P.addCircleObstacle, field.viewCentre()));
    $("add-polygon").addEventListener("click", () => edit(P.addSquareObstacle, field.viewCentre()));
    $("add-segment").addEventListener("click", () => edit(P.addSegment));
    files.init();
    let resizeTimer = null;
    window.addEventListener("resize", () => {
      clearTimeout(resizeTimer);
      resizeTimer = setTimeout(() => { field.renderScene(); plots.render(); }, 100);
    });
  }

  /** Server mode: the file list, then the initial problem (or the first), then its plan. */
  async function startServer() {
    const initial = await files.loadFileList();
    const path = initial.problem || (state.files.problems[0] && state.files.problems[0].path);
    live.connect();
    if (!path) { status.showMessage("no problem files to open", "info"); return; }
    await files.loadShippedFile(path, initial.robot || null);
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
    state.status = O.status.fromSummary({...(state.summary || {}), view: state.view});
    files.renderTitle();
    panel.renderForm();
    panel.renderSegments();
    field.fitView();
    planDrawn();
  }

  function start() {
    field.init();
    plots.init();
    initControls();
    status.render();
    plots.render();
    status.renderPlanInfo();
    if (state.mode === "report") status.guarded(async () => startReport())();
    else status.guarded(startServer)();
  }

  start();
})(window.Omniplan = window.Omniplan || {});
