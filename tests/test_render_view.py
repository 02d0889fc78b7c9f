"""The drawing sheet of `analyze --plot`: tessellation, decimation, outlines, labels that
do not overlap, colours by role, and what the sheet states."""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path

import numpy as np
import pytest

from fixstiff.analysis import analyze
from fixstiff.geometry.shapes import Box, Cylinder, Ellipsoid
from fixstiff.io.fixture_file import load_fixture
from fixstiff.render import view3d
from fixstiff.render.fixture_plot import ROLE_COLOURS, fixture_figure, save_fixture_plot

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"


def _area(s: view3d.Surface) -> float:
    t = s.vertices[s.faces]
    return 0.5 * float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def _volume(s: view3d.Surface) -> float:
    t = s.vertices[s.faces]
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum()) / 6.0


@pytest.mark.parametrize(
    "shape, volume, rel",
    [
        (Box([0.1, 0.06, 0.04]), 0.1 * 0.06 * 0.04, 1e-12),  # exact: flat faces
        (Ellipsoid([0.06, 0.04, 0.03]), 4 / 3 * np.pi * 0.06 * 0.04 * 0.03, 0.02),
        (Cylinder(0.02, 0.05), np.pi * 0.02**2 * 0.05, 0.005),  # 64-gon: 1 - sin(2pi/64)/(2pi/64)
    ],
)
def test_tessellation_closed_and_outward(shape, volume, rel):
    s = view3d.tessellate(shape)
    assert _volume(s) == pytest.approx(volume, rel=rel)  # positive: outward winding
    _, ef = view3d.edges(s)
    assert np.all(ef[:, 1] >= 0)  # closed: every edge has two faces


def test_decimate_large_mesh_keeps_shape():
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=6)  # 81,920 faces
    s = view3d.Surface(np.asarray(sphere.vertices) * 0.05, np.asarray(sphere.faces))
    d = view3d.decimate(s, 4000)
    assert 0.7 * 4000 <= len(d.faces) <= 1.3 * 4000
    r = np.linalg.norm(d.vertices, axis=1)
    h = np.sqrt(2 * _area(s) / 4000)  # the cell size: cluster means stay within it
    assert np.all(np.abs(r - 0.05) < h)
    assert _volume(d) == pytest.approx(_volume(s), rel=0.02)
    assert "81,920 ->" in d.note
    assert view3d.decimate(d, 10**6) is d  # small enough: unchanged


def test_refine_keeps_area_and_orientation():
    s = view3d.tessellate(Box([0.1, 0.06, 0.04]))
    fine = view3d.refine(s, 0.004)
    assert _area(fine) == pytest.approx(_area(s), rel=1e-12)
    assert _volume(fine) == pytest.approx(_volume(s), rel=1e-12)
    for k in range(2):  # every small triangle faces as its parent
        one = view3d.refine(view3d.Surface(s.vertices, s.faces[k : k + 1]), 0.004)
        t = s.vertices[s.faces[k]]
        n = np.ceil(np.linalg.norm(t - np.roll(t, 1, axis=0), axis=1).max() / 0.004)
        assert len(one.faces) == n**2
        assert np.allclose(one.normals(), s.normals()[k], atol=1e-12)


def test_silhouette_of_a_box_in_the_top_view():
    s = view3d.tessellate(Box([0.1, 0.06, 0.04]))
    ev, ef = view3d.edges(s)
    facing = s.normals() @ view3d.VIEWS["top"].basis[2]
    seg = s.vertices[ev[view3d.silhouette(ef, facing)]]
    # the outline in the top view is the top face's perimeter, drawn once
    assert np.all(seg[..., 2] == 0.02)
    length = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1).sum()
    assert length == pytest.approx(2 * (0.1 + 0.06), rel=1e-12)


def _boxes(fig, ax):
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in ax.texts if t.get_text()]


