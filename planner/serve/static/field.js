/* omniplan serve, the page: field.js, the field view: its camera, its drawing and its pointer input.
 *
 * Holds: the camera (world metres <-> SVG pixels, y up; fit, zoom, pan), the SVG layers and their
 * drawing (grid, keep-in and field, obstacles at the playback time, the cubic baseline, the plan's
 * speed-coloured path, the ghosts at start and goal, the handles .handle[data-kind][data-index], the
 * playback robot #robot with data-x-m, data-y-m, data-t-s), and the press/drag/release/wheel input.
 * Needs: Omniplan.dom, Omniplan.problem. Adds: Omniplan.field = {create(state, hooks)}; it reads
 * state.problemData, robot, view, selection, camera, t_s, mode and writes state.camera and state.drag.
 * hooks (app.js): select(kind, index) (a press on a handle; select(null): a click on the background),
 * dragStarted() (an item starts moving), itemMoved() (each drag step: the item has moved),
 * itemReleased() (a moved item is let go).
 * create returns {init, renderScene, fitView, viewCentre, showTime}.
 */
(function (O) {
  "use strict";

  const {SPEED_STOPS, DEG, $, isNum, clamp, round3, svgEl, rampColour, wheelColour} = O.dom;
  const {pointXY, angleDeg, itemOf, dragOrigin, moveItem, obstacleCentreAt, planOf, poseAt} = O.problem;

  const DRAG_THRESHOLD_PX = 3;         // a press that moves less than this is a click
  const SPEED_BINS = 24;               // colour steps of the speed-coloured path
  const ARROW_COLOURS = {dark: "#1d2430", blue: "#2563eb", brown: "#9a3f12"};   // arrowheads by name

  function create(state, hooks) {
    const problem = () => state.problemData || {};
    const isSelected = (kind, index) => !!state.selection && state.selection.kind === kind &&
      (state.selection.index === index || (state.selection.index === undefined && index === undefined));

    // ========================================================================== camera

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

    /** The world point at the middle of the field view [m]. */
    function viewCentre() {
      const [w, h] = fieldSize();
      return toWorld(w / 2, h / 2).map(round3);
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

    // ========================================================================== drawing

    const layers = {};

    /** Creates the SVG's defs and layers once (bottom to top). */
    function initLayers() {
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
      if (pd.keep_in && pd.keep_in.polygon) {
        svgEl("polygon", {points: polyPoints(pd.keep_in.polygon), class: "region"}, layers.region);
      }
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
        const [a, c] = [pts[k], pts[k + 1]];
        bins[b].push(`M${a[0].toFixed(1)},${a[1].toFixed(1)}L${c[0].toFixed(1)},${c[1].toFixed(1)}`);
      }
      bins.forEach((segs, b) => {
        const stroke = rampColour((b + 0.5) / SPEED_BINS);
        if (segs.length) svgEl("path", {d: segs.join(""), class: "path", stroke}, layers.path);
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

    /** Moves #robot to the pose at the playback time and records it in its data attributes. */
    function updateRobot() {
      const g = layers.robot;
      if (!g) return;
      const [x, y, phi] = poseAt(planOf(state.view), state.t_s, problem().start);
      placeRobot(g, x, y, phi);
      g.dataset.xM = x.toFixed(4);
      g.dataset.yM = y.toFixed(4);
      g.dataset.tS = state.t_s.toFixed(3);
      g.style.display = state.robot ? "" : "none";
    }

    /** After a change of the playback time: the moving obstacles (if any) and #robot. */
    function showTime() {
      if ((problem().obstacles || []).some((ob) => ob.velocity)) {
        layers.obstacles.replaceChildren();
        drawObstacles();
      }
      updateRobot();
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
      if (pd.field && pd.field.x && pd.field.y) {     // the legacy field rectangle's two corners
        [0, 1].forEach((i) => {
          const [sx, sy] = toScreen(pd.field.x[i], pd.field.y[i]);
          svgEl("rect", {x: sx - 5, y: sy - 5, width: 10, height: 10, "data-kind": "field-corner", "data-index": i,
                         class: "handle" + (isSelected("field-corner", i) ? " selected" : "")}, g);
        });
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

    // ========================================================================== pointer input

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
        hooks.select(kind, index);
        const item = itemOf(problem(), kind, index);
        if (state.mode === "server" && item) {
          state.drag = {type: "item", kind, index, item, start, startWorld: toWorld(...start),
                        origin: dragOrigin(kind, item), moved: false};
        }
      } else {
        state.drag = {type: "pan", start, camera: {...state.camera}, moved: false};
        svg.classList.add("panning");
      }
    }

    /** Move: drags the item (the app then sends live re-plans) or pans the view. */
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
        hooks.dragStarted();
      }
      const [wx, wy] = toWorld(...p);
      moveItem(d.kind, d.item, d.origin, wx - d.startWorld[0], wy - d.startWorld[1]);
      hooks.itemMoved();
    }

    /** Release: a moved item gets its full plan now; a background click clears the selection. */
    function onPointerUp(ev) {
      const d = state.drag;
      state.drag = null;
      const svg = $("field");
      svg.classList.remove("panning");
      try { svg.releasePointerCapture(ev.pointerId); } catch (err) { /* not captured */ }
      if (!d) return;
      if (d.type === "item" && d.moved) hooks.itemReleased();
      if (d.type === "pan" && !d.moved) hooks.select(null);
    }

    function onWheel(ev) {
      if (!state.problemData) return;
      ev.preventDefault();
      zoomAt(...localPoint(ev), Math.exp(-ev.deltaY * 0.0015));
    }

    /** Creates the layers and listens to the pointer (once, at start-up). */
    function init() {
      initLayers();
      const svg = $("field");
      svg.addEventListener("pointerdown", onPointerDown);
      svg.addEventListener("pointermove", onPointerMove);
      svg.addEventListener("pointerup", onPointerUp);
      svg.addEventListener("pointercancel", onPointerUp);
      svg.addEventListener("wheel", onWheel, {passive: false});
    }

    return {init, renderScene, fitView, viewCentre, showTime};
  }

  O.field = {create};
})(window.Omniplan = window.Omniplan || {});
