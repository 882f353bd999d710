"""mDBC in running simulations: still water stays hydrostatic down to the bed, a short flume keeps
its fluid and gives bitwise the same particles on 1 and 2 ranks."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from conftest import run_mpisph

from mpisph.io.checkpoint import load_checkpoint
from mpisph.state import FLUID

# tools/ is not a package; load the script as a module without putting tools/ on sys.path
_spec = importlib.util.spec_from_file_location(
    "wall_profile", Path(__file__).resolve().parent.parent / "tools" / "wall_profile.py")
wall_profile = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(wall_profile)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_mdbc_keeps_still_water_hydrostatic_down_to_the_first_fluid_row():
    """With mDBC the mean pressure rises with depth at rho g (the row means' slope, fitted over the
    rows above the first, within 1% of the column's mean density times g) and the first fluid row
    above the bed lies on that line within 1%: no pressure deficit at the wall (DBC's lowest rows read
    9% low, tools/wall_profile.py). The check uses the gradient, not rho0 g (d - z) against a nominal
    level: the level is known only to the gauge's dx/8 (0.6% of the bottom pressure), and weak
    compressibility makes rho 1% above rho0 at the bottom of this tank. The first row settles 0.87 dx
    above the interface (it was built dx/2 above it): less than one spacing, no gap the fluid could be
    said to float on."""
    profile = wall_profile.wall_profile(*wall_profile.still_tank("mdbc", 8.0))
    print(f"mDBC: first row {profile['first_row_above_interface']:.3f} dx above the interface; dp/dz = "
          f"{profile['dp_dz_over_rho_g']:.4f} rho g; first row off the line by "
          f"{profile['first_row_off_the_line']:+.4f}; against rho0 g (eta - z) by row: "
          + " ".join(f"{r - 1.0:+.4f}" for r in profile["p_over_hydrostatic"]))
    assert profile["dp_dz_over_rho_g"] == pytest.approx(1.0, rel=0.01)
    assert abs(profile["first_row_off_the_line"]) < 0.01
    assert 0.5 <= profile["first_row_above_interface"] < 1.0


@pytest.mark.mpi
@pytest.mark.timeout(400)
@pytest.mark.parametrize("density, velocity", [("gradient", "no_slip"), ("hydrostatic", "free_slip")])
def test_a_short_flume_with_mdbc_keeps_its_fluid_and_its_bits_on_1_and_2_ranks(tmp_path, density, velocity):
    """A 4 m flume with a 1:10 beach and the seed paper's wave, mDBC: no fluid particle gets through
    the bed, and both rank counts end with the same particles, bit for bit (the ghost nodes of the
    particles beside a strip edge take the neighbour's fluid through the wider halo)."""
    common = ["run/depadova_test1.toml", "--t-end", "0.6", "--quiet", "--set", "boundary.kind=mdbc",
              "--set", f"boundary.velocity={velocity}", "--set", f"boundary.density={density}",
              "--set", "particles.dx=0.04", "--set", "particles.h=0.0555",
              "--set", "geometry.length=4.0", "--set", "geometry.bottom_x=[0.0, 2.0, 4.0]", "--set",
              "geometry.bottom_z=[0.0, 0.0, 0.2]", "--set", "gauges.elevation_sections=[]", "--set",
              "gauges.velocity_sections=[]", "--set", "gauges.elevation_x=[1.0]", "--set",
              "gauges.profile_spacing=0", "--set", "run.snapshot_interval=0"]
    states = {}
    for ranks in (1, 2):
        out = tmp_path / f"r{ranks}"
        proc = run_mpisph(common + ["--out", out], ranks=ranks, timeout=300)
        assert proc.returncode == 0, proc.stderr
        state, fields = load_checkpoint(out)
        order = np.argsort(fields["gid"])
        states[ranks] = (state, {k: v[order] for k, v in fields.items()})
    (state1, one), (state2, two) = states[1], states[2]
    assert state1["step"] == state2["step"] > 100 and state1["removed"] == 0
    for name in one:
        assert np.array_equal(one[name], two[name]), name
    fluid = one["kind"] == FLUID
    bed = np.interp(one["x"], [0.0, 2.0, 4.0], [0.0, 0.0, 0.2])
    assert np.all(one["z"][fluid] > bed[fluid])  # above the interface, which is the bed line
