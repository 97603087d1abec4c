/* omniplan serve, the page: problem.js, the problem file's data and the plan's samples (no DOM).
 *
 * Holds: reading the problem data (points, angles in degrees, the item behind a handle), moving an
 * item by a drag, a moving obstacle's centre at a time; the plan's duration, pose and arrival times;
 * and the edits of the add and delete buttons (waypoints, obstacles, keep-in corners, segment limits).
 * Needs: Omniplan.dom (isNum, round3, deepCopy, DEG). Adds: Omniplan.problem.
 *
 * pd is the problem file as a JSON object (state.problemData, edited in place); plan is a view's plan
 * (view.plan, or null). An edit is edit(pd, selection, ...args): it changes pd and returns the
 * selection after it ({kind, index} or null), or undefined when it changed nothing.
 */
(function (O) {
  "use strict";

  const {isNum, round3, deepCopy, DEG} = O.dom;

  // ============================================================================ reading and moving items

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
  function itemOf(pd, kind, index) {
    switch (kind) {
      case "start": return pd.start || null;
      case "goal": return pd.goal || null;
      case "waypoint": return (pd.waypoints || [])[index] || null;
      case "obstacle": return (pd.obstacles || [])[index] || null;
      case "keepin-vertex": return pd.keep_in && pd.keep_in.polygon ? pd.keep_in.polygon[index] || null : null;
      case "field-corner": return pd.field ? fieldCorner(pd.field, index) : null;
      default: return null;
    }
  }

  /** Corner `index` of the legacy `field: {x: [min, max], y: [min, max]}` rectangle (0: the minima,
   *  1: the maxima) as a point {x, y} whose writes go to the rectangle. */
  function fieldCorner(field, index) {
    return {
      get x() { return field.x[index]; }, set x(v) { field.x[index] = v; },
      get y() { return field.y[index]; }, set y(v) { field.y[index] = v; },
    };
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

  // ============================================================================ the plan

  /** The plan of a view (the re-simulated samples), or null. */
  const planOf = (view) => (view && view.plan) || null;

  /** The plan's duration [s] (0 without a plan). */
  function planDuration(p) {
    if (!p || !p.t_s || !p.t_s.length) return 0;
    return isNum(p.duration_s) ? p.duration_s : p.t_s[p.t_s.length - 1];
  }

  /** The plan's pose (x, y, phi) at time t, interpolated linearly between samples; without a plan,
   *  the start's pose. */
  function poseAt(p, t, start) {
    if (!p || !p.t_s.length) {
      const s = start;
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

  /** The plan's arrival time at a waypoint or the goal, if known. */
  function arrivalTime(p, kind, index) {
    if (!p) return null;
    if (kind === "goal") return planDuration(p);
    const wt = p.waypoint_times_s || [];
    return kind === "waypoint" && isNum(wt[index]) ? wt[index] : null;
  }

  // ============================================================================ edits: add and delete

  /** Adds a waypoint after the selected one (or the start), else at the end, halfway between its
   *  neighbours; the segment it splits keeps its limits on both halves. */
  function addWaypoint(pd, sel) {
    if (!pd.start || !pd.goal) return undefined;
    pd.waypoints = pd.waypoints || [];
    const wps = pd.waypoints;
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
    return {kind: "waypoint", index: at};
  }

  /** Deletes waypoint j; its two segments merge into one (the first's limits win). */
  function deleteWaypoint(pd, sel, j) {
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
    return null;
  }

  /** Adds a circle obstacle (radius 0.2 m) at the world point [x, y]. */
  function addCircleObstacle(pd, sel, [x, y]) {
    pd.obstacles = pd.obstacles || [];
    pd.obstacles.push({circle: {x, y, radius: 0.2}});
    return {kind: "obstacle", index: pd.obstacles.length - 1};
  }

  /** Adds a square polygon obstacle (0.4 m wide) centred on the world point [x, y]. */
  function addSquareObstacle(pd, sel, [x, y]) {
    const h = 0.2;
    pd.obstacles = pd.obstacles || [];
    pd.obstacles.push({polygon: [[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]].map((p) => p.map(round3))});
    return {kind: "obstacle", index: pd.obstacles.length - 1};
  }

  function deleteObstacle(pd, sel, i) {
    pd.obstacles.splice(i, 1);
    if (pd.obstacles.length === 0) delete pd.obstacles;
    return null;
  }

  /** Inserts a keep-in corner half-way between corner i and the next (the polygon stays convex). */
  function addKeepInVertex(pd, sel, i) {
    const poly = pd.keep_in.polygon, a = poly[i], b = poly[(i + 1) % poly.length];
    poly.splice(i + 1, 0, [round3((a[0] + b[0]) / 2), round3((a[1] + b[1]) / 2)]);
    return {kind: "keepin-vertex", index: i + 1};
  }

  /** Deletes keep-in corner i (a polygon keeps three corners). */
  function deleteKeepInVertex(pd, sel, i) {
    const poly = pd.keep_in.polygon;
    if (poly.length <= 3) return undefined;
    poly.splice(i, 1);
    return null;
  }

  /** Adds a limit for the first segment without one (max_speed 1 m/s to start with). */
  function addSegment(pd, sel) {
    const n = (pd.waypoints || []).length;
    const used = new Set((pd.segments || []).map((s) => s.index));
    let index = 0;
    while (used.has(index) && index <= n) index += 1;
    if (index > n) return undefined;
    pd.segments = [...(pd.segments || []), {index, max_speed: 1.0}].sort((a, b) => a.index - b.index);
    return sel;
  }

  O.problem = {pointXY, angleDeg, setAngleDeg, itemOf, dragOrigin, moveItem, obstacleCentreAt,
               planOf, planDuration, poseAt, arrivalTime,
               addWaypoint, deleteWaypoint, addCircleObstacle, addSquareObstacle, deleteObstacle,
               addKeepInVertex, deleteKeepInVertex, addSegment};
})(window.Omniplan = window.Omniplan || {});
