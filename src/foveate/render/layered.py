"""The layered foveated frame: each planned layer drawn with its own off-axis sub-frustum
of the same eye pose, then upsampled and blended, inner over outer, at display resolution.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import moderngl
import numpy as np

from foveate.foveation.planner import LayerPlan, PlannedLayer
from foveate.geometry import EyePose, PixelRect, View
from foveate.gpu.queries import PassQueries, measured
from foveate.gpu.targets import RenderTarget
from foveate.render.renderer import DrawStats, GBuffer, SceneRenderer, ViewPass
from foveate.render.shaders import shader_source
from foveate.render.temporal import TemporalResolver, jitter_offset, jittered_window

_MAX_OUTLINES = 8
# A layer's exact-size buffers are kept for this many recent sizes: an inner layer's size
# changes with its clipping at the window's edges, an outermost layer's with the config
# (a bench alternates several) and the window.
_SIZES_KEPT = 4
_OUTLINE_COLORS = (
    (1.0, 0.85, 0.1, 1.0),  # fovea: yellow
    (0.1, 0.9, 1.0, 1.0),  # central: cyan
    (1.0, 0.3, 0.9, 1.0),
    (0.4, 1.0, 0.3, 1.0),
)


@dataclass(frozen=True)
class LayerDraw:
    """What drawing one layer did: the plan's layer and the renderer's culling stats."""

    layer: PlannedLayer
    stats: DrawStats


@dataclass(frozen=True)
class _LayerJob:
    """One layer of one eye's frame, as drawn: its targets and its view pass."""

    index: int
    target: RenderTarget
    gbuffer: GBuffer
    geometry: ViewPass  # in the G-buffer
    shading: ViewPass  # the same view in the target
    jitter: tuple[float, float] | None  # sub-pixel offset when temporally accumulated


_Buffer = TypeVar("_Buffer", RenderTarget, GBuffer)


def _recently_used(
    cache: dict[tuple[tuple, tuple[int, int]], _Buffer],
    slot: tuple,
    size: tuple[int, int],
    make: Callable[[tuple[int, int]], _Buffer],
) -> _Buffer:
    """``cache[(slot, size)]``, made if missing; a slot keeps its ``_SIZES_KEPT`` most
    recently used sizes and releases the others."""
    buffer = cache.pop((slot, size), None) or make(size)
    cache[(slot, size)] = buffer  # dicts keep insertion order: this is now the newest
    for stale in [key for key in cache if key[0] == slot][:-_SIZES_KEPT]:
        cache.pop(stale).release()
    return buffer


