/* omniplan serve, the page: status.js, what the plan on screen is: the status bar and the plan facts.
 *
 * Holds: #status (its text, and the data attributes the tests read: data-verified, -duration-s,
 * -source, -plan-id, -busy, -error), the status bar's message, guarded() (an action whose failure is
 * shown there), the status of a full plan's reply, and the side panel's plan facts (#plan-info).
 * Needs: Omniplan.dom, Omniplan.api (ApiError), Omniplan.problem (planOf).
 * Adds: Omniplan.status = {fromSummary(resp), baselineOf(view), create(state)}; create returns
 * {render, renderBusy, showMessage, guarded, renderPlanInfo}, reading state.status, state.plan,
 * state.live, state.planId, state.summary, state.view and the names.
 */
(function (O) {
  "use strict";

  const {$, isNum, htmlEl, fmt} = O.dom;
  const {ApiError} = O.api;
  const {planOf} = O.problem;

  const baselineOf = (view) => (view && view.baseline) || {};

  /** The status of a full plan response (the `solve --json` object with its view). */
  function fromSummary(resp) {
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

  function create(state) {
    /** Writes state.status and the request state into #status (text and data attributes). */
    function render() {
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

    /** Runs an async UI action, showing any failure in the status bar (the page never crashes). */
    function guarded(action) {
      return async (...args) => {
        try { await action(...args); } catch (err) {
          showMessage(err && err.message ? err.message : String(err), "error");
          if (!(err instanceof ApiError)) console.warn(err);
        }
      };
    }

    /** The side panel's facts of the plan on screen. */
    function renderPlanInfo() {
      const box = $("plan-info"), s = state.status, plan = planOf(state.view), sum = state.summary || {};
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

    return {render, renderBusy, showMessage, guarded, renderPlanInfo};
  }

  O.status = {fromSummary, baselineOf, create};
})(window.Omniplan = window.Omniplan || {});
