/* omniplan serve, the page: plots.js, the plots against the limits under the field (#plots).
 *
 * Holds: TimePlot (a small SVG time plot: lines, limits, shaded binding bands, waypoint times, a
 * time cursor; a click or drag on it sets the playback time) and the plots' layout and contents:
 * #plot-speed, #plot-voltage, #plot-traction, #plot-wheel-speed, #plot-clearance (each with
 * data-binds).
 * Needs: Omniplan.dom, Omniplan.problem (planOf, planDuration). Adds: Omniplan.plots =
 * {TimePlot, create(state, hooks)}; it reads state.view and state.t_s; hooks (app.js): setTime(t).
 * create returns {init, render, setCursor(t)}.
 */
(function (O) {
  "use strict";

  const {$, isNum, clamp, svgEl, htmlEl, wheelColour} = O.dom;
  const {planOf, planDuration} = O.problem;

  const BIND_FRACTION = 0.99;          // a sample within 1 % of its limit binds
  const CLEARANCE_BIND_M = 0.005;      // a clearance this close to 0 binds (the obstacle constraint is active)

  /** A small time plot in SVG: lines, constant or time-varying limits, shaded binding bands,
   *  waypoint times and a time cursor; a click (or drag) sets the playback time.
   *  time: {get() (the playback time [s]), set(t) (sets it)}. */
  class TimePlot {
    constructor(parent, id, title, yLabel, time) {
      this.root = htmlEl("div", {class: "plot", id}, parent);
      this.heading = htmlEl("h3", {}, this.root);
      this.title = title;
      this.yLabel = yLabel;
      this.time = time;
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
        this.time.set(clamp(u, 0, 1) * this.tMax);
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
        svgEl("rect", {x: Math.min(x0, x1 - 2), y: m.t, width: Math.max(2, x1 - x0), height: h - m.t - m.b,
                       class: "band"}, svg);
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
      this.setCursor(this.time.get());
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

  function create(state, hooks) {
    const plots = [];
    const plotById = {};
    const time = {get: () => state.t_s, set: (t) => hooks.setTime(t)};

    /** Creates the plots once, in #plots. */
    function init() {
      const box = $("plots");
      const defs = [
        ["plot-speed", "speed and its Velocity Cone limit", "v [m/s]"],
        ["plot-voltage", "wheel voltages", "E [V]"],
        ["plot-traction", "traction used |T_i| / (μ N_i)", "ratio [–]"],
        ["plot-wheel-speed", "wheel speeds", "ω_i [rad/s]"],
        ["plot-clearance", "clearance to obstacles and keep-in edge", "clearance [m]"],
      ];
      for (const [id, title, yLabel] of defs) {
        const p = new TimePlot(box, id, title, yLabel, time);
        plots.push(p);
        plotById[id] = p;
      }
    }

    /** Draws all plots from the current plan. */
    function render() {
      const p = planOf(state.view);
      if (!p || !p.t_s || p.t_s.length < 2) {
        plots.forEach((pl) => { pl.show(pl !== plotById["plot-clearance"]); pl.draw(null); });
        return;
      }
      const t = p.t_s, tMax = planDuration(p), wt = p.waypoint_times_s || [], bind = p.binding || {};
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
        binds: !!bind.voltage || vFlags.some(Boolean),
        legend: [...wheelLegend, {color: "#c81e1e", label: "± limit", dash: true}]});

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

    const setCursor = (t) => plots.forEach((p) => p.setCursor(t));

    return {init, render, setCursor};
  }

  O.plots = {TimePlot, create};
})(window.Omniplan = window.Omniplan || {});