def test_block_sheet_views_labels_and_legend():
    an = analyze(load_fixture(EXAMPLES / "block_321_clamp.yaml").fixture)
    fig = fixture_figure(an)
    views = [ax for ax in fig.axes if ax.get_title(loc="left")]
    assert [ax.get_title(loc="left") for ax in views] == [
        "Top (x-y)",
        "Isometric",
        "Front (x-z)",
        "Right (y-z)",
    ]
    fig.canvas.draw()
    for ax in views:
        labels = [t for t in ax.texts if "N" in t.get_text()]
        assert {t.get_text().split()[0] for t in labels} == {c.name for c in an.contacts}
        boxes = [t.get_bbox_patch().get_window_extent() for t in labels]
        for i in range(len(boxes)):
            for j in range(i):
                assert not boxes[i].overlaps(boxes[j]), (ax.get_title(loc="left"), i, j)
    # one common scale (mm per inch) for the three orthographic views
    scales = []
    for ax in views[::2] + views[3:]:
        w = ax.get_window_extent().width
        scales.append((ax.get_xlim()[1] - ax.get_xlim()[0]) / w)
    assert max(scales) == pytest.approx(min(scales), rel=1e-9)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend[0] == "locators" and "magnified x2,906" in legend[1]
    assert "convex hull" in legend[-1]
    colour_bar = [ax for ax in fig.axes if "displacement" in ax.get_ylabel()]
    assert "[µm], under load 'drilling'" in colour_bar[0].get_ylabel()
    texts = [t.get_text() for t in fig.texts]
    assert "= 100 N contact force (preload)" in texts


def test_clamps_drawn_in_their_own_colour():
    """Colour by ``Fixel.role``: the chamfer fixel made a clamp of its preload force."""
    fx = load_fixture(EXAMPLES / "block_321_clamp.yaml").fixture
    force = analyze(fx).contacts[-1].force
    fixels = [dataclasses.replace(f, role="locator") for f in fx.fixels[:-1]]
    fixels.append(dataclasses.replace(fx.fixels[-1], role="clamp", force=force))
    an = analyze(dataclasses.replace(fx, fixels=tuple(fixels), preload=None))
    fig = fixture_figure(an)
    from matplotlib.colors import to_hex

    iso = fig.axes[1]
    faces = {to_hex(p.get_facecolor()) for p in iso.patches if p.get_facecolor()[3] == 1}
    assert ROLE_COLOURS["clamp"] in faces and ROLE_COLOURS["locator"] in faces
    assert [t.get_text() for t in fig.legends[0].get_texts()][:2] == ["locators", "clamps"]


def test_names_drawn_as_written(tmp_path):
    fx = load_fixture(EXAMPLES / "example4_triangle.yaml").fixture
    fx = dataclasses.replace(fx, name="cost $5 [bold]x[/bold]")
    an = analyze(fx)
    fig = fixture_figure(an)
    assert fig._suptitle.get_text().startswith("cost $5 [bold]x[/bold]")
    assert not fig._suptitle.get_parse_math()
    out = save_fixture_plot(an, tmp_path / "sheet.png")  # mathtext would fail on a lone $
    assert out.stat().st_size > 10_000


@pytest.fixture(scope="module")
def housing_mesh():
    return analyze(load_fixture(EXAMPLES / "housing_mesh.yaml").fixture)


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_sheet_formats_and_picture(tmp_path, suffix, housing_mesh):
    out = save_fixture_plot(housing_mesh, tmp_path / f"sheet{suffix}")
    head = out.read_bytes()[:5]
    assert head == {".png": b"\x89PNG\r", ".svg": b"<?xml", ".pdf": b"%PDF-"}[suffix]
    if suffix == ".png":
        from matplotlib.image import imread

        img = imread(io.BytesIO(out.read_bytes()))[..., :3]
        blue = (img[..., 2] - img[..., 0] > 0.2).mean()  # the part, shaded blues
        red = ((img[..., 0] > 0.7) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)).mean()
        assert 0.05 < blue < 0.5 and 0.002 < red < 0.05  # part dominant, fixels visible
