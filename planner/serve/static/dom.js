/* omniplan serve, the page: dom.js, the small helpers every other script uses.
 *
 * Holds: the namespace object window.Omniplan (created by whichever script runs first), element
 * makers (svgEl, htmlEl, $), number checks and formatting (isNum, clamp, round3, exactText, fmt),
 * the colour ramps (speed, wheels).
 * Needs: nothing. Adds: Omniplan.dom.
 *
 * The page is plain scripts, no build step and no ES modules (report.py inlines them, in this order,
 * into one file that opens from file://): dom.js, api.js, problem.js, status.js, field.js, plots.js,
 * panel.js, files.js, app.js. Each is one function called with the namespace, adding its part to it;
 * the only other globals are window.omniplan (the test API, set by app.js) and, in a report,
 * window.OMNIPLAN_REPORT (the embedded plan).
 */
(function (O) {
  "use strict";

  const SVG_NS = "http://www.w3.org/2000/svg";
  const WHEEL_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2",
                         "#17becf", "#bcbd22", "#7f7f7f"];
  const SPEED_STOPS = ["#3b4cc0", "#2c7bb6", "#0096b4", "#2ca25f", "#c9a400", "#f28e1c", "#e2571a", "#c81e1e"];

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

  O.dom = {SPEED_STOPS, DEG, $, isNum, clamp, round3, deepCopy, svgEl, htmlEl, exactText, fmt, rampColour,
           wheelColour, baseName};
})(window.Omniplan = window.Omniplan || {});
