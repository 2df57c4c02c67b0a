"""The softness and height probe (issue 3): tetrahedral meshes, the FEM soft-body scene, the skill."""

from __future__ import annotations

import dataclasses
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import spearmanr

from bootstrap.catalog import TABLE_I_ORDER, load_catalog
from bootstrap.errors import ControlError
from bootstrap.sim.softbody_probe import ProbeSetup, SoftBodyProbeScene, lame_parameters
from bootstrap.sim.tetmesh import boundary_faces, mesh_for, snap_levels, vtk_text
from bootstrap.skills.probe import GRIP_FORCES_N, TABLE_I_SOFTNESS_M, ProbeResult, probe_object

CATALOG = load_catalog()
PATCH = ProbeSetup().patch
PATCHES = pytest.mark.parametrize("patch", [None, PATCH], ids=["uniform", "pad-aligned"])


# --------------------------------------------------------------------------- meshes
@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
@PATCHES
def test_tetra_volumes_are_positive(object_id, patch):
    """Every tetrahedron of every catalog mesh is positively oriented with a non-degenerate volume."""
    mesh = mesh_for(CATALOG[object_id], patch=patch)
    volumes = mesh.volumes_m3
    assert volumes.min() > 1e-4 * volumes.mean()


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
@PATCHES
def test_total_volume_close_to_analytic(object_id, patch):
    """A box mesh has the box's volume; a round one is an inscribed polyhedron within 7 % below it."""
    spec = CATALOG[object_id]
    ratio = mesh_for(spec, patch=patch).volume_m3 / spec.volume_m3
    if spec.shape == "box":
        assert ratio == pytest.approx(1.0, abs=1e-9)
    else:
        assert 0.93 <= ratio <= 1.0


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
@PATCHES
def test_bounding_box_equals_size(object_id, patch):
    """The mesh's bounding box is the catalog size, centred on the z axis, bottom on z = 0."""
    spec = CATALOG[object_id]
    low, high = mesh_for(spec, patch=patch).bounds_m
    half_x, half_y, _ = spec.half_extents_m
    assert low == pytest.approx([-half_x, -half_y, 0.0], abs=1e-12)
    assert high == pytest.approx([half_x, half_y, spec.height_m], abs=1e-12)


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_boundary_faces_point_outwards(object_id):
    """The surface is closed and outward: the divergence theorem over it gives back the volume."""
    mesh = mesh_for(CATALOG[object_id], patch=PATCH)
    faces = mesh.nodes[boundary_faces(mesh.tetras)]
    cross = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    flux_volume = np.einsum("ij,ij->", faces.mean(axis=1), cross) / 6.0
    assert flux_volume == pytest.approx(mesh.volume_m3, rel=1e-9)


@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_meshes_stay_small(object_id):
    """Probe meshes have at most 125 nodes (a PyBullet FEM step costs ~1 ms at that size)."""
    assert len(mesh_for(CATALOG[object_id], patch=PATCH).nodes) <= 125


@pytest.mark.parametrize(("shape", "size_mm"), [("box", (1e-300, 1e-300, 100.0)), ("tube", (1e-300, 5e-301, 100.0))])
def test_an_object_too_small_to_mesh_is_a_control_error_not_a_crash(shape, size_mm):
    """Sizes that underflow to tetrahedra of no volume raise ControlError before PyBullet loads them (it segfaulted)."""
    spec = dataclasses.replace(CATALOG["sponge_s"], id="dust", shape=shape, size_mm=size_mm)
    with pytest.raises(ControlError, match="too small to mesh"):
        SoftBodyProbeScene(spec)


def test_a_nearly_incompressible_body_says_so_when_it_collapses():
    """An 80 mm cube at 1e5 Pa with poisson_ratio 0.499 fails naming the Poisson ratio and the bound, not only softness."""
    spec = dataclasses.replace(
        CATALOG["sponge_s"], id="rubberlike", size_mm=(80.0, 80.0, 80.0), youngs_modulus_pa=1e5, poisson_ratio=0.499
    )
    with pytest.raises(ControlError, match=r"too nearly incompressible \(poisson_ratio = 0\.499; .* about 0\.49\)"):
        probe_object(spec)


def test_snap_levels_moves_the_nearest_interior_level():
    """snap_levels puts a level on each target, keeps both ends and the centre, and skips slivers."""
    levels = np.linspace(-30.0, 30.0, 5)
    assert snap_levels(levels, (-20.0, 20.0)) == pytest.approx([-30, -20, 0, 20, 30])
    assert snap_levels(levels, (1.0,)) == pytest.approx(levels)  # only the centre is near: kept
    assert snap_levels(levels, (29.0,)) == pytest.approx(levels)  # a 1 mm sliver: skipped


