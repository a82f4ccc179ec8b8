"""The live deck in JupyterLab: a contents manager that lets jupyterlab-slideshow show every cell.

jupyterlab-slideshow (the live deck, toolbar "Toggle Deck") hides every cell
whose ``slide_type`` is ``"-"``, the value nbformat and nbconvert use for "same
slide as the cell above", which every figure and widget cell of the series
carries. :class:`DeckContentsManager` hands JupyterLab the notebooks without
those ``"-"`` (the deck then shows the cells) and writes ``"-"`` back on save,
so the files on disk do not change. ``make setup`` turns it on for the
project's environment. The offline decks are :mod:`flappy.slides`'s.
"""

from __future__ import annotations

try:
    from jupyter_server.services.contents.largefilemanager import AsyncLargeFileManager
except ImportError:  # the package alone, without the dev tools: no server, nothing to fix
    AsyncLargeFileManager = None

if AsyncLargeFileManager is not None:

    class DeckContentsManager(AsyncLargeFileManager):
        """JupyterLab's file manager, with ``slide_type: "-"`` hidden from the browser (see the module's docstring).

        Turn it on with ``--ServerApp.contents_manager_class=flappy.live_deck.DeckContentsManager``.
        """

        async def get(self, path, content=True, type=None, format=None, **kwargs):
            model = await super().get(path, content=content, type=type, format=format, **kwargs)
            if model.get("type") == "notebook" and model.get("content"):
                for cell in model["content"]["cells"]:
                    show = cell["metadata"].get("slideshow", {})
                    if show.get("slide_type") == "-":
                        del show["slide_type"]
            return model

        async def save(self, model, path=""):
            if model.get("type") == "notebook" and model.get("content"):
                cells = model["content"].get("cells", [])
                if any("slideshow" in cell.get("metadata", {}) for cell in cells):
                    for cell in cells:
                        cell.setdefault("metadata", {}).setdefault("slideshow", {}).setdefault("slide_type", "-")
            return await super().save(model, path)