class LayeredRenderer:
    """Draws layer plans for one or more eyes and composites each into a display image."""

    def __init__(self, renderer: SceneRenderer, near: float = 0.1, far: float = 1500.0) -> None:
        self.renderer = renderer
        self.ctx: moderngl.Context = renderer.ctx
        self.near, self.far = near, far
        # Inner layers' targets only grow; outermost layers' are exactly their size.
        self._layer_targets: dict[tuple[str, int], RenderTarget] = {}
        self._outermost_targets: dict[tuple[tuple, tuple[int, int]], RenderTarget] = {}
        # Each layer has a G-buffer of its own, exactly its size, so that all geometry can
        # go first.
        self._gbuffers: dict[tuple[tuple, tuple[int, int]], GBuffer] = {}
        self._outputs: dict[str, RenderTarget] = {}
        vertex = shader_source("viewport.vert")
        self._composite = self.ctx.program(
            vertex_shader=vertex, fragment_shader=shader_source("composite.frag")
        )
        self._overlay = self.ctx.program(
            vertex_shader=vertex, fragment_shader=shader_source("overlay.frag")
        )
        self._composite_vao = self.ctx.vertex_array(self._composite, [])
        self._upsample = self.ctx.program(
            vertex_shader=shader_source("upsample.vert"),
            fragment_shader=shader_source("upsample.frag"),
        )
        self._upsample_vao = self.ctx.vertex_array(self._upsample, [])
        # Created for the first plan with ``temporal_aa``: jitter and accumulate the layers
        # below full scale (see foveate.render.temporal). Histories are per config and eye.
        self._temporal: TemporalResolver | None = None
        self._frames: dict[tuple[str, str], int] = {}
        # What each layer composites from: its render target, or its resolved history.
        self._sources: dict[tuple[str, int], RenderTarget] = {}
        self._overlay_vao = self.ctx.vertex_array(self._overlay, [])

    def output(self, eye: str) -> RenderTarget:
        """The display-resolution composite of ``eye`` from the last ``render``."""
        return self._outputs[eye]

    def _target(self, key: tuple[str, int], size: tuple[int, int]) -> RenderTarget:
        """A reusable target at least ``size`` big; layers draw into its bottom-left corner."""
        target = self._layer_targets.get(key)
        if target is None or target.size[0] < size[0] or target.size[1] < size[1]:
            if target is not None:
                target.release()
                size = (max(size[0], target.size[0]), max(size[1], target.size[1]))
            target = RenderTarget(self.ctx, size)
            self._layer_targets[key] = target
        return target

    def _output_target(self, eye: str, size: tuple[int, int]) -> RenderTarget:
        target = self._outputs.get(eye)
        if target is None or target.size != size:
            if target is not None:
                target.release()
            target = RenderTarget(self.ctx, size)
            self._outputs[eye] = target
        return target

    def render(
        self,
        plan: LayerPlan,
        pose: EyePose,
        *,
        eye: str = "eye",
        queries: PassQueries | None = None,
        overlay: bool = False,
    ) -> tuple[LayerDraw, ...]:
        """Draw every non-empty layer of ``plan`` and composite them into ``output(eye)``.

        Pass names: ``{eye}.{layer}.geometry`` and ``{eye}.{layer}`` per layer (the
        second one's sample count is the layer's shaded pixels), then ``{eye}.composite``.
        """
        sequence = (plan.config_name, eye)
        frame = self._frames[sequence] = self._frames.get(sequence, -1) + 1
        if plan.temporal_aa and self._temporal is None:
            self._temporal = TemporalResolver(self.ctx)
        # A single full-resolution layer is the display image itself: drawn straight into
        # the output, with nothing to upsample or blend.
        direct = len(plan.layers) == 1 and plan.layers[0].render_size == plan.display_size
        jobs = []
        for index, layer in enumerate(plan.layers):
            if layer.empty:
                if self._temporal is not None:
                    self._temporal.forget((plan.config_name, eye, index))
                continue
            if direct:
                target = self._output_target(eye, plan.display_size)
            elif index == len(plan.layers) - 1:
                # The outermost layer's size is fixed per config: a target exactly that
                # size lets the compositor upsample it without clamping its coordinates.
                target = _recently_used(
                    self._outermost_targets,
                    (eye,),
                    layer.render_size,
                    lambda size: RenderTarget(self.ctx, size),
                )
            else:
                target = self._target((eye, index), layer.render_size)
            jobs.append(self._layer_job(plan, pose, eye, index, target, frame))
        # Every layer's geometry first, outermost (the most work) first, then the lighting:
        # a layer's geometry pass never waits for another layer's lighting, so on a GPU the
        # CPU work of submitting the inner layers' geometry overlaps the rasterisation of
        # the outermost one's. (llvmpipe rasterises each target's scene synchronously when
        # it is flushed: there the order changes nothing.)
        stats = {}
        for job in reversed(jobs):
            stats[job.index] = self.renderer.draw_geometry(job.gbuffer, job.geometry, queries)
        for job in reversed(jobs):
            self._shade(plan, pose, eye, job, queries)
        draws = [LayerDraw(plan.layers[job.index], stats[job.index]) for job in jobs]
        output = self._output_target(eye, plan.display_size)
        with measured(queries, f"{eye}.composite", samples=False):
            if not direct:
                self._composite_layers(plan, eye, output)
            if overlay:
                self._draw_overlay(plan, output)
        return tuple(draws)

    def _shade(
        self,
        plan: LayerPlan,
        pose: EyePose,
        eye: str,
        job: _LayerJob,
        queries: PassQueries | None,
    ) -> None:
        """Light a layer whose geometry is drawn; then resolve it if it accumulates."""
        layer = plan.layers[job.index]
        self.renderer.shade(job.gbuffer, job.target.framebuffer, job.shading, queries)
        self._sources[(eye, job.index)] = job.target
        if job.jitter is not None:
            self._sources[(eye, job.index)] = self._temporal.resolve(
                (plan.config_name, eye, job.index),
                job.target,
                job.gbuffer.view_depth,
                pose,
                layer.window,
                layer.render_size,
                job.jitter,
                layer.spec.scale,
            )

    def _layer_job(
        self,
        plan: LayerPlan,
        pose: EyePose,
        eye: str,
        index: int,
        target: RenderTarget,
        frame: int,
    ) -> _LayerJob:
        """Where and how layer ``index`` of ``plan`` is drawn this frame."""
        layer = plan.layers[index]
        rw, rh = layer.render_size
        top = target.size[1] - rh
        hole = layer.hole
        hole_in_target = None
        if hole is not None:
            hole_in_target = PixelRect(hole.x, top + hole.y, hole.width, hole.height)
        accumulate = plan.temporal_aa and layer.spec.scale < 1.0
        jitter = jitter_offset(frame) if accumulate else None
        window = jittered_window(layer.window, layer.render_size, jitter or (0.0, 0.0))
        view = View(pose, window, self.near, self.far)
        name = f"{eye}.{layer.name}"
        return _LayerJob(
            index=index,
            target=target,
            # Exactly the render size (unlike the colour target, which only grows), so its
            # clear is a whole-buffer clear, which costs next to nothing, rather than a
            # scissored one, which costs a draw. Both are addressed from the bottom left.
            gbuffer=_recently_used(
                self._gbuffers, (eye, index), layer.render_size, self.renderer.gbuffer
            ),
            geometry=ViewPass(view, PixelRect(0, 0, rw, rh), hole, name),
            shading=ViewPass(view, PixelRect(0, top, rw, rh), hole_in_target, name),
            jitter=jitter,
        )

    def _composite_layers(self, plan: LayerPlan, eye: str, output: RenderTarget) -> None:
        ctx = self.ctx
        height = plan.display_size[1]
        output.framebuffer.use()
        # The outermost layer covers every pixel; clearing first spares a tiling GPU
        # (mobile headsets) loading the old ones.
        output.framebuffer.clear(0.0, 0.0, 0.0, 1.0)
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        # Colour is blended; alpha stays opaque (1 + anything clamps to 1).
        ctx.blend_func = (
            moderngl.SRC_ALPHA,
            moderngl.ONE_MINUS_SRC_ALPHA,
            moderngl.ONE,
            moderngl.ONE,
        )
        program = self._composite
        # Outer layers first: each finer layer is blended over the coarser one below it.
        for index in reversed(range(len(plan.layers))):
            layer = plan.layers[index]
            if layer.empty:
                continue
            target = self._sources[(eye, index)]
            viewport = (layer.rect.x, height - layer.rect.y1, layer.rect.width, layer.rect.height)
            output.framebuffer.viewport = viewport
            target.color.use(location=0)
            if index == len(plan.layers) - 1:
                # The outermost layer covers everything opaquely: no blending, and its
                # source is exactly its render size, so a plain bilinear lookup will do.
                ctx.disable(moderngl.BLEND)
                self._upsample["u_layer"].value = 0
                self._upsample_vao.render(moderngl.TRIANGLES, vertices=3)
                continue
            ctx.enable(moderngl.BLEND)
            program["u_viewport"].value = tuple(float(v) for v in viewport)
            program["u_uv_scale"].value = (
                layer.render_size[0] / target.size[0],
                layer.render_size[1] / target.size[1],
            )
            program["u_texel"].value = (1.0 / target.size[0], 1.0 / target.size[1])
            program["u_blend_px"].value = float(layer.blend_px)
            program["u_blend_edges"].value = tuple(float(e) for e in layer.blend_edges)
            program["u_layer"].value = 0
            self._composite_vao.render(moderngl.TRIANGLES, vertices=3)
        ctx.disable(moderngl.BLEND)
        output.framebuffer.viewport = (0, 0, *plan.display_size)

    def _draw_overlay(self, plan: LayerPlan, output: RenderTarget) -> None:
        ctx = self.ctx
        width, height = plan.display_size
        # Colours follow the layer's place in the config, so a clipped-away fovea does not
        # hand its colour to the next layer.
        inner = [(i, layer) for i, layer in enumerate(plan.layers[:-1]) if not layer.empty]
        inner = inner[:_MAX_OUTLINES]
        rects = np.zeros((_MAX_OUTLINES, 4), "f4")
        colors = np.zeros((_MAX_OUTLINES, 4), "f4")
        for slot, (index, layer) in enumerate(inner):
            rects[slot] = (
                layer.rect.x,
                height - layer.rect.y1,
                layer.rect.width,
                layer.rect.height,
            )
            colors[slot] = _OUTLINE_COLORS[index % len(_OUTLINE_COLORS)]
        gaze = (0.0, 0.0, 0.0)
        if plan.gaze_tangent is not None:
            px, py = plan.eye_window.tangent_to_pixel(*plan.gaze_tangent, plan.display_size)
            gaze = (float(px), float(height - py), 1.0)
        program = self._overlay
        program["u_outline_count"].value = len(inner)
        if inner:
            program["u_outlines"].write(rects.tobytes())
            program["u_outline_colors"].write(colors.tobytes())
        program["u_gaze"].value = gaze
        program["u_line_px"].value = max(1.0, round(min(width, height) / 400))
        output.framebuffer.use()
        ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self._overlay_vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        if self._temporal is not None:
            self._temporal.release()
        for target in (
            *self._layer_targets.values(),
            *self._outermost_targets.values(),
            *self._outputs.values(),
            *self._gbuffers.values(),
        ):
            target.release()
        for obj in (
            self._composite_vao,
            self._upsample_vao,
            self._overlay_vao,
            self._composite,
            self._upsample,
            self._overlay,
        ):
            obj.release()