@pytest.mark.parametrize("object_id", ["sponge_s", "metal_can", "toilet_paper"])
def test_node_rows_lie_on_the_pad_edges(object_id):
    """With the pads' patch, node layers lie on the pads' upper and lower edges at mid-height."""
    spec = CATALOG[object_id]
    levels = np.unique(np.round(mesh_for(spec, patch=PATCH).nodes[:, 2], 12))
    for edge in (spec.height_m / 2 - PATCH.vertical_m / 2, spec.height_m / 2 + PATCH.vertical_m / 2):
        assert np.min(np.abs(levels - edge)) < 1e-12


def test_vtk_text_is_the_legacy_unstructured_grid_bullet_reads():
    """The VTK text has one point and one 4-node cell per line, all of cell type 10 (tetra)."""
    mesh = mesh_for(CATALOG["toilet_paper"], patch=PATCH)
    lines = vtk_text(mesh, "tube").splitlines()
    assert lines[0] == "# vtk DataFile Version 2.0" and lines[2:4] == ["ASCII", "DATASET UNSTRUCTURED_GRID"]
    points_at = lines.index(f"POINTS {len(mesh.nodes)} double")
    points = np.array([[float(v) for v in line.split()] for line in lines[points_at + 1 : points_at + 1 + len(mesh.nodes)]])
    assert np.array_equal(points, mesh.nodes)
    cells_at = lines.index(f"CELLS {len(mesh.tetras)} {5 * len(mesh.tetras)}")
    cells = np.array([[int(v) for v in line.split()] for line in lines[cells_at + 1 : cells_at + 1 + len(mesh.tetras)]])
    assert np.all(cells[:, 0] == 4) and np.array_equal(cells[:, 1:], mesh.tetras)
    types_at = lines.index(f"CELL_TYPES {len(mesh.tetras)}")
    assert lines[types_at + 1 :] == ["10"] * len(mesh.tetras)


def test_pybullet_loads_the_generated_mesh():
    """PyBullet's soft body has the generated mesh's nodes, in order, and leaves no files behind."""
    spec = CATALOG["styrofoam_ball"]
    before = set(Path(tempfile.gettempdir()).glob("wipe-bootstrap-probe-*"))
    with SoftBodyProbeScene(spec) as scene:
        assert np.allclose(scene.node_positions(), scene.mesh.nodes, atol=1e-9)
    assert set(Path(tempfile.gettempdir()).glob("wipe-bootstrap-probe-*")) == before


def test_lame_parameters_from_youngs_modulus_and_poisson_ratio():
    """mu = E / (2 (1 + nu)), lambda = E nu / ((1 + nu)(1 - 2 nu)); nu = 0.5 is refused."""
    mu, lam = lame_parameters(1.3e4, 0.3)
    assert mu == pytest.approx(1.3e4 / 2.6)
    assert lam == pytest.approx(1.3e4 * 0.3 / (1.3 * 0.4))
    with pytest.raises(ValueError, match="poisson_ratio"):
        lame_parameters(1.3e4, 0.5)


@pytest.mark.parametrize("forces", [(25.0, 3.0), (0.0, 10.0), (3.0, math.inf), (3.0, 60.0), ("a", 3.0)])
def test_bad_grip_forces_are_bad_input(forces):
    """Grip forces outside 0 < low < high <= 50 N are refused before any simulation."""
    with pytest.raises(ValueError, match="grip_forces_n"):
        probe_object(CATALOG["sponge_s"], grip_forces_n=forces)


# --------------------------------------------------------------------------- probe
@pytest.fixture(scope="module")
def probes() -> dict[str, ProbeResult]:
    """One default probe per catalog object."""
    return {object_id: probe_object(CATALOG[object_id]) for object_id in TABLE_I_ORDER}


@pytest.mark.slow
@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_height_within_2_mm_of_table_i(probes, object_id):
    """The palm's touch measures the object's Table I height within 2 mm."""
    assert abs(probes[object_id].height_mm - CATALOG[object_id].height_mm) <= 2.0


@pytest.mark.slow
@pytest.mark.parametrize("object_id", TABLE_I_ORDER)
def test_softness_within_25_percent_of_table_i(probes, object_id):
    """The squeezed soft body's softness is within 25 % of Table I's s."""
    assert probes[object_id].softness_m == pytest.approx(TABLE_I_SOFTNESS_M[object_id], rel=0.25)


@pytest.mark.slow
def test_softness_ranks_like_table_i(probes):
    """Spearman's rank correlation of measured s with Table I's s over the catalog is >= 0.9."""
    measured = [probes[object_id].softness_m for object_id in TABLE_I_ORDER]
    paper = [TABLE_I_SOFTNESS_M[object_id] for object_id in TABLE_I_ORDER]
    assert spearmanr(measured, paper).statistic >= 0.9


