"""`python <repo> demo --out DIR` in a fresh process: a non-blank picture of bottle and torus."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    """(output folder, summary printed by the command) of one demo run in a fresh process."""
    out = tmp_path_factory.mktemp("demo")
    done = subprocess.run([sys.executable, str(ROOT), "demo", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    summary_line = [line for line in done.stdout.splitlines() if "demo written to" in line][-1]
    return out, json.loads(summary_line[summary_line.index("{"):])


@pytest.fixture(scope="module")
def picture(demo_run):
    """The demo's PNG as (height, width, 4) sRGB floats, top row first."""
    out, summary = demo_run
    path = out / "demo.png"
    assert pathlib.Path(summary["png"]) == path.resolve()
    assert path.is_file() and path.stat().st_size > 10_000
    import bpy
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1]


def test_summary_names_the_meshes_and_the_g1_join(demo_run):
    _, summary = demo_run
    assert summary["objects"] == ["Body", "Shoulder", "Torus (converted)"]
    assert summary["vertices"] > 1000 and summary["faces"] > 1000
    join = summary["bottle_join"]
    assert join["gap"] == 0.0 and join["max_normal_angle_rad"] < 1e-9
    assert join["cross_derivative_ratio"] == pytest.approx([1.5, 1.5], rel=1e-12)
    assert 0.0 <= summary["torus_conversion_error"] < 1e-5  # DESIGN: 1e-5 of the diagonal


def background_mask(picture):
    """Pixels within 2/255 of the most common colour: the background (Workbench dithers)."""
    rgb = np.round(picture[..., :3] * 255).astype(int)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    values, counts = np.unique(keys, return_counts=True)
    background = values[np.argmax(counts)]
    colour = np.array([(background >> 16) & 255, (background >> 8) & 255, background & 255])
    return np.abs(rgb - colour).max(axis=-1) <= 2


def test_picture_has_the_requested_size_and_is_opaque(picture):
    assert picture.shape == (540, 960, 4)
    assert np.all(picture[..., 3] == 1.0)


def test_objects_cover_a_reasonable_part_of_the_picture_and_stay_in_frame(picture):
    background = background_mask(picture)
    covered = 1.0 - background.mean()
    assert 0.1 < covered < 0.8
    border = np.concatenate([background[0], background[-1], background[:, 0], background[:, -1]])
    assert border.all(), "an object touches the edge of the picture"


def test_bottle_blues_and_torus_orange_are_both_there_with_shading(picture):
    rgb = picture[..., :3][~background_mask(picture)]
    blue = (rgb[:, 2] > rgb[:, 0] + 0.15)
    orange = (rgb[:, 0] > rgb[:, 2] + 0.2) & (rgb[:, 0] > rgb[:, 1])
    assert blue.mean() > 0.3 and orange.mean() > 0.1
    distinct = len(np.unique(np.round(rgb * 255).astype(int), axis=0))
    assert distinct > 200, "flat colours: no lighting"
