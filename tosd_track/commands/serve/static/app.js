// tosd-track serve: the page. Everything goes through the JSON API under /api/ (docs/serve.md).
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const canvas = $("frame"), ctx = canvas.getContext("2d");
  const S = {
    dir: "", input: null, info: null, frame: 0, job: null, box: null, drawn: false,
    drag: null, image: null, polling: false, loading: false, pending: null,
  };
  window.tosd = S; // for scripts and tests: the page's state

  function say(text, ok) {
    const m = $("message");
    m.textContent = text || "";
    m.className = ok ? "ok" : "";
  }

  async function api(path, options) {
    let r;
    try {
      r = await fetch(path, options);
    } catch (e) {
      throw new Error("the server does not answer (stopped?)");
    }
    const kind = r.headers.get("Content-Type") || "";
    const data = kind.startsWith("application/json") ? await r.json() : await r.text();
    if (!r.ok) throw new Error(data && data.error ? data.error : `${path}: HTTP ${r.status}`);
    return data;
  }
  const post = (path, body) => api(path, {
    method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body || {}),
  });

  // -- inputs --------------------------------------------------------------------------------
  async function listDir(dir) {
    const data = await api(`/api/inputs?dir=${encodeURIComponent(dir)}`);
    S.dir = dir;
    const sel = $("entries");
    sel.textContent = "";
    if (dir) sel.append(new Option("..", "dir:" + dir.split("/").slice(0, -1).join("/")));
    for (const e of data.entries) {
      const dirLike = e.kind === "folder";
      sel.append(new Option(`${e.name}${dirLike ? "/" : ""} (${e.kind})`, (dirLike ? "dir:" : "in:") + e.path));
    }
    $("crumbs").textContent = "/" + dir;
  }

  async function openEntry() {
    const v = $("entries").value;
    if (!v) return;
    try {
      if (v.startsWith("dir:")) await listDir(v.slice(4));
      else await openInput(v.slice(3));
    } catch (e) { say(e.message); }
  }

  async function openInput(name) {
    const info = await api(`/api/input?input=${encodeURIComponent(name)}`);
    S.input = name; S.info = info; S.job = null; S.drawn = false;
    S.box = info.box; S.frame = 0;
    $("title").textContent = `${info.name}: ${info.frames ?? "live"} frames, ${info.width} x ${info.height}`;
    $("slider").max = Math.max((info.frames || 1) - 1, 0);
    $("export").disabled = true; $("csv").hidden = true; $("files").textContent = "";
    $("scores").textContent = ""; $("plot").textContent = "";
    canvas.width = info.width || 640; canvas.height = info.height || 360;
    setBoxFields(S.box);
    say(info.box ? "ground-truth box of frame 0 shown: drag to draw another" : "drag on the frame to draw the target's box", true);
    if (!info.live) await show(0);
  }

  async function upload(file) {
    say(`uploading ${file.name}...`, true);
    const name = file.name.replace(/[^A-Za-z0-9._-]/g, "_").replace(/^[._-]+/, "") || "upload.mp4";
    try {
      const r = await fetch(`/api/uploads?name=${encodeURIComponent(name)}`, {method: "POST", body: file});
      const data = await r.json();
      if (!r.ok) throw new Error(data.error);
      await openInput(data.input);
    } catch (e) { say(e.message); }
  }

  // -- frames and the box --------------------------------------------------------------------
  function held(i) {  // whether the job holds frame i (its frames are contiguous)
    const j = S.job;
    return !!(j && j.first !== null && i >= j.first && i <= j.last);
  }
  const heldBox = (i) => (held(i) && S.job.boxes ? S.job.boxes[i - S.job.first] : null);

  function frameUrl(i) {
    if (held(i)) return `/api/jobs/${S.job.id}/frames/${i}.jpg?t=${S.job.last}`;
    return `/api/frames/${i}.jpg?input=${encodeURIComponent(S.input)}`;
  }

  function show(i) {
    // one image at a time: a newer request waits for the one under way, then replaces it
    S.frame = i;
    const box = heldBox(i);
    if (box && !S.drawn) setBoxFields(box);
    $("slider").value = i;
    $("frameno").textContent = `frame ${i}`;
    if (S.loading) { S.pending = i; return Promise.resolve(); }
    S.loading = true;
    return new Promise((resolve) => {
      const img = new Image();
      img.onload = () => {
        S.image = img; S.loading = false; draw();
        const p = S.pending; S.pending = null;
        if (p !== null && p !== i) show(p).then(resolve); else resolve();
      };
      img.onerror = () => {
        S.loading = false; S.pending = null;
        say(`frame ${i} cannot be shown`); resolve();
      };
      img.src = frameUrl(i);
    });
  }

  function draw() {
    if (S.image) ctx.drawImage(S.image, 0, 0, canvas.width, canvas.height);
    const b = S.drag || (S.drawn || (S.frame === 0 && !held(0)) ? S.box : null);
    if (b) {
      ctx.strokeStyle = "#ffd400"; ctx.lineWidth = 2; ctx.setLineDash([6, 3]);
      ctx.strokeRect(b[0], b[1], b[2], b[3]); ctx.setLineDash([]);
    }
  }

  function toImage(ev) {
    const r = canvas.getBoundingClientRect();
    return [(ev.clientX - r.left) * canvas.width / r.width, (ev.clientY - r.top) * canvas.height / r.height];
  }

  function setBoxFields(b) {
    ["bx", "by", "bw", "bh"].forEach((id, k) => { $(id).value = b ? Math.round(b[k] * 100) / 100 : ""; });
  }

  canvas.addEventListener("mousedown", (ev) => {
    if (running()) return;
    const [x, y] = toImage(ev); S.drag = [x, y, 0, 0]; S.anchor = [x, y];
  });
  canvas.addEventListener("mousemove", (ev) => {
    if (!S.drag) return;
    const [x, y] = toImage(ev), [ax, ay] = S.anchor;
    S.drag = [Math.min(x, ax), Math.min(y, ay), Math.abs(x - ax), Math.abs(y - ay)];
    draw();
  });
  window.addEventListener("mouseup", () => {
    if (!S.drag) return;
    const b = S.drag.map((v) => Math.round(v)); S.drag = null;
    if (b[2] < 2 || b[3] < 2) { draw(); say("a box needs a width and a height: drag across the target"); return; }
    S.box = b; S.drawn = true; setBoxFields(b); draw();
    say(`box ${b.join(", ")} at frame ${S.frame}: press Track`, true);
  });
  ["bx", "by", "bw", "bh"].forEach((id) => $(id).addEventListener("change", () => {
    S.box = ["bx", "by", "bw", "bh"].map((k) => Number($(k).value)); S.drawn = true; draw();
  }));

  // -- jobs ----------------------------------------------------------------------------------
  const running = () => S.job && S.job.state === "running";

  async function start() {
    if (!S.input || running()) return;
    const body = {input: S.input, tracker: $("tracker").value, start: S.frame};
    if (S.job && S.job.input === S.input) body.after = S.job.id;
    if (S.drawn || !body.after) body.box = S.box;
    else if (S.frame === S.job.last) {  // resume: from the frame after the last one tracked
      body.start = S.frame + 1;
      if (S.info.frames !== null && body.start >= S.info.frames) { say("that was the last frame"); return; }
    }
    try {
      S.job = await post("/api/jobs", body);
      S.drawn = false;
      say(`tracking from frame ${S.frame} with ${body.tracker}`, true);
      update();
      poll();
    } catch (e) { say(e.message); }
  }

  async function stop() {
    if (!running()) return;
    try { S.job = await post(`/api/jobs/${S.job.id}/stop`); update(); }
    catch (e) { say(e.message); }
  }

  async function poll() {
    if (S.polling) return;
    S.polling = true;
    try {
      while (S.job) {
        const j = await api(`/api/jobs/${S.job.id}`);
        if (!S.job || j.id !== S.job.id) break;
        S.job = j;
        update();
        if (j.last !== null && j.last !== S.frame) await show(j.last);
        if (j.state !== "running") break;
        await new Promise((r) => setTimeout(r, 150));
      }
    } catch (e) { say(e.message); }
    S.polling = false;
  }

  function update() {
    const j = S.job;
    if (!j) return;
    const total = j.total === null ? "?" : j.total;
    const eta = j.eta_s === null ? "" : `, ETA ${j.eta_s} s`;
    $("progress").textContent = `${j.state}: ${j.frames_done} / ${total} frames, ${j.fps} fps${eta}`;
    $("state").textContent = j.lost ? "LOST at the last frame" : (j.last === null ? "" : `last frame ${j.last}`);
    $("state").className = j.lost ? "lost" : "";
    $("start").disabled = j.state === "running";
    $("stop").disabled = j.state !== "running";
    $("export").disabled = j.state === "running";
    const csv = $("csv");
    csv.hidden = j.state === "running";
    csv.href = `/api/jobs/${j.id}/boxes.csv`;
    csv.download = `${S.info.name}.csv`;
    if (j.state === "failed") say(j.error);
    else if (j.state === "done") say(`done: frames ${j.first} to ${j.last}; hand-set at ${j.hand.join(", ")}`, true);
    else if (j.state === "stopped") say(`stopped at frame ${j.last}: draw a box and Track to continue from a frame`, true);
    if (j.sr !== undefined) {
      $("scores").textContent = `SR ${j.sr.toFixed(3)}, PR@20 ${j.pr.toFixed(3)} against the ground truth`;
      if (j.iou) plot(j.iou);
    }
  }

  function plot(iou) {
    const svg = $("plot"), W = 320, H = 100, n = Math.max(iou.length - 1, 1);
    const ns = "http://www.w3.org/2000/svg";
    svg.textContent = "";
    const pts = iou.map((v, k) => v === null ? null : `${(k / n * W).toFixed(1)},${(H - v * H).toFixed(1)}`)
      .filter((p) => p !== null).join(" ");
    const line = document.createElementNS(ns, "polyline");
    line.setAttribute("points", pts); line.setAttribute("fill", "none");
    line.setAttribute("stroke", "#2a8"); line.setAttribute("stroke-width", "1.5");
    const t = document.createElementNS(ns, "text");
    t.setAttribute("x", "4"); t.setAttribute("y", "12"); t.setAttribute("font-size", "11");
    t.textContent = "IoU per frame (0 to 1)";
    svg.append(line, t);
  }

  async function exportJob() {
    if (!S.job) return;
    try {
      const r = await post(`/api/jobs/${S.job.id}/export`, {});
      const ul = $("files"); ul.textContent = "";
      for (const f of r.files) {
        const a = document.createElement("a");
        a.href = `/api/files/${encodeURIComponent(f)}`; a.textContent = f; a.download = f;
        const li = document.createElement("li"); li.append(a); ul.append(li);
      }
      say(`exported into ${r.folder}`, true);
    } catch (e) { say(e.message); }
  }

  // -- keys and buttons ----------------------------------------------------------------------
  function step(d) {
    if (!S.info || running()) return;
    const last = Math.max((S.info.frames || 1) - 1, 0);
    const i = Math.min(Math.max(S.frame + d, 0), last);
    if (i !== S.frame) { S.drawn = false; show(i); }
  }
  document.addEventListener("keydown", (ev) => {
    if (ev.target instanceof HTMLInputElement && ev.target.type !== "range") return;
    if (ev.target instanceof HTMLSelectElement) return;
    if (ev.key === " ") { ev.preventDefault(); running() ? stop() : start(); }
    else if (ev.key === "ArrowRight") { ev.preventDefault(); step(1); }
    else if (ev.key === "ArrowLeft") { ev.preventDefault(); step(-1); }
    else if (ev.key === "Home") { ev.preventDefault(); step(-1e9); }
    else if (ev.key === "End") { ev.preventDefault(); step(1e9); }
  });
  $("slider").addEventListener("input", () => { S.drawn = false; show(Number($("slider").value)); });
  $("prev").addEventListener("click", () => step(-1));
  $("next").addEventListener("click", () => step(1));
  $("start").addEventListener("click", start);
  $("stop").addEventListener("click", stop);
  $("export").addEventListener("click", exportJob);
  $("open").addEventListener("click", openEntry);
  $("entries").addEventListener("dblclick", openEntry);
  $("upload").addEventListener("change", () => { const f = $("upload").files[0]; if (f) upload(f); });

  async function init() {
    try {
      const s = await api("/api/settings");
      for (const t of s.trackers) $("tracker").append(new Option(t, t));
      $("tracker").value = s.tracker;
      await listDir("");
      if (s.input) await openInput(s.input);
      document.documentElement.dataset.ready = "1";
    } catch (e) { say(e.message); }
  }
  init();
})();
