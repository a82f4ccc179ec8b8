/* flappy-deck: the series' fixes to jupyterlab-slideshow's live deck (see ../README.md).
 *
 * A module-federation container written by hand, so that no build step is needed:
 * JupyterLab loads this file, calls init(shareScope) and then get("./extension"),
 * whose module exports one plugin. The plugin needs no service but the app itself
 * (its shell, commands and key bindings) and the page.
 */
(function () {
  "use strict";
  var NAME = "flappy-deck";
  // jupyterlab-slideshow's own selector for its keys (a notebook in the deck, in command mode), made
  // more specific, so that these bindings win over the deck's and the notebook's for the same keys
  var IN_DECK = "body[data-jp-deck-mode='presenting'] .jp-Deck .jp-Notebook.jp-mod-commandMode:not(.jp-mod-readWrite) :focus";
  var STEPS = {
    forward: {direction: "forward"}, back: {direction: "back"}, down: {direction: "down"}, up: {direction: "up"},
    next: {direction: "down", alternate: "forward"}, previous: {direction: "up", alternate: "back"},
  };
  var STEP_KEYS = [["ArrowRight", "forward"], ["ArrowLeft", "back"], ["ArrowDown", "down"], ["ArrowUp", "up"],
                   ["Space", "next"], ["Shift Space", "previous"], ["PageDown", "next"], ["PageUp", "previous"]];
  var HERE = document.currentScript ? document.currentScript.src : "";

  function presenting() {
    return document.body.dataset.jpDeckMode === "presenting";
  }

  function currentNotebook(app) {
    var widget = app.shell.currentWidget;
    if (widget && widget.content && widget.context && typeof widget.content.activeCellIndex === "number") {
      return widget;
    }
    return null;
  }

  function addStyle() {
    var link = document.createElement("link");
    link.rel = "stylesheet";
    link.href = new URL("deck.css", HERE || window.location.href).href;
    document.head.appendChild(link);
  }

  function addBlank(app) {
    var blank = document.createElement("div");
    blank.id = "flappy-deck-blank";
    document.body.appendChild(blank);
    app.commands.addCommand("flappy-deck:blank", {
      label: "Black the screen out (again: back to the slide)",
      execute: function () { blank.classList.toggle("flappy-deck-mod-shown"); },
    });
    // any key that changes the slide shows it again, as a presentation program does
    document.addEventListener("keydown", function (event) {
      if (event.key !== "b" && event.key !== "B" && event.key !== ".") {
        blank.classList.remove("flappy-deck-mod-shown");
      }
    }, true);
  }

  function onScreen() {
    var cells = document.querySelectorAll(".jp-Deck .jp-Cell");
    var shown = [];
    Array.prototype.forEach.call(cells, function (cell, i) {
      if (cell.classList.contains("jp-deck-mod-onscreen") && cell.classList.contains("jp-deck-mod-visible")) {
        shown.push(i);
      }
    });
    return shown.join(" ");
  }

  function nextFrame() {
    return new Promise(function (done) { window.setTimeout(done, 30); });
  }

  async function step(app, args) {
    var panel = currentNotebook(app);
    var before = onScreen();
    for (var tries = 0; tries < 6; tries++) {
      var index = panel ? panel.content.activeCellIndex : -1;
      await app.commands.execute("deck:go", args);
      await nextFrame();
      if (onScreen() !== before || !panel || panel.content.activeCellIndex === index) {
        return;  // something new is on screen, or the deck is at its end
      }
    }
  }

  function addKeys(app) {
    var commands = app.commands;
    commands.addCommand("flappy-deck:nothing", {
      label: "Nothing (a key that would edit the notebook or reload the page, in the deck)",
      execute: function () {},
    });
    // Every key press that steps shows something new: the deck's own step can move only its cell
    // marker (onto a figure's cell, already on screen), then this steps again.
    commands.addCommand("flappy-deck:step", {
      label: "Step through the deck to the next change on screen",
      execute: function (args) { return step(app, STEPS[args.step] || STEPS.next); },
    });
    // the arrows and Space as in the deck; a presenter remote's PageDown / PageUp like Space / Shift+Space
    STEP_KEYS.forEach(function (pair) {
      commands.addKeyBinding({command: "flappy-deck:step", args: {step: pair[1]}, keys: [pair[0]], selector: IN_DECK});
    });
    // a remote's blank-screen key: B or .
    ["B", "."].forEach(function (key) {
      commands.addKeyBinding({command: "flappy-deck:blank", keys: [key], selector: IN_DECK});
    });
    // keys that would change the notebook on the projector (or reload the page: F5 is a remote's "start")
    var inert = [["A"], ["X"], ["C"], ["V"], ["Shift V"], ["D", "D"], ["Z"], ["Shift Z"], ["M"], ["Y"], ["R"],
                 ["Shift M"], ["Enter"], ["Shift Enter"], ["Accel Enter"], ["Alt Enter"], ["F5"], ["Shift F5"],
                 ["1"], ["2"], ["3"], ["4"], ["5"], ["6"], ["Shift ArrowUp"], ["Shift ArrowDown"], ["Accel A"],
                 ["Accel Shift Enter"], ["I", "I"], ["0", "0"]];
    inert.forEach(function (keys) {
      commands.addKeyBinding({command: "flappy-deck:nothing", keys: keys, selector: IN_DECK});
    });
  }

  function widgetClicks() {
    // A press on a widget would also make its cell the notebook's active cell, and the deck then
    // re-lays the slide out between the press and the release: the first click on Play was lost.
    // The press stays with the widget (its own handlers, deeper down, have run by then).
    ["mousedown", "pointerdown", "focusin"].forEach(function (kind) {
      window.addEventListener(kind, function (event) {
        var widget = presenting() && event.target.closest && event.target.closest(".jp-Deck .jupyter-widgets");
        if (widget) {
          widget.addEventListener(kind, function (e) { e.stopPropagation(); }, {once: true});
        }
      }, true);
    });
  }

  function sliderKeys(app) {
    // A click on a slider's track moves its handle but leaves the keyboard on the cell, where
    // the deck takes the arrows. Give the handle the keyboard: the slider then handles the
    // arrows (and marks them handled, so that JupyterLab's shortcuts leave them alone).
    document.addEventListener("pointerup", function (event) {
      if (!presenting() || !event.target.closest) {
        return;
      }
      var slider = event.target.closest(".jp-Deck .widget-slider, .jp-Deck .jupyter-widgets.widget-hslider");
      var handle = slider && slider.querySelector(".noUi-handle, [role=slider]");
      if (handle) {
        handle.focus({preventScroll: true});
      }
    }, true);
    // A widget with the keyboard keeps the arrows (no slide change while aiming a slider); the
    // remote's PageDown / PageUp still change the slide (a slider would take them as big steps).
    document.body.addEventListener("keydown", function (event) {
      if (presenting() && event.target.closest && event.target.closest(".jp-Deck .jupyter-widgets") &&
          /^Arrow/.test(event.key)) {
        event.stopPropagation();
      }
    }, false);
    window.addEventListener("keydown", function (event) {
      if (!presenting() || !event.target.closest || !event.target.closest(".jp-Deck .jupyter-widgets") ||
          (event.key !== "PageDown" && event.key !== "PageUp") || event.altKey || event.ctrlKey || event.metaKey) {
        return;
      }
      event.preventDefault();
      event.stopPropagation();
      void step(app, event.key === "PageDown" ? STEPS.next : STEPS.previous);
    }, true);
  }

  function followAndSave(app) {
    if (!("BroadcastChannel" in window)) {
      return;
    }
    var channel = new BroadcastChannel(NAME);
    var sent = null;
    var wasPresenting = false;
    // The projector's window (in the deck) says where it is, and when its notebook holds the
    // outputs of this session; another window on the same notebook (the notes) follows.
    window.setInterval(function () {
      var panel = currentNotebook(app);
      var now = presenting();
      if (panel && now && !wasPresenting && panel.context.model.dirty) {
        // Run All's outputs, saved once as the deck starts: another window can then show the widgets
        panel.context.save().then(function () {
          channel.postMessage({kind: "saved", path: panel.context.path});
        });
      }
      wasPresenting = now;
      if (!panel || !now) {
        return;
      }
      var where = panel.context.path + "#" + panel.content.activeCellIndex;
      if (where !== sent) {
        sent = where;
        channel.postMessage({kind: "slide", path: panel.context.path, index: panel.content.activeCellIndex});
      }
    }, 200);
    channel.onmessage = function (message) {
      var data = message.data || {};
      var panel = currentNotebook(app);
      if (presenting() || !panel || panel.context.path !== data.path) {
        return;
      }
      if (data.kind === "saved" && !panel.context.model.dirty) {
        void panel.context.revert();
      } else if (data.kind === "slide") {
        var notebook = panel.content;
        notebook.activeCellIndex = data.index;
        if (notebook.scrollToItem) {
          void notebook.scrollToItem(data.index, "start");
        } else if (notebook.activeCell) {
          notebook.activeCell.node.scrollIntoView({block: "start"});
        }
      }
    };
  }

  function pictureFallback(app) {
    // A notebook opened before Run All: its saved outputs name widgets the new kernel does not
    // have, and the widget renderer says "model not found". The series' widgets also save their
    // opening picture (image/png, flappy.widget_canvas.Demo): show it instead, until Run All.
    window.setInterval(function () {
      var panel = currentNotebook(app);
      if (!panel) {
        return;
      }
      panel.content.widgets.forEach(function (cell) {
        var area = cell.outputArea;
        if (!area || !area.model) {
          return;
        }
        for (var i = 0; i < area.model.length && i < area.widgets.length; i++) {
          var data = area.model.get(i).data || {};
          var node = area.widgets[i].node.querySelector(".jp-OutputArea-output");
          if (!data["image/png"] || !node || node.querySelector(".flappy-deck-picture") ||
              !/^(Error displaying widget|Loading widget)/.test(node.textContent.trim())) {
            continue;
          }
          var img = document.createElement("img");
          img.className = "flappy-deck-picture";
          img.alt = "the widget's opening picture (Run All to drag it)";
          img.src = "data:image/png;base64," + String(data["image/png"]).replace(/\n/g, "");
          node.textContent = "";
          node.appendChild(img);
        }
      });
    }, 500);
  }

  function deckStartsOff(app) {
    // The deck saves "active" when it starts and reopens on it, in the next notebook too (before
    // its kernel has run) and in a second window. A deck that opens before the lecturer has
    // pressed a key or clicked is closed: JupyterLab starts with the deck off.
    var acted = false;
    var opened = Date.now();
    ["keydown", "pointerdown"].forEach(function (kind) {
      document.addEventListener(kind, function (event) { if (event.isTrusted) { acted = true; } }, true);
    });
    var watch = new MutationObserver(function () {
      if (acted || Date.now() - opened > 60000) {
        watch.disconnect();
      } else if (presenting()) {
        void app.commands.execute("deck:stop");
      }
    });
    watch.observe(document.body, {attributes: true, attributeFilter: ["data-jp-deck-mode"]});
  }

  var plugin = {
    id: NAME + ":plugin",
    description: "The series' fixes to jupyterlab-slideshow's live deck.",
    autoStart: true,
    requires: [],
    activate: function (app) {
      addStyle();
      addBlank(app);
      addKeys(app);
      sliderKeys(app);
      widgetClicks();
      followAndSave(app);
      pictureFallback(app);
      deckStartsOff(app);
    },
  };

  window._JUPYTERLAB = window._JUPYTERLAB || {};
  window._JUPYTERLAB[NAME] = {
    init: function () {},  // nothing to share: the plugin uses only the app it is given
    get: function (module) {
      if (module !== "./extension") {
        return Promise.reject(new Error(NAME + " has no module " + module));
      }
      return Promise.resolve(function () { return {__esModule: true, default: [plugin]}; });
    },
  };
})();
