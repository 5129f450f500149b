"""Render modes of the environments (light: the drawing in :mod:`crane_env.envs.render` loads
on the first frame).

``"rgb_array"``: :meth:`render` returns the frame (a ``(360, 480, 3)`` uint8 array; a list of
them, one per sub-environment, from the vector env). ``"human"``: every reset and step shows
the frame in a matplotlib window and :meth:`render` returns None; on a machine without a
display it warns once and the environment runs on.
"""

from __future__ import annotations

from typing import Any

#: the modes the environments render in (None: no rendering)
RENDER_MODES = ("rgb_array", "human")


def check_render_mode(render_mode: Any, modes=RENDER_MODES) -> str | None:
    """``render_mode`` if it is None or one of ``modes``; else ``ValueError`` listing them."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode {render_mode!r} is not supported; modes: None"
                         + "".join(f", {m!r}" for m in modes))
    return render_mode


def render_metadata(metadata: dict, control_period: float) -> dict:
    """``metadata`` with ``render_fps`` matching the control period (one frame per step)."""
    return {**metadata, "render_fps": 1.0 / control_period}


class RenderMixin:
    """``render()`` over ``self.task`` for an env with ``render_mode`` (env ``index`` of the
    batch; the vector envs render every sub-environment)."""

    render_mode: str | None
    _human_view = None

    def _frames(self, rows) -> list:
        from crane_env.envs.render import render_frame

        return [render_frame(self.task, i) for i in rows]

    def _show_human(self) -> None:
        """Called by reset and step in ``"human"`` mode: show sub-environment 0's frame."""
        if self._human_view is None:
            from crane_env.envs.render import HumanView

            self._human_view = HumanView(type(self).__name__)
        if not self._human_view.disabled:
            self._human_view.show(self._frames([0])[0])

    def _close_view(self) -> None:
        if self._human_view is not None:
            self._human_view.close()
            self._human_view = None


class SingleEnvRendering(RenderMixin):
    """``render()`` and ``close()`` of the single (``n = 1``) environments."""

    def render(self):
        """``"rgb_array"``: the frame (:func:`crane_env.envs.render.render_frame`); else None
        (``"human"`` shows the frames at every reset and step)."""
        if self.render_mode == "rgb_array":
            return self._frames([0])[0]
        return None

    def close(self):
        self._close_view()
        super().close()


__all__ = ["RENDER_MODES", "RenderMixin", "SingleEnvRendering", "check_render_mode",
           "render_metadata"]
