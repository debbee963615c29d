"""The .bpt reader on the real Utah teapot: 32 patches that meet where they should, oriented out."""
import numpy as np
import pytest

from offset_inspector.core.formats import bpt
from offset_inspector.core.errors import InputError

from ...conftest import TEAPOT

RINGS = {"rim": range(0, 4), "upper body": range(4, 8), "lower body": range(8, 12),
         "lid top": range(20, 24), "lid bottom": range(24, 28), "bottom": range(28, 32)}
STACKED = [(0, 4), (1, 5), (2, 6), (3, 7), (4, 8), (5, 9), (6, 10), (7, 11),
           (20, 24), (21, 25), (22, 26), (23, 27), (12, 14), (13, 15), (16, 18), (17, 19)]
HALVES = [(12, 13), (13, 12), (14, 15), (15, 14), (16, 17), (17, 16), (18, 19), (19, 18)]
BODY_TO_BOTTOM = [(8, 31), (9, 30), (10, 29), (11, 28)]
T = np.random.default_rng(7).uniform(0, 1, 25)
ZEROS, ONES = np.zeros_like(T), np.ones_like(T)


@pytest.fixture(scope="module")
def teapot():
    return bpt.read(TEAPOT)


def test_32_bicubic_bezier_patches(teapot):
    assert len(teapot) == 32
    assert [p.name for p in teapot] == [f"teapot.{i:02d}" for i in range(32)]
    for patch in teapot:
        assert patch.degree == (3, 3) and patch.shape == (4, 4) and not patch.rational
        assert all(np.array_equal(k, [0, 0, 0, 0, 1, 1, 1, 1]) for k in patch.knots)


def test_first_row_of_the_file_is_the_v0_boundary(teapot):
    # the file starts "1.4 0.0 2.4", "1.4 -0.784 2.4": points[i][0] is point i of the first row
    assert np.array_equal(teapot[0].points[0, 0], [1.4, 0.0, 2.4])
    assert np.array_equal(teapot[0].points[1, 0], [1.4, -0.784, 2.4])
    assert np.array_equal(teapot[0].points[0, 1], [1.3375, 0.0, 2.53125])


def boundary(patch, side):
    """The boundary curve at random parameters: side u0, u1, v0, v1."""
    u, v = {"u0": (ZEROS, T), "u1": (ONES, T), "v0": (T, ZEROS), "v1": (T, ONES)}[side]
    return patch.evaluate(u, v)


@pytest.mark.parametrize("ring", sorted(RINGS))
def test_neighbours_around_a_ring_share_boundaries(teapot, ring):
    patches = list(RINGS[ring])
    for a, b in zip(patches, patches[1:] + patches[:1]):
        assert np.array_equal(teapot[a].points[3], teapot[b].points[0])
        assert np.array_equal(boundary(teapot[a], "u1"), boundary(teapot[b], "u0"))


def test_stacked_and_mirrored_neighbours_share_boundaries(teapot):
    for a, b in STACKED:
        assert np.array_equal(boundary(teapot[a], "v1"), boundary(teapot[b], "v0")), (a, b)
    for a, b in HALVES:  # the handle and the spout are each two halves joined on both sides
        assert np.array_equal(boundary(teapot[a], "u1"), boundary(teapot[b], "u0")), (a, b)
    for a, b in BODY_TO_BOTTOM:  # the body's last row is the bottom's, run the other way
        assert np.array_equal(teapot[a].points[:, 3], teapot[b].points[::-1, 3]), (a, b)


def test_lid_top_and_bottom_have_collapsed_boundaries(teapot):
    for patches, pole in ((RINGS["lid top"], [0, 0, 3.15]), (RINGS["bottom"], [0, 0, 0])):
        for index in patches:
            patch = teapot[index]
            assert np.array_equal(patch.points[:, 0], np.tile(pole, (4, 1)))
            ders = patch.derivatives(T, ZEROS, order=1)
            assert np.allclose(ders[0, 0], pole, rtol=0, atol=1e-15)
            assert np.allclose(ders[1, 0], 0, rtol=0, atol=1e-12)  # S_u = 0: no normal there
            assert np.all(np.linalg.norm(ders[0, 1], axis=-1) > 0)


def test_normals_point_out_of_the_teapot(teapot):
    u, v = np.meshgrid(np.linspace(0.1, 0.9, 5), np.linspace(0.1, 0.9, 5))
    u, v = u.ravel(), v.ravel()
    for index in range(32):
        ders = teapot[index].derivatives(u, v, order=1)
        normal, point = np.cross(ders[1, 0], ders[0, 1]), ders[0, 0]
        if index in (*RINGS["upper body"], *RINGS["lower body"]):
            assert np.all(np.einsum("mc,mc->m", normal[:, :2], point[:, :2]) > 0), index
        if index in RINGS["bottom"]:
            assert np.all(normal[:, 2] < 0), index
        if index in RINGS["lid bottom"]:
            assert np.all(normal[:, 2] > 0), index


# ------------------------------------------------------------------- malformed files

def first_patch_lines():
    return TEAPOT.read_text().splitlines()[1:18]


def one_patch(lines=None):
    return "\n".join(["1"] + (lines or first_patch_lines())) + "\n"


def test_one_patch_file_named_after_its_stem(tmp_path):
    path = tmp_path / "cup.bpt"
    path.write_text(one_patch())
    (patch,) = bpt.read(path)
    assert patch.name == "cup.00"


BAD = {
    "empty": ("", "patch count"),
    "count text": ("many\n" + "\n".join(first_patch_lines()), "line 1: expected the patch count"),
    "count zero": ("0\n", "at least 1"),
    "count too big": ("2\n" + "\n".join(first_patch_lines()), "file ends where the degrees"),
    "degrees text": (one_patch(["3 x"] + first_patch_lines()[1:]), "line 2: expected the degrees"),
    "degree zero": (one_patch(["0 3"] + first_patch_lines()[1:]), "patch 0: degrees"),
    "truncated": (one_patch(first_patch_lines()[:10]), "file ends where patch 0"),
    "two numbers": (one_patch(first_patch_lines()[:5] + ["1.0 2.0"] + first_patch_lines()[6:]),
                    "line 7: expected three finite numbers"),
    "nan": (one_patch(first_patch_lines()[:3] + ["nan 0 0"] + first_patch_lines()[4:]),
            "line 5: expected three finite numbers"),
    "word": (one_patch(first_patch_lines()[:3] + ["1 2 z"] + first_patch_lines()[4:]), "line 5"),
    "extra": (one_patch() + "1 2 3\n", "line 19: unexpected content"),
}


@pytest.mark.parametrize("rule", sorted(BAD))
def test_malformed_file_is_refused_with_its_line(rule):
    text, expected = BAD[rule]
    with pytest.raises(InputError, match=expected):
        bpt.loads(text, source="cup.bpt")


def test_blank_lines_are_allowed_and_the_sample_is_valid():
    text = one_patch().replace("\n3 3\n", "\n\n3 3\n\n")
    assert len(bpt.loads(text)) == 1


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(InputError, match="nothing.bpt: cannot read"):
        bpt.read(tmp_path / "nothing.bpt")
