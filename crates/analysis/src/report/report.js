// rpod report: draws each table from its JSON (every value in full), 50 rows a page, sorted by a
// click on a header (again: the other way), narrowed by the filters above it.
"use strict";
(function () {
  const PAGE = 50;
  function fmt(v) {
    if (v === null) return "–";
    if (Array.isArray(v)) return v.map(fmt).join(", ");
    if (typeof v !== "number") return String(v);
    if (Number.isInteger(v)) return String(v);
    const a = Math.abs(v);
    if (a !== 0 && (a < 1e-3 || a >= 1e7)) return v.toExponential(4);
    return String(Number(v.toPrecision(6)));
  }
  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function table(root) {
    const t = JSON.parse(document.getElementById(root.id + "-data").textContent);
    const cols = t.columns;
    const idx = (n) => cols.findIndex((c) => c.name === n);
    let rows = t.rows.map((r, i) => ({ r: r, i: i }));
    const state = { sort: null, desc: false, page: 0, all: false, moved: false, choice: {}, lo: null, hi: null };
    const bar = el("div", { class: "controls" });
    for (const name of t.choices) {
      const k = idx(name);
      const values = [...new Set(t.rows.map((r) => r[k]))].filter((v) => v !== null)
        .sort((a, b) => (typeof a === "number" && typeof b === "number" ? a - b : String(a) < String(b) ? -1 : 1));
      if (values.length < 2) continue;
      const s = el("select", { "data-filter": name });
      s.appendChild(el("option", { value: "" }, "every " + name));
      for (const v of values) s.appendChild(el("option", { value: String(v) }, String(v)));
      s.onchange = () => { state.choice[name] = s.value; state.page = 0; draw(); };
      bar.appendChild(s);
    }
    if (t.range !== null && idx(t.range) >= 0) {
      for (const side of ["lo", "hi"]) {
        const inp = el("input", { type: "number", step: "any", "data-range": side,
          placeholder: t.range + (side === "lo" ? " ≥" : " ≤") });
        inp.oninput = () => {
          const v = Number(inp.value);
          state[side] = inp.value === "" || !Number.isFinite(v) ? null : v;
          state.page = 0;
          draw();
        };
        bar.appendChild(inp);
      }
    }
    if (Object.keys(t.marked).length) {
      const lab = el("label", {});
      const cb = el("input", { type: "checkbox", "data-moved": "1" });
      cb.onchange = () => { state.moved = cb.checked; state.page = 0; draw(); };
      lab.appendChild(cb);
      lab.appendChild(document.createTextNode(" moved only"));
      bar.appendChild(lab);
    }
    if (cols.some((c) => !c.shown)) {
      const lab = el("label", {});
      const cb = el("input", { type: "checkbox", "data-all": "1" });
      cb.onchange = () => { state.all = cb.checked; draw(); };
      lab.appendChild(cb);
      lab.appendChild(document.createTextNode(" every column"));
      bar.appendChild(lab);
    }
    const count = el("span", { class: "count" });
    bar.appendChild(count);
    root.appendChild(bar);
    const wrap = el("div", { class: "scroll" });
    const tab = el("table", {});
    wrap.appendChild(tab);
    root.appendChild(wrap);
    const pager = el("div", { class: "pager" });
    root.appendChild(pager);
    function kept() {
      const r = idx(t.range);
      return rows.filter((x) => {
        for (const name in state.choice) {
          const want = state.choice[name];
          if (want !== "" && String(x.r[idx(name)]) !== want) return false;
        }
        if (state.moved && t.marked[String(x.i)] === undefined) return false;
        const v = r >= 0 ? x.r[r] : null;
        if (r >= 0 && state.lo !== null && (v === null || !(v >= state.lo))) return false;
        if (r >= 0 && state.hi !== null && (v === null || !(v <= state.hi))) return false;
        return true;
      });
    }
    function draw() {
      const shown = cols.map((c, k) => k).filter((k) => state.all || cols[k].shown);
      let list = kept();
      if (state.sort !== null) {
        const k = state.sort, d = state.desc ? -1 : 1;
        list = list.slice().sort((a, b) => {
          const x = a.r[k], y = b.r[k];
          if (x === y) return a.i - b.i;
          if (x === null) return 1;
          if (y === null) return -1;
          return (x < y ? -1 : 1) * d;
        });
      }
      const pages = Math.max(1, Math.ceil(list.length / PAGE));
      state.page = Math.min(state.page, pages - 1);
      tab.textContent = "";
      const head = el("tr", {});
      for (const k of shown) {
        const c = cols[k];
        const th = el("th", { "data-col": c.name, title: c.meaning + (c.unit ? " (" + c.unit + ")" : "") },
          c.name + (state.sort === k ? (state.desc ? " ▼" : " ▲") : ""));
        th.onclick = () => {
          if (state.sort === k) state.desc = !state.desc;
          else { state.sort = k; state.desc = false; }
          state.page = 0;
          draw();
        };
        head.appendChild(th);
      }
      if (Object.keys(t.marked).length) head.appendChild(el("th", {}, "moved"));
      const thead = el("thead", {});
      thead.appendChild(head);
      tab.appendChild(thead);
      const body = el("tbody", {});
      for (const x of list.slice(state.page * PAGE, (state.page + 1) * PAGE)) {
        const why = t.marked[String(x.i)];
        const tr = el("tr", { "data-row": String(x.i) });
        if (why !== undefined) tr.className = "moved";
        for (const k of shown) {
          const v = x.r[k];
          const td = el("td", { "data-v": v === null ? "" : String(v) }, fmt(v));
          if (typeof v === "number") td.className = "num";
          tr.appendChild(td);
        }
        if (Object.keys(t.marked).length) tr.appendChild(el("td", {}, why || ""));
        body.appendChild(tr);
      }
      tab.appendChild(body);
      count.textContent = list.length + " of " + rows.length + " rows";
      pager.textContent = "";
      if (pages > 1) {
        const prev = el("button", { "data-page": "prev" }, "‹ previous");
        prev.onclick = () => { state.page = Math.max(0, state.page - 1); draw(); };
        const next = el("button", { "data-page": "next" }, "next ›");
        next.onclick = () => { state.page = Math.min(pages - 1, state.page + 1); draw(); };
        pager.appendChild(prev);
        pager.appendChild(el("span", {}, " page " + (state.page + 1) + " of " + pages + " "));
        pager.appendChild(next);
      }
    }
    draw();
  }
  for (const root of document.querySelectorAll("div.rt")) table(root);
  document.body.setAttribute("data-ready", "1");
})();
