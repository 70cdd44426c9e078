// The annotation tool's page: one scene at a time, the parser's proposal, the
// annotator's answer. Talks to the JSON API of annotate/server.py.
"use strict";

const $ = (id) => document.getElementById(id);
const state = {
  annotator: "", scenes: [], index: 0, scene: null, kind: null,
  grounding: new Set(), proposal: null, lfValid: false, checkSeq: 0, editing: null,
};

async function api(path, body) {
  const init = body === undefined ? {} : {
    method: "POST", headers: {"Content-Type": "application/json"},
    body: JSON.stringify(body),
  };
  const resp = await fetch(path, init);
  const data = await resp.json().catch(() => ({error: resp.statusText}));
  if (!resp.ok) throw new Error(data.error || resp.statusText);
  return data;
}

function note(id, text, error = false) {
  const el = $(id);
  el.textContent = text;
  el.classList.toggle("error", error);
}

function clear(el) { while (el.firstChild) el.removeChild(el.firstChild); }

// ------------------------------------------------------------------ scenes
async function start() {
  const name = $("annotator").value.trim();
  if (!/^[A-Za-z0-9][A-Za-z0-9_-]{0,31}$/.test(name)) {
    note("saved", "annotator: 1 to 32 letters, digits, _ or -", true);
    return;
  }
  state.annotator = name;
  localStorage.setItem("kejia-annotator", name);
  const list = await api("/api/scenes");
  state.scenes = list.scenes;
  const sel = $("scene-select");
  clear(sel);
  list.scenes.forEach((s, i) => sel.add(new Option(`${i + 1}. ${s.id}`, String(i))));
  const prog = await refreshProgress();
  const resume = state.scenes.findIndex((s) => s.id === prog.next_scene);
  await show(resume >= 0 ? resume : 0);
}

async function refreshProgress() {
  const p = await api(`/api/annotators/${encodeURIComponent(state.annotator)}`);
  $("progress").textContent = `${p.annotator}: ${p.done}/${p.total} scenes done, ` +
    `${p.descriptions} description${p.descriptions === 1 ? "" : "s"}`;
  const team = await api("/api/annotators");
  const ul = $("team");
  clear(ul);
  for (const t of team.annotators) {
    const li = document.createElement("li");
    li.textContent = `${t.annotator}: ${t.done}/${t.total} scenes, ${t.descriptions} ` +
      `description${t.descriptions === 1 ? "" : "s"}`;
    ul.appendChild(li);
  }
  return p;
}

async function show(index) {
  if (!state.scenes.length) return;
  state.index = Math.max(0, Math.min(index, state.scenes.length - 1));
  $("scene-select").value = String(state.index);
  const id = state.scenes[state.index].id;
  state.scene = await api(`/api/scenes/${encodeURIComponent(id)}?annotator=` +
                          encodeURIComponent(state.annotator));
  const kinds = $("image-kind");
  clear(kinds);
  state.scene.images.forEach((im) => kinds.add(new Option(im.kind, im.kind)));
  if (!state.scene.images.some((im) => im.kind === state.kind)) {
    state.kind = state.scene.images.length ? state.scene.images[0].kind : null;
  }
  kinds.value = state.kind || "";
  $("scene-info").textContent = `scene ${state.scene.id} (${state.index + 1} of ` +
    `${state.scenes.length}) from ${state.scene.recording}, KB: ${state.scene.kb_source}` +
    (state.scene.ground_truth ? " (simulated)" : "");
  resetForm();
  renderImage();
  renderKB();
  renderLists();
}

function resetForm() {
  $("sentence").value = "";
  $("lf").value = "";
  $("lf").className = "";
  state.grounding = new Set();
  state.proposal = null;
  state.lfValid = false;
  state.editing = null;
  note("proposal", "");
  note("lf-status", "");
  renderGrounding();
}

function currentImage() {
  return state.scene.images.find((im) => im.kind === state.kind) || null;
}

function renderImage() {
  const im = currentImage();
  const svg = $("overlay");
  clear(svg);
  if (!im) { $("image").removeAttribute("src"); return; }
  $("image").src = im.url;
  svg.setAttribute("viewBox", `0 0 ${im.width} ${im.height}`);
  // large boxes first, so that a small object in front stays clickable
  const boxes = [...im.boxes].sort((a, b) => area(b.box) - area(a.box));
  const ns = "http://www.w3.org/2000/svg";
  for (const b of boxes) {
    const [x0, y0, x1, y1] = b.box;
    const r = document.createElementNS(ns, "rect");
    r.setAttribute("x", x0); r.setAttribute("y", y0);
    r.setAttribute("width", x1 - x0); r.setAttribute("height", y1 - y0);
    r.dataset.id = String(b.id);
    r.setAttribute("id", `box-${b.id}`);
    r.addEventListener("click", () => toggle(b.id));
    svg.appendChild(r);
    const t = document.createElementNS(ns, "text");
    t.setAttribute("x", x0 + 4);
    t.setAttribute("y", y0 + Math.max(14, im.height / 30));
    t.setAttribute("font-size", Math.max(14, im.height / 30));
    t.textContent = String(b.id);
    svg.appendChild(t);
  }
  renderGrounding();
}