@pytest.mark.slow
def test_softness_grows_as_youngs_modulus_falls():
    """Same geometry, four moduli: the probe's s grows strictly as E falls."""
    spec = CATALOG["sponge_s"]
    moduli = [8.0e4, 4.0e4, 2.0e4, 1.3e4]
    softness = [probe_object(dataclasses.replace(spec, youngs_modulus_pa=e)).softness_m for e in moduli]
    assert all(b > a for a, b in zip(softness, softness[1:]))


@pytest.mark.slow
def test_probe_is_bitwise_repeatable(probes):
    """Probing the same object again gives bit-identical softness and height."""
    again = probe_object(CATALOG["rolled_towel"])
    first = probes["rolled_towel"]
    assert (again.softness_m, again.height_mm) == (first.softness_m, first.height_mm)


@pytest.mark.slow
def test_probe_prints_nothing_on_stdout(capfd):
    """The probe writes nothing to stdout (PyBullet's printf of the mesh is silenced) for --json."""
    probe_object(CATALOG["metal_can"])
    assert capfd.readouterr().out == ""


@pytest.mark.slow
def test_probe_result_is_json_ready(probes):
    """ProbeResult.to_dict has the CLI's fields and survives a JSON round trip."""
    out = probes["sponge_s"].to_dict()
    assert set(out) == {"object", "softness_m", "height_mm", "grip_forces_n", "wall_s"}
    assert out["grip_forces_n"] == list(GRIP_FORCES_N)
    assert json.loads(json.dumps(out)) == out


EXAMPLES = load_catalog(Path(__file__).resolve().parent.parent / "examples" / "objects")


@pytest.mark.slow
@pytest.mark.parametrize("object_id", ["wooden_block", "glass_jar", "rubber_block"])
def test_stiff_objects_measure_as_rigid(object_id):
    """Wood, glass and rubber (1e10, 6e10, 2e6 Pa) are measured, not refused: s within 0.5 mm of a rigid body's 0, h exact."""
    spec = EXAMPLES[object_id]
    result = probe_object(spec)
    assert 0.0 <= result.softness_m <= 0.0005
    assert result.height_mm == pytest.approx(spec.height_mm, abs=0.01)


@pytest.mark.slow
def test_stiff_bodies_scale_as_one_over_youngs_modulus():
    """Above the reference modulus the scaled squeeze is the same dynamic system: s halves when E doubles (2 %), and at 100 E it is s / 100 within 2 um."""
    spec = CATALOG["cardboard_box"]
    moduli = (1.0e6, 2.0e6, 1.0e8)
    softness = [probe_object(dataclasses.replace(spec, youngs_modulus_pa=e)).softness_m for e in moduli]
    assert softness[0] / softness[1] == pytest.approx(2.0, rel=0.02)
    assert softness[2] == pytest.approx(softness[0] / 100.0, abs=2.0e-6)


def test_the_stiffness_scale_leaves_the_catalog_alone():
    """The catalog's moduli are below the reference modulus, so their probe numerics are unscaled (scale 1)."""
    setup = ProbeSetup()
    assert all(setup.stiffness_scale(spec.youngs_modulus_pa) == 1.0 for spec in CATALOG.values())
    assert setup.stiffness_scale(4.0 * setup.reference_modulus_pa) == 4.0


@pytest.mark.slow
def test_a_body_squeezed_flat_is_a_one_line_error():
    """A ball too soft for 25 N is a ControlError of one line naming the object and the moduli that work."""
    spec = dataclasses.replace(CATALOG["styrofoam_ball"], youngs_modulus_pa=2.0e4)
    with pytest.raises(ControlError) as error:
        probe_object(spec)
    message = str(error.value)
    assert "\n" not in message and "styrofoam_ball" in message and "1e4 Pa" in message and "1e12 Pa" in message


@pytest.mark.parametrize(
    ("size_mm", "youngs_modulus_pa", "mass_kg"),
    [((100.0, 60.0, 70.0), 1.0e10, 0.3), ((10.0, 10.0, 100.0), 1.0e7, 0.05)],
    ids=["wooden-block", "thin-stick"],
)
def test_a_rigid_or_thin_body_reads_zero_within_the_resolution(tmp_path, size_mm, youngs_modulus_pa, mass_kg):
    """A body the squeeze barely deforms reads s within the documented resolution (about 1e-5 m) of zero, unclamped."""
    (tmp_path / "body.toml").write_text(
        f'name = "body"\nshape = "box"\nsize_mm = {list(size_mm)}\nmass_kg = {mass_kg}\nyoungs_modulus_pa = {youngs_modulus_pa:g}\n'
        'poisson_ratio = 0.3\nfriction = 0.5\ncleaning_efficacy = 0.3\n'
    )
    assert abs(probe_object(load_catalog(tmp_path)["body"]).softness_m) < 1.0e-5
