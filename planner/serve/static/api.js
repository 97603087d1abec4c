/* omniplan serve, the page: api.js, the client of `omniplan serve`'s JSON API and WebSocket.
 *
 * Holds: request() (one JSON request; ApiError with the server's message on failure), the body of
 * the plan requests, file downloads (saveBlob, dispositionName), reading a chosen file, and the live
 * re-plan channel over WebSocket /api/live (at most one message in flight; late replies dropped).
 * Needs: Omniplan.dom (htmlEl). Adds: Omniplan.api.
 * Nothing here runs in report mode but saveBlob (the report's JSON download): a report has no network.
 */
(function (O) {
  "use strict";

  const {htmlEl} = O.dom;
  const LIVE_TIMEOUT_MS = 15000;       // a live request without a reply is given up after this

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
  function planBody(state) {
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

  /** Reads a chosen file as text (FileReader). */
  function readFileText(file) {
    return new Promise((resolve, reject) => {
      const reader = new FileReader();
      reader.onload = () => resolve(String(reader.result));
      reader.onerror = () => reject(new ApiError(`cannot read ${file.name}`));
      reader.readAsText(file);
    });
  }

  /** The live re-plan channel over WebSocket /api/live. Its bookkeeping is `live` (state.live:
   *  {socket, open, inFlight: {id, seq} or null, sentSeq, nextId, timer, failures}); hooks:
   *    wanted()            the edit sequence number to send now, or null (nothing to send);
   *    body()              the plan request's body;
   *    onReply(msg, sent)  the reply to the message in flight (sent: its {id, seq});
   *    onBusy()            the in-flight state changed;
   *    onUnavailable()     three connections failed (no more attempts).
   *  Returns {connect, send}. */
  function liveChannel(live, hooks) {
    /** Opens the socket; after a close, the next connect() opens a new one. */
    function connect() {
      if (live.socket || live.failures >= 3 || !window.WebSocket) return;
      const url = `${location.protocol === "https:" ? "wss:" : "ws:"}//${location.host}/api/live`;
      let ws;
      try { ws = new WebSocket(url); } catch (err) { live.failures += 1; return; }
      live.socket = ws;
      let opened = false;
      ws.onopen = () => { opened = true; live.open = true; live.failures = 0; send(); };
      ws.onmessage = (ev) => onMessage(ev.data);
      ws.onclose = () => {
        live.socket = null;
        live.open = false;
        clearTimeout(live.timer);
        live.inFlight = null;
        if (!opened && ++live.failures >= 3) hooks.onUnavailable();
        hooks.onBusy();
      };
    }

    /** Sends the problem now if wanted, at most one message in flight, only if it changed since the
     *  last one sent (intermediate states are dropped). */
    function send() {
      const seq = hooks.wanted();
      if (seq === null || !live.open || live.inFlight !== null || live.sentSeq === seq) return;
      const id = live.nextId++;
      live.inFlight = {id, seq};
      live.sentSeq = seq;
      live.socket.send(JSON.stringify({id, ...hooks.body()}));
      live.timer = setTimeout(() => { live.inFlight = null; hooks.onBusy(); send(); }, LIVE_TIMEOUT_MS);
      hooks.onBusy();
    }

    /** A reply: handed on if it answers the message in flight; then the newest state is sent. */
    function onMessage(text) {
      let msg;
      try { msg = JSON.parse(text); } catch (err) { return; }
      const sent = live.inFlight;
      if (!sent || msg.id !== sent.id) return;            // a late reply to a timed-out request
      clearTimeout(live.timer);
      live.inFlight = null;
      hooks.onReply(msg, sent);
      send();
      hooks.onBusy();
    }

    return {connect, send};
  }

  O.api = {ApiError, request, planBody, saveBlob, dispositionName, readFileText, liveChannel};
})(window.Omniplan = window.Omniplan || {});