function area(box) { return (box[2] - box[0]) * (box[3] - box[1]); }

function renderKB() {
  const body = $("kb").tBodies[0];
  clear(body);
  for (const o of state.scene.objects) {
    const tr = body.insertRow();
    tr.id = `kb-${o.id}`;
    const rel = Object.entries(o.relations).map(([r, ids]) => `${r} ${ids.join(",")}`);
    [String(o.id), o.name, o.categories.join(", "), rel.join("; ")].forEach((text) => {
      tr.insertCell().textContent = text;
    });
    tr.addEventListener("click", () => toggle(o.id));
  }
}

function renderLists() {
  const others = $("others");
  clear(others);
  for (const s of state.scene.others) {
    const li = document.createElement("li");
    li.textContent = s;
    li.addEventListener("click", () => { $("sentence").value = s; proposeNow(); });
    others.appendChild(li);
  }
  const mine = $("mine");
  clear(mine);
  for (const d of state.scene.descriptions) {
    const li = document.createElement("li");
    li.textContent = `[${d.status}] ${d.sentence} → ${d.lf || "(no LF)"} {${d.grounding.join(", ")}}`;
    li.title = "click to edit";
    li.addEventListener("click", () => edit(d));
    mine.appendChild(li);
  }
}

function edit(d) {
  resetForm();
  state.editing = d.id;
  $("sentence").value = d.sentence;
  $("lf").value = d.lf;
  state.grounding = new Set(d.grounding);
  if (d.proposal_lf) state.proposal = {lf: d.proposal_lf, grounding: d.proposal_grounding || []};
  note("proposal", `editing ${d.id} (saving replaces it)`);
  renderGrounding();
}

function renderGrounding() {
  const proposed = new Set(state.proposal ? state.proposal.grounding : []);
  document.querySelectorAll("#overlay rect").forEach((r) => {
    const id = Number(r.dataset.id);
    r.classList.toggle("selected", state.grounding.has(id));
    r.classList.toggle("proposed", proposed.has(id));
  });
  document.querySelectorAll("#kb tbody tr").forEach((tr) => {
    tr.classList.toggle("selected", state.grounding.has(Number(tr.id.slice(3))));
  });
  const g = $("grounding");
  clear(g);
  const ids = [...state.grounding].sort((a, b) => a - b);
  if (!ids.length) g.textContent = "{} (nothing)";
  for (const id of ids) {
    const o = state.scene ? state.scene.objects.find((x) => x.id === id) : null;
    const chip = document.createElement("span");
    chip.className = "chip";
    chip.textContent = o ? `${id} ${o.name}` : String(id);
    g.appendChild(chip);
  }
}

function toggle(id) {
  if (state.grounding.has(id)) state.grounding.delete(id); else state.grounding.add(id);
  renderGrounding();
}

// ------------------------------------------------------------------ parser and LF
async function proposeNow() {
  const sentence = $("sentence").value.trim();
  if (!sentence || !state.scene) return;
  try {
    const p = await api("/api/propose", {scene_id: state.scene.id, sentence});
    state.proposal = p.lf ? p : null;
    if (p.lf) {
      $("lf").value = p.lf;
      state.grounding = new Set(p.grounding);
      state.lfValid = !p.reason;
      $("lf").className = p.reason ? "bad" : "good";
      note("proposal", `parser (${p.act}${p.complete ? "" : ", incomplete: skipped " +
        p.skipped_content.join(", ")}): {${p.grounding.join(", ")}}` +
        (p.reason ? ` — ${p.reason}` : "") +
        (p.warnings.length ? ` — ${p.warnings.join("; ")}` : ""), Boolean(p.reason));
    } else {
      note("proposal", `no proposal: ${p.reason}; type the logical form`, true);
    }
    renderGrounding();
  } catch (err) {
    note("proposal", err.message, true);
  }
}

