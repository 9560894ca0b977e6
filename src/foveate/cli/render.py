"""``foveate render``: one frame of a scene, headless, to a PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from PIL import Image

from foveate.cli.options import add_display_options, add_quality_option
from foveate.display import load_profile, side_by_side, stereo_layout
from foveate.geometry import TangentWindow, View
from foveate.render.still import render_stills
from foveate.scene.catalog import framing_pose, load_scene, named_camera, parse_pose


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render one frame headless to a PNG", description=__doc__)
    p.add_argument("--scene", default="canal", help="canal (built in) or a .gltf/.glb path")
    p.add_argument("--seed", type=int, default=1, help="seed of the procedural village")
    add_display_options(p, "image")
    p.add_argument(
        "--camera",
        default=None,
        metavar="POSE",
        help="a named viewpoint of the scene, or x,y,z,yaw,pitch[,roll] "
        "(default: the scene's first viewpoint, or framing the whole model)",
    )
    add_quality_option(p, default="high")
    p.add_argument("--time", type=float, default=0.0, help="scene time in seconds (water)")
    p.add_argument("--out", type=Path, default=Path("frame.png"))
    p.add_argument("--timing", action="store_true", help="print GPU ms per pass")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene, args.seed)
    fov = args.fov
    if args.camera is None:
        pose = named_camera(args.scene, args.seed, None) or framing_pose(scene, fov)
    elif "," in args.camera:
        pose = parse_pose(args.camera)
    else:
        pose = named_camera(args.scene, args.seed, args.camera)
    if args.hmd:
        layout = stereo_layout(load_profile(args.hmd), args.stereo, head=pose)
        views = [(View(v.pose, v.window), v.size) for v in layout.views]
    else:
        views = [(View(pose, TangentWindow.symmetric(fov, args.size[0] / args.size[1])), args.size)]
    frames = render_stills(scene, views, args.quality, args.time)
    images = [f.image[..., :3] for f in frames]
    image = side_by_side(layout.eye_images(images)) if args.hmd else images[0]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(args.out)
    h, w = image.shape[:2]
    drawn = sum(f.stats.instances_drawn for f in frames)
    triangles = sum(f.stats.triangles for f in frames)
    print(
        f"wrote {args.out} ({w}x{h}, quality {args.quality}, {drawn} instances, "
        f"{triangles:,} triangles)"
    )
    if args.timing:
        print(f"renderer: {frames[0].renderer}")
        for (_, size), frame in zip(views, frames, strict=True):
            if len(frames) > 1:
                print(f" view {size[0]}x{size[1]}")
            for m in frame.passes:
                samples = f"{m.samples:>10,} samples" if m.samples is not None else ""
                print(f"  {m.name:<14} {m.gpu_ns / 1e6:8.2f} ms  {samples}".rstrip())
        total = sum(m.gpu_ns for f in frames for m in f.passes)
        print(f"  {'total':<14} {total / 1e6:8.2f} ms")
    return 0
