/* omniplan serve, the page: files.js, files in and out: the toolbar.
 *
 * Holds: the shipped files (#problem-select, GET /api/files and /api/file), files from disk
 * (#open-problem, #open-robot), taking a problem and a robot in (POST /api/parse), the title, the
 * edited problem as YAML (#save, POST /api/yaml) and the plan's downloads (#download-csv, -json,
 * -bag: POST /api/export; in report mode JSON is the embedded summary).
 * Needs: Omniplan.dom, Omniplan.api. Adds: Omniplan.files = {create(state, hooks)}; it writes
 * state.files, the robot and problem (texts, names, path, data, robot view), and on a new problem
 * clears state.view, status, selection and t_s. hooks (app.js): showMessage(text, kind),
 * guarded(action), pause(), loaded(newProblem) (redraw everything and plan), saved(yamlText).
 * create returns {init, loadFileList, loadShippedFile, fetchProblemYaml, renderTitle}.
 */
(function (O) {
  "use strict";

  const {$, htmlEl, baseName} = O.dom;
  const {ApiError, request, planBody, saveBlob, dispositionName, readFileText} = O.api;

  const DEFAULT_FILENAMES = {csv: "trajectory.csv", json: "summary.json", bag: "plan_bag.zip"};

  function create(state, hooks) {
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
      await parseAndPlan({robotText, robotName, problemText: f.text, problemName: baseName(f.path), problemPath: f.path,
                          fit: true});
    }

    /** POST /api/parse, then takes the problem and the robot in; the app draws and plans them. */
    async function parseAndPlan({robotText, robotName, problemText, problemName, problemPath, fit}) {
      hooks.showMessage("");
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
        hooks.pause();
        state.view = null;
        state.status = null;
        state.selection = null;
        state.t_s = 0;
      }
      state.editSeq += 1;
      renderTitle();
      syncProblemSelect();
      hooks.loaded(newProblem);
    }

    function renderTitle() {
      const robotName = (state.robot && state.robot.name) || state.robotName;
      $("title").textContent = `${state.problemName}${robotName ? " · " + robotName : ""}`;
      document.title = `omniplan: ${state.problemName}`;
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
      hooks.saved(text);
      const stem = (state.problemName || (state.problemData || {}).name || "problem").replace(/\.(ya?ml|json)$/i, "");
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
      const resp = await request("POST", "/api/export?format=" + format, planBody(state), true);
      saveBlob(await resp.blob(), dispositionName(resp, DEFAULT_FILENAMES[format]));
    }

    /** Listens to the toolbar's file controls (once, at start-up). */
    function init() {
      const guarded = hooks.guarded;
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
    }

    return {init, loadFileList, loadShippedFile, fetchProblemYaml, renderTitle};
  }

  O.files = {create};
})(window.Omniplan = window.Omniplan || {});
