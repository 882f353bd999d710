"""Pictures of a run: python -m mpisph.render RUN_DIR [--field F] [--window X0 X1 Z0 Z1] [--gif].

Renders every snapshot off-screen with pyvista to RUN_DIR/frames/<field>_<step>.png: fluid
particles coloured by the field on one colour scale for the whole run (with its colour bar),
boundary particles grey, the chosen window of the flume. --gif joins the frames into
RUN_DIR/frames/<field>.gif.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import CaseError, OneLineParser, report
from ..state import FLUID
from .hdf5 import UNITS
from .rundir import make_output_dir, read_snapshot, snapshots

DERIVED = {"speed": "m/s"}  # fields computed from the stored ones
BAR_WIDTH = 0.25  # share of the picture's width kept free for the colour bar


def field_values(fields: dict, name: str) -> np.ndarray:
    if name == "speed":
        return np.hypot(fields["u"], fields["w"])
    if name not in fields:
        choices = ", ".join(sorted(set(fields) | set(DERIVED)))
        raise CaseError(f"--field {name} is not a snapshot field; choose one of {choices}")
    return np.asarray(fields[name], dtype=np.float64)


def _dx(attrs: dict) -> float:
    from ..config import load_case

    return load_case(text=attrs["case"]).particles.dx


def render_frame(path: Path, fields: dict, field: str, t: float, window, clim, size, dx: float):
    """One PNG of one snapshot."""
    import pyvista as pv

    pv.OFF_SCREEN = True
    x0, x1, z0, z1 = window
    width, height = size
    plot_width = width * (1.0 - BAR_WIDTH)
    # world metres per pixel: the window fits both ways into the picture left of the colour bar
    scale = max((x1 - x0) / plot_width, (z1 - z0) / height)
    point_px = max(2.0, dx / scale)
    plotter = pv.Plotter(off_screen=True, window_size=(width, height))
    plotter.set_background("white")
    fluid = fields["kind"] == FLUID
    values = field_values(fields, field)
    for mask, is_fluid in ((fluid, True), (~fluid, False)):
        if not mask.any():
            continue
        xs, zs = fields["x"][mask], fields["z"][mask]
        cloud = pv.PolyData(np.column_stack([xs, np.zeros(xs.size), zs]))
        if is_fluid:
            cloud[field] = values[mask]
            unit = DERIVED.get(field, UNITS.get(field, ""))
            plotter.add_mesh(cloud, scalars=field, clim=clim, cmap="viridis", point_size=point_px,
                             render_points_as_spheres=True,
                             scalar_bar_args={"title": f"{field} [{unit}]" if unit else field,
                                              "vertical": True, "position_x": 1.0 - 0.85 * BAR_WIDTH,
                                              "position_y": 0.1, "height": 0.8, "width": 0.05,
                                              "title_font_size": 12, "label_font_size": 10,
                                              "color": "black", "fmt": "%.3g"})
        else:
            plotter.add_mesh(cloud, color="grey", point_size=point_px, render_points_as_spheres=True)
    plotter.add_text(f"t = {t:.4f} s", position="upper_left", font_size=10, color="black")
    # look along +y at the x-z plane, x to the right and z up, without perspective
    cx = 0.5 * (x0 + x1) + 0.5 * BAR_WIDTH * width * scale  # the window sits left of the bar
    cz = 0.5 * (z0 + z1)
    plotter.camera.focal_point = (cx, 0.0, cz)
    plotter.camera.position = (cx, -10.0 * max(x1 - x0, z1 - z0), cz)
    plotter.camera.up = (0.0, 0.0, 1.0)
    plotter.enable_parallel_projection()
    plotter.camera.parallel_scale = 0.5 * height * scale
    plotter.screenshot(str(path))
    plotter.close()


def render(run_dir, field="speed", window=None, gif=False, out_dir=None, size=(960, 480), clim=None,
           every=1) -> list[Path]:
    """Render the snapshots of a run; return the files written. Raises CaseError."""
    try:
        import pyvista  # noqa: F401
    except ImportError:
        raise CaseError("pyvista is not installed; pip install 'mpisph[vis]'") from None
    run_dir = Path(run_dir)
    found = snapshots(run_dir)[::max(1, every)]
    if window is not None:
        x0, x1, z0, z1 = window
        if not (x0 < x1 and z0 < z1):
            raise CaseError(f"--window {x0:g} {x1:g} {z0:g} {z1:g} is empty; give X0 < X1 and Z0 < Z1 in m")
    if size[0] < 64 or size[1] < 64:
        raise CaseError(f"--size {size[0]} {size[1]} is too small; give at least 64 64 pixels")
    frames = [(step, t, *read_snapshot(path)) for step, t, path in found]
    first = frames[0][3]
    if window is None:
        margin = 2.0 * _dx(frames[0][2])
        window = (first["x"].min() - margin, first["x"].max() + margin, first["z"].min() - margin,
                  first["z"].max() + margin)
    if clim is None:
        # one colour scale for the whole run, from the fluid inside the window
        lo, hi = np.inf, -np.inf
        for _, _, _, fields in frames:
            inside = ((fields["kind"] == FLUID) & (fields["x"] >= window[0]) & (fields["x"] <= window[1])
                      & (fields["z"] >= window[2]) & (fields["z"] <= window[3]))
            v = field_values(fields, field)[inside]
            if v.size:
                lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
        if not np.isfinite(lo):
            lo, hi = 0.0, 1.0
        clim = (lo, hi) if hi > lo else (lo - 0.5, lo + 0.5)
    out_dir = Path(out_dir) if out_dir else run_dir / "frames"
    make_output_dir(out_dir)
    written = []
    for step, t, attrs, fields in frames:
        path = out_dir / f"{field}_{step:08d}.png"
        render_frame(path, fields, field, t, window, clim, size, _dx(attrs))
        written.append(path)
    if gif:
        written.append(make_gif(written, out_dir / f"{field}.gif"))
    return written


def make_gif(pngs, path: Path, frame_ms: int = 100) -> Path:
    """An animated GIF of the frames (Pillow, which matplotlib brings along)."""
    from PIL import Image

    images = [Image.open(p).convert("RGB") for p in pngs]
    images[0].save(path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    return path


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m mpisph.render", description=__doc__.splitlines()[0])
    p.add_argument("run_dir", help="directory of a run (its --out)")
    p.add_argument("--field", default="speed", help="colour by: speed (default), u, w, rho, p, or another "
                   "snapshot field")
    p.add_argument("--window", nargs=4, type=float, metavar=("X0", "X1", "Z0", "Z1"),
                   help="part of the flume to show, m (default: every particle)")
    p.add_argument("--clim", nargs=2, type=float, metavar=("LOW", "HIGH"),
                   help="colour range (default: the field's range over the run)")
    p.add_argument("--size", nargs=2, type=int, default=(960, 480), metavar=("WIDTH", "HEIGHT"),
                   help="picture size in pixels (default 960 480)")
    p.add_argument("--every", type=int, default=1, metavar="N", help="render every N-th snapshot")
    p.add_argument("--gif", action="store_true", help="also write an animated GIF of the frames")
    p.add_argument("--out", help="folder for the pictures (default RUN_DIR/frames)")
    args = p.parse_args(argv)
    try:
        written = render(args.run_dir, args.field, args.window, args.gif, args.out, tuple(args.size),
                         tuple(args.clim) if args.clim else None, args.every)
    except CaseError as exc:
        return report(exc)
    print(f"mpisph.render: wrote {len(written)} files in {written[0].parent}")
    return 0

