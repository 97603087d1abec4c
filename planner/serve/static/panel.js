/* omniplan serve, the page: panel.js, the side panel's forms: the selected item and the segment limits.
 *
 * Holds: #selection-title and #selection-form (the selected item's numbers and options, inputs
 * input[data-path][data-type]; #delete-selected, and #add-vertex for a keep-in corner; a polygon's
 * vertices in #f-polygon), and #segments-table (max_speed, max_omega, the point_at aim; a delete
 * button per row). Every input writes into the problem data and says so to the app.
 * Needs: Omniplan.dom, Omniplan.problem. Adds: Omniplan.panel = {create(state, hooks)}; it reads
 * state.problemData, selection, view and mode (read-only unless "server"), and clears state.selection
 * when its item is gone. hooks (app.js): changed({structure}) (the problem changed: redraw and plan),
 * edit(fn, ...args) (run one of Omniplan.problem's edits, e.g. deleteWaypoint, on the selection).
 * create returns {renderForm, refreshFormValues, renderSegments}.
 */
(function (O) {
  "use strict";

  const {$, isNum, htmlEl, exactText} = O.dom;
  const P = O.problem;
  const {angleDeg, setAngleDeg, itemOf, planOf, arrivalTime} = P;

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
    "field-corner": [["x", "x", "m", "req"], ["y", "y", "m", "req"]],
  };

  /** The form field list of the selected item (circle and polygon obstacles differ). */
  function fieldsOf(kind, item) {
    if (kind === "obstacle") return item.circle ? FIELDS.circle : null;
    return FIELDS[kind] || null;
  }

  function selectionTitle(kind, index, item) {
    if (kind === "waypoint") return `waypoints[${index}]`;
    if (kind === "obstacle") return `obstacles[${index}] (${item.circle ? "circle" : "polygon"})`;
    if (kind === "keepin-vertex") return `keep_in.polygon[${index}]`;
    if (kind === "field-corner") return `field: the ${index === 0 ? "lower left (x[0], y[0])" : "upper right (x[1], y[1])"} corner`;
    return kind;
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

  /** Parses a number input: {ok, value} with value null when empty. */
  function parseNumber(text) {
    const s = String(text).trim();
    if (s === "") return {ok: true, value: null};
    const v = Number(s);
    return {ok: Number.isFinite(v), value: v};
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

  function create(state, hooks) {
    const problem = () => state.problemData || {};

    /** Builds the form of the selected item (rebuilt on selection, refreshed while dragging). */
    function renderForm() {
      const box = $("selection-form"), sel = state.selection;
      const item = sel ? itemOf(problem(), sel.kind, sel.index) : null;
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
      const arrival = arrivalTime(planOf(state.view), sel.kind, sel.index);
      if (arrival !== null) htmlEl("div", {class: "note"}, box, `the plan arrives at t = ${arrival.toFixed(3)} s`);
      if (!readOnly && (sel.kind === "waypoint" || sel.kind === "obstacle")) {
        const actions = htmlEl("div", {class: "actions"}, box);
        const del = htmlEl("button", {id: "delete-selected", class: "danger"}, actions, "Delete");
        const remove = sel.kind === "waypoint" ? P.deleteWaypoint : P.deleteObstacle;
        del.addEventListener("click", () => hooks.edit(remove, sel.index));
      }
      if (!readOnly && sel.kind === "keepin-vertex") {
        const actions = htmlEl("div", {class: "actions"}, box);
        const add = htmlEl("button", {id: "add-vertex", title: "a corner half-way to the next one"}, actions,
                           "+ corner after it");
        add.addEventListener("click", () => hooks.edit(P.addKeepInVertex, sel.index));
        const del = htmlEl("button", {id: "delete-selected", class: "danger"}, actions, "Delete");
        del.disabled = problem().keep_in.polygon.length <= 3;       // a polygon keeps three corners
        del.addEventListener("click", () => hooks.edit(P.deleteKeepInVertex, sel.index));
      }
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

    /** Refreshes the form's values from the data (while dragging), leaving a focused input alone. */
    function refreshFormValues() {
      const sel = state.selection, item = sel ? itemOf(problem(), sel.kind, sel.index) : null;
      if (!item) return;
      for (const input of $("selection-form").querySelectorAll("input[data-path]")) {
        if (input !== document.activeElement) setInputValue(input, item);
      }
    }

    /** Writes one form input into the problem data and plans (debounced). */
    function applyFormInput(input) {
      const sel = state.selection, item = sel ? itemOf(problem(), sel.kind, sel.index) : null;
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
      hooks.changed();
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
        hooks.changed();
      });
    }

    /** The table of problem_data.segments: index, max_speed, max_omega (point_at kept as is). */
    function renderSegments() {
      const body = $("segments-table").querySelector("tbody"), pd = problem();
      const readOnly = state.mode !== "server";
      body.replaceChildren();
      (pd.segments || []).forEach((seg, i) => {
        const tr = htmlEl("tr", {"data-index": i}, body);
        for (const key of ["index", "max_speed", "max_omega"]) {
          const td = htmlEl("td", {}, tr);
          const title = key === "index" ? "0: start to waypoints[0], …, last: to the goal" : key;
          const input = htmlEl("input", {type: "text", inputmode: "decimal", "data-key": key, title}, td);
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
            hooks.changed({structure: true});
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
      hooks.changed();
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
      hooks.changed();
    }

    return {renderForm, refreshFormValues, renderSegments};
  }

  O.panel = {create};
})(window.Omniplan = window.Omniplan || {});