async function checkLF() {
  const lf = $("lf").value;
  const seq = ++state.checkSeq;
  if (!lf.trim()) { state.lfValid = false; $("lf").className = ""; note("lf-status", ""); return; }
  try {
    const c = await api("/api/check", {scene_id: state.scene.id, lf});
    if (seq !== state.checkSeq) return;
    state.lfValid = true;
    $("lf").className = "good";
    state.grounding = new Set(c.grounding);
    note("lf-status", `valid; grounds to {${c.grounding.join(", ")}}` +
      (c.warnings.length ? ` — ${c.warnings.join("; ")}` : ""));
    renderGrounding();
  } catch (err) {
    if (seq !== state.checkSeq) return;
    state.lfValid = false;
    $("lf").className = "bad";
    note("lf-status", err.message, true);
  }
}

let checkTimer = null;
function scheduleCheck() {
  clearTimeout(checkTimer);
  checkTimer = setTimeout(checkLF, 250);
}

// ------------------------------------------------------------------ saving
async function save(status, advance) {
  if (!state.scene || !state.annotator) return;
  const sentence = $("sentence").value.trim();
  if (!sentence) { note("saved", "write a description first", true); return; }
  // the server checks the logical form again and says what is wrong with it
  const body = {
    annotator: state.annotator, scene_id: state.scene.id, sentence, status,
    lf: $("lf").value, grounding: [...state.grounding].sort((a, b) => a - b),
    time: new Date().toISOString(),
  };
  if (state.editing) body.id = state.editing;
  if (state.proposal) {
    body.proposal_lf = state.proposal.lf;
    body.proposal_grounding = state.proposal.grounding;
  }
  try {
    const r = await api("/api/descriptions", body);
    note("saved", `saved ${r.description.id} (${r.description.status})`);
    await refreshProgress();
    if (advance && state.index + 1 < state.scenes.length) await show(state.index + 1);
    else await show(state.index);
    note("saved", `saved ${r.description.id} (${r.description.status})`);
  } catch (err) {
    note("saved", err.message, true);
  }
}

// ------------------------------------------------------------------ wiring
function inField(ev) {
  const t = ev.target;
  return t instanceof HTMLInputElement || t instanceof HTMLTextAreaElement ||
    t instanceof HTMLSelectElement;
}

document.addEventListener("keydown", (ev) => {
  if (ev.ctrlKey && ev.key === "Enter") { ev.preventDefault(); save("confirmed", true); return; }
  if (ev.ctrlKey && (ev.key === "s" || ev.key === "S")) { ev.preventDefault(); save("confirmed", false); return; }
  if (ev.ctrlKey && ev.key === "Delete") { ev.preventDefault(); save("rejected", true); return; }
  if (ev.altKey && ev.key === "ArrowRight") { ev.preventDefault(); show(state.index + 1); return; }
  if (ev.altKey && ev.key === "ArrowLeft") { ev.preventDefault(); show(state.index - 1); return; }
  if (ev.key === "Escape") { document.activeElement.blur(); return; }
  if (inField(ev) || ev.ctrlKey || ev.altKey || ev.metaKey) return;
  if (/^[1-9]$/.test(ev.key)) { toggle(Number(ev.key)); ev.preventDefault(); }
  if (ev.key === "i" && state.scene) {
    const kinds = state.scene.images.map((im) => im.kind);
    state.kind = kinds[(kinds.indexOf(state.kind) + 1) % kinds.length];
    $("image-kind").value = state.kind;
    renderImage();
  }
});

$("sentence").addEventListener("keydown", (ev) => {
  if (ev.key === "Enter" && !ev.shiftKey && !ev.ctrlKey) { ev.preventDefault(); proposeNow(); }
});
$("lf").addEventListener("input", scheduleCheck);
$("lf").addEventListener("keydown", (ev) => {
  if (ev.key === "Enter" && !ev.ctrlKey) { ev.preventDefault(); clearTimeout(checkTimer); checkLF(); }
});
$("describe").addEventListener("submit", (ev) => { ev.preventDefault(); save("confirmed", true); });
$("save").addEventListener("click", () => save("confirmed", false));
$("reject").addEventListener("click", () => save("rejected", true));
$("prev").addEventListener("click", () => show(state.index - 1));
$("next").addEventListener("click", () => show(state.index + 1));
$("scene-select").addEventListener("change", (ev) => show(Number(ev.target.value)));
$("image-kind").addEventListener("change", (ev) => { state.kind = ev.target.value; renderImage(); });
$("start").addEventListener("click", start);
$("annotator").addEventListener("keydown", (ev) => { if (ev.key === "Enter") start(); });

const remembered = localStorage.getItem("kejia-annotator");
if (remembered) { $("annotator").value = remembered; start(); }
