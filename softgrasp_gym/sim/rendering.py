"""One ``mujoco.Renderer`` per compiled model, for whatever renders a changing scene.

Tasks recompile their scene when the object changes (one compiled model per object), and a
renderer is bound to one model, so each renderer user (the env's ``rgb_array`` view, the
PettingZoo env's, the depth camera) keeps a :class:`ModelRenderer`: the GL renderer is made
on first use, made again when the model changes, closed by :meth:`ModelRenderer.close`, and
never pickled (GL contexts do not pickle; a copy makes its own on first use).
"""

from __future__ import annotations

import mujoco


class ModelRenderer:
    """A ``mujoco.Renderer`` of ``height`` x ``width`` for the model in hand (``depth``:
    with depth rendering enabled)."""

    def __init__(self, height: int, width: int, *, depth: bool = False) -> None:
        self.height, self.width, self.depth = height, width, depth
        self._renderer: mujoco.Renderer | None = None

    def get(self, model: mujoco.MjModel) -> mujoco.Renderer:
        """The renderer of ``model`` (made now if there is none yet or it was for another model)."""
        if self._renderer is None or self._renderer.model is not model:
            self.close()
            self._renderer = mujoco.Renderer(model, self.height, self.width)
            if self.depth:
                self._renderer.enable_depth_rendering()
        return self._renderer

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
