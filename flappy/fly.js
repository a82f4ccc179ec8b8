// Fly it yourself: the front end of flappy/fly.py, an anywidget module (https://anywidget.dev).
//
// One physics: this runs the clock and draws; the kernel's FlappyBirdEnv steps the flight.
// Every tick it sends the pilot's target unless IN_FLIGHT steps are out unanswered (a late reply
// skips ticks, it never queues more than that); each reply is a scene: the bird's y, the pipes on
// screen, step, score. Two steps in flight keep the pace at the clock's while a reply takes up to
// two ticks (JupyterLab's kernel-to-page leg alone took 43 ms here), and bound what can lag behind
// the pointer to two steps: nothing piles up after the pointer stops.
// The geometry and colours come from Python (model "constants"), never retyped here.

function render({ model, el }) {
  const C = model.get("constants");
  const view = Math.random().toString(36).slice(2);  // which view runs the clock: the one that started
  const ratio = window.devicePixelRatio || 1;
  const root = document.createElement("div");
  const canvas = document.createElement("canvas");
  canvas.width = C.width * ratio;
  canvas.height = C.height * ratio;
  canvas.tabIndex = 0;  // a click gives it the keyboard: Up/Down, W/S and Space
  canvas.className = "flappy-fly-canvas";
  // the game's own size, shrinking to fit a narrow cell, never stretching
  canvas.style.cssText = `display:block;width:${C.width}px;max-width:100%;height:auto;cursor:crosshair;` +
    "touch-action:none;outline:3px solid transparent;outline-offset:-3px";
  const bar = document.createElement("div");
  bar.style.cssText = "display:flex;align-items:center;gap:12px;margin:6px 0;font-size:16px";
  const restart = document.createElement("button");
  restart.className = "jupyter-button flappy-fly-restart";
  restart.style.cssText = "font-size:16px;height:32px;padding:0 14px;flex:none;white-space:nowrap;width:auto";
  const status = document.createElement("span");
  status.className = "flappy-fly-status";
  status.style.cssText = "min-width:0;overflow-wrap:anywhere";
  bar.append(restart, status);
  root.append(canvas, bar);
  el.appendChild(root);
  const ctx = canvas.getContext("2d");

  let scene = model.get("scene");
  let target = scene.y / C.height;  // until the pointer moves: where the bird is
  let flying = false;  // this view runs the clock of a flight
  const IN_FLIGHT = 2;  // steps sent whose replies have not come, at most
  let pending = 0;  // messages out whose replies have not come
  let missed = false;  // a tick found IN_FLIGHT steps out: it is taken when a reply comes, not queued
  let clock = null;
  let frame = null;  // a picture is due at the next animation frame: one per frame, however many events came
  let moved = false;  // the target line moved since the last picture (for the trace)
  const trace = () => window.flappyFlyTrace;  // set by benchmarks/bench_fly.py: what happened when

  function text(lines, x, y, size, align) {
    ctx.font = `bold ${size}px sans-serif`;
    ctx.textAlign = align;
    if (!lines.length) return;
    // a pale panel keeps the words legible over the pipes (an outline round each glyph costs far more)
    const width = Math.max(...lines.map((line) => ctx.measureText(line).width)) + size;
    const left = align === "center" ? x - width / 2 : x - size / 2;
    ctx.fillStyle = "rgba(255, 255, 255, 0.65)";
    ctx.fillRect(left, y - 1.1 * size, width, (lines.length + 0.3) * size * 1.3);
    ctx.fillStyle = "#111";
    lines.forEach((line, i) => ctx.fillText(line, x, y + i * size * 1.3));
  }

  function pipe(x, gaps) {
    // rows further than drawn_gap_half from every gap centre are pipe, as flappy.plots.screen draws them
    const left = Math.trunc(x) - C.pipe_half_width, width = 2 * C.pipe_half_width;
    const openings = [...new Set(gaps)].sort((a, b) => a - b);
    let top = 0;
    for (const g of openings) {
      const end = Math.ceil(g - C.drawn_gap_half);
      if (end > top) ctx.fillRect(left, top, width, end - top);
      top = Math.max(top, Math.floor(g + C.drawn_gap_half) + 1);
    }
    if (top < C.height) ctx.fillRect(left, top, width, C.height - top);
  }

  function draw() {
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    ctx.fillStyle = C.sky;
    ctx.fillRect(0, 0, C.width, C.height);
    ctx.fillStyle = C.pipe;
    for (const [x, g1, g2] of scene.pipes) pipe(x, [g1, g2]);
    ctx.fillStyle = C.bird;
    ctx.beginPath();
    ctx.arc(C.bird_x + 0.5, scene.y + 0.5, C.bird_radius, 0, 2 * Math.PI);
    ctx.fill();
    const y = target * C.height;  // the target line: drawn at once, the bird follows on the next reply
    ctx.strokeStyle = C.line;
    ctx.lineWidth = 2;
    ctx.setLineDash([10, 6]);
    ctx.beginPath();
    ctx.moveTo(0, y);
    ctx.lineTo(C.width, y);
    ctx.stroke();
    ctx.setLineDash([]);
    const head = `step ${scene.step}   pipes passed ${scene.score}   seed ${scene.seed}`;
    let middle = [];
    if (scene.done) {
      middle = [`${scene.words} at step ${scene.step}`, `click or Space: fly again (seed ${scene.next_seed})`];
    } else if (!scene.running) {
      middle = ["click or press Space to fly", "the pointer's height is the bird's target",
                "(or Up/Down, W/S after a click)"];
    }
    text([head], 12, 30, 20, "left");
    text(middle, C.width / 2, C.height / 2 - 13 * middle.length, 26, "center");
    // only what changed is written into the page: a text change every step would re-lay the notebook out
    // the picture in words, between flights (at a crash: the cause and the step)
    set(canvas, "ariaLabel", scene.running ? `flying, seed ${scene.seed}` : [head, ...middle].join(", "));
    set(canvas.dataset, "step", String(scene.step));
    set(canvas.dataset, "done", scene.done ? "1" : "0");
    // a flight whose view is gone (its output re-rendered) is taken over here, not left hanging
    set(restart, "textContent", scene.running ? (flying ? `flying seed ${scene.seed}` : "fly here") :
      `Fly seed ${scene.next_seed}`);
    set(restart, "disabled", flying);
  }

  function set(object, key, value) {
    if (object[key] !== value) object[key] = value;
  }

  function send(message) {
    pending += 1;
    if (trace()) trace().push({ kind: "sent", step: scene.step, target: message.target, t: performance.now() });
    model.send(message);
  }

  function start() {
    if (!flying && pending === 0) send({ kind: "start", view });
  }

  function tick() {
    missed = flying && pending >= IN_FLIGHT;
    if (flying && pending < IN_FLIGHT) send({ kind: "step", target: Math.round(target * 1e4) / 1e4 });
  }

  function stop() {
    flying = false;
    missed = false;
    if (clock !== null) window.clearInterval(clock);
    clock = null;
  }

  function onMessage(message) {
    if (!message || message.kind !== "scene") return;
    pending = Math.max(pending - 1, 0);
    scene = message;
    if (scene.running && scene.driver === view) {
      flying = true;
      if (clock === null) clock = window.setInterval(tick, C.tick_ms);
    } else {
      stop();  // the flight ended, or another view runs its clock
    }
    if (trace()) trace().push({ kind: "reply", step: scene.step, t: performance.now() });
    paint();
    if (missed && scene.running) tick();  // a late reply: the skipped tick now, so the pace stays the clock's
  }

  function aim(y) {
    target = Math.min(1, Math.max(0, y));
    canvas.dataset.target = (Math.round(target * 1e4) / 1e4).toString();  // what the next step sends
    moved = true;
    paint();
  }

  function paint() {
    if (frame !== null) return;
    frame = requestAnimationFrame(() => {
      frame = null;
      draw();
      if (trace()) trace().push({ kind: "drawn", step: scene.step, moved, t: performance.now() });
      moved = false;
    });
  }

  canvas.addEventListener("pointermove", (event) => {
    const box = canvas.getBoundingClientRect();
    aim((event.clientY - box.top) / box.height);
    if (trace()) trace().push({ kind: "move", target: Math.round(target * 1e4) / 1e4, t: event.timeStamp });
  });
  const REFOCUS_MS = 500;  // how long after a click the canvas takes the keyboard back from its own cell
  let pressed = -Infinity;  // when the canvas was last clicked
  canvas.addEventListener("pointerdown", (event) => {
    pressed = event.timeStamp;
    canvas.focus({ preventScroll: true });
    start();
  });
  // the notebook may take the keyboard back as it activates the cell: take it again once the click is done
  canvas.addEventListener("click", () => canvas.focus({ preventScroll: true }));
  canvas.addEventListener("focus", () => { canvas.style.outlineColor = C.line; });
  canvas.addEventListener("blur", (event) => {
    canvas.style.outlineColor = "transparent";
    // ... also when it does so a moment later (the cell or the deck around the canvas focusing itself after the
    // click): not when the keyboard goes anywhere else, or long after the click
    const to = event.relatedTarget;
    if (to && to.contains(canvas) && event.timeStamp - pressed < REFOCUS_MS) {
      requestAnimationFrame(() => canvas.focus({ preventScroll: true }));
    }
  });
  canvas.addEventListener("keydown", (event) => {
    if (event.altKey || event.ctrlKey || event.metaKey) return;
    const key = event.key.toLowerCase();
    if (key === "arrowup" || key === "w") aim(target - C.key_step);
    else if (key === "arrowdown" || key === "s") aim(target + C.key_step);
    else if (key === " ") start();
    else return;
    event.preventDefault();  // no scrolling, and the deck does not step a slide as well
    event.stopPropagation();
  });
  restart.addEventListener("click", start);
  const onStatus = () => set(status, "textContent", model.get("status"));
  model.on("msg:custom", onMessage);
  model.on("change:status", onStatus);
  canvas.dataset.target = (Math.round(target * 1e4) / 1e4).toString();
  draw();
  onStatus();
  return () => {
    stop();
    if (frame !== null) cancelAnimationFrame(frame);
    model.off("msg:custom", onMessage);
    model.off("change:status", onStatus);
  };
}

export default { render };
