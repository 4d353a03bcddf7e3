// The viewer's page: plain JavaScript, no framework, nothing fetched from outside.
"use strict";

const $ = (id) => document.getElementById(id);
const state = { file: null, sampleKind: null, maxBytes: 20 * 2 ** 20 };

function say(text, isError) {
  const m = $("message");
  m.textContent = text;
  m.className = isError ? "error" : "";
}

function choose(file, kind, label) {
  state.file = file;
  state.sampleKind = kind || null;
  $("chosen").textContent = label || `${file.name} (${Math.round(file.size / 1024)} KiB)`;
  $("run").disabled = false;
  say("");
}

async function isSixteenBitPng(file) {
  // a PNG's IHDR holds the bit depth at byte 24
  const head = new Uint8Array(await file.slice(0, 25).arrayBuffer());
  return head[0] === 0x89 && head[1] === 0x50 && head[24] === 16;
}

async function fieldFor(file) {
  const chosen = $("field").value;
  if (chosen !== "auto") return chosen;
  if (state.sampleKind) return state.sampleKind;
  return (await isSixteenBitPng(file)) ? "depth" : "image";
}

function showResult(body) {
  $("overlay").src = "data:image/png;base64," + body.overlay_png;
  if (body.depth_png) {
    $("depth").src = "data:image/png;base64," + body.depth_png;
    $("depth-figure").hidden = false;
  } else {
    $("depth-figure").hidden = true;
  }
  const r = body.result;
  let summary = body.task;
  if (body.task === "classify") summary += `: ${r.label}`;
  else if (body.task === "fold") summary += r.folded ? `: folded (${r.label})` : ": not folded";
  else if (body.task === "parse") summary += `: ${r.type}`;
  else if (body.task === "towel" && r.proposals && r.proposals.length) {
    const p = r.proposals[0];
    summary += `: grasp ${p.kind} at (${p.pixel.map(Math.round).join(", ")})`;
  }
  $("summary").textContent = "- " + summary;
  const rows = Object.entries(body.ms).map(([k, v]) =>
    `<tr><td>${k}</td><td class="ms">${Number(v).toFixed(1)}</td></tr>`);
  $("timing").querySelector("tbody").innerHTML = rows.join("");
  $("json").textContent = JSON.stringify(r, null, 2);
}

async function run() {
  if (!state.file) return;
  if (state.file.size > state.maxBytes) {
    say(`The file is too large: ${(state.file.size / 2 ** 20).toFixed(1)} MiB (at most ${state.maxBytes / 2 ** 20} MiB).`, true);
    return;
  }
  const form = new FormData();
  form.append(await fieldFor(state.file), state.file, "upload");
  const grasp = $("grasp").value.trim();
  if (grasp) form.append("grasp", grasp);
  const up = $("up").value.trim();
  if (up) form.append("up", up);
  const K = $("intrinsics").value.trim();
  if (K) form.append("intrinsics_json", K);
  $("run").disabled = true;
  say("working...");
  try {
    const res = await fetch(`/api/${$("task").value}`, { method: "POST", body: form });
    let body;
    try { body = await res.json(); } catch (e) { body = { error: `the server answered ${res.status}` }; }
    if (!res.ok) { say(body.error || `error ${res.status}`, true); return; }
    showResult(body);
    say(`done in ${Number(body.ms.total).toFixed(0)} ms`);
  } catch (e) {
    say(`The server cannot be reached (${e.message}).`, true);
  } finally {
    $("run").disabled = false;
  }
}

async function loadSamples() {
  const list = await (await fetch("/api/samples")).json();
  for (const s of list) {
    const b = document.createElement("button");
    b.textContent = s.name.replace(".png", "");
    b.dataset.sample = s.name;
    b.onclick = async () => {
      const blob = await (await fetch(`/api/samples/${encodeURIComponent(s.name)}`)).blob();
      choose(new File([blob], s.name, { type: "image/png" }), s.kind, `sample: ${s.name} (${s.kind})`);
      $("task").value = s.task;
      await run();
    };
    $("samples").appendChild(b);
  }
}

function drawOutline(canvas, pts) {
  const c = canvas.getContext("2d");
  const pad = 6, size = canvas.width - 2 * pad;
  c.beginPath();
  pts.forEach(([x, y], i) => (i ? c.lineTo : c.moveTo).call(c, pad + x * size, pad + y * size));
  c.closePath();
  c.fillStyle = "#c9d6ee"; c.fill();
  c.strokeStyle = "#2f5fb3"; c.stroke();
}

async function loadPrototypes() {
  const protos = await (await fetch("/api/prototypes?kind=flat")).json();
  for (const [type, outlines] of Object.entries(protos)) {
    const box = document.createElement("div");
    box.className = "type";
    const row = document.createElement("div");
    for (const pts of outlines.slice(0, 6)) {
      const cv = document.createElement("canvas");
      cv.width = cv.height = 64;
      drawOutline(cv, pts);
      row.appendChild(cv);
    }
    box.appendChild(row);
    box.appendChild(document.createTextNode(`${type} (${outlines.length})`));
    $("prototypes").appendChild(box);
  }
}

async function pollLive() {
  try {
    const s = await (await fetch("/api/live/stats")).json();
    $("live-status").textContent = !s.source ? "No live source: start the server with `garment serve --source VIDEO|FOLDER|CAMERA`."
      : `${s.streaming ? "streaming" : "idle"}: ${s.frames} frames, ${s.fps.toFixed(1)} frames per second` + (s.label ? `, last: ${s.label}` : "");
    $("live-start").disabled = !s.source || s.streaming;
  } catch (e) { /* the next poll tries again */ }
}

function wire() {
  const drop = $("drop");
  drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault(); drop.classList.remove("over");
    if (e.dataTransfer.files.length) choose(e.dataTransfer.files[0]);
  });
  $("file").addEventListener("change", (e) => { if (e.target.files.length) choose(e.target.files[0]); });
  $("run").addEventListener("click", run);
  $("live-start").addEventListener("click", () => {
    const img = $("live-frame");
    img.src = "/api/live.mjpg";
    img.hidden = false;
  });
}

async function start() {
  wire();
  try {
    const h = await (await fetch("/api/health")).json();
    state.maxBytes = h.max_upload_bytes;
    $("limit").textContent = String(Math.round(h.max_upload_bytes / 2 ** 20));
    $("health").textContent = `version ${h.version} - tasks: ${h.tasks.join(", ")}`;
  } catch (e) {
    $("health").textContent = "the server cannot be reached";
  }
  await Promise.all([loadSamples(), loadPrototypes(), pollLive()]);
  setInterval(pollLive, 2000);
}

start();
