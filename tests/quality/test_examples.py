"""The shipped example annotations (examples/): `grasplens metrics` measures every entry, and
the committed files are what examples/make_annotations.py draws."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from grasplens.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_metrics_measures_every_example(capsys, monkeypatch):
    """`grasplens metrics examples/annotations.json`, as README shows it, from the repo root."""
    monkeypatch.chdir(EXAMPLES.parent)
    capsys.readouterr()
    code = main(["metrics", "examples/annotations.json", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    rows = {row["id"]: row for row in json.loads(out)}
    assert sorted(rows) == ["box_centred", "disc_one_sided", "l_shape_heavy_end"]
    assert all(row["error"] is None for row in rows.values())
    assert "3 of 3 entries measured" in err and "warning" not in err
    box, disc = rows["box_centred"], rows["disc_one_sided"]
    assert box["label"] is True and disc["label"] is False
    # The box's contacts' centroid is its centre of mass; the disc's contacts sit on one side.
    assert_allclose(box["q2"], 1.0, atol=1e-9)
    assert disc["q2"] < 0.3 and disc["q1"] < box["q1"]
    assert_allclose(box["q3"], 0.5 * 120 * 90, rtol=1e-9)  # triangle (100,90) (220,90) (160,180)


def test_committed_examples_are_what_the_script_draws(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "make_annotations", EXAMPLES / "make_annotations.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    written = module.main(tmp_path)
    assert json.loads(written.read_text()) == json.loads(
        (EXAMPLES / "annotations.json").read_text()
    )
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == sorted(p.name for p in EXAMPLES.glob("*.png")) and len(pngs) == 4
    for name in pngs:
        drawn = cv2.imread(str(tmp_path / name), cv2.IMREAD_UNCHANGED)
        shipped = cv2.imread(str(EXAMPLES / name), cv2.IMREAD_UNCHANGED)
        assert drawn is not None and shipped is not None, name
        assert_array_equal(drawn, shipped, err_msg=name)


@pytest.mark.parametrize("name", ["box_centred", "disc_one_sided", "l_shape_heavy_end"])
def test_example_images_show_the_annotated_contacts(name):
    """Each contact of the annotation is drawn as a coloured dot on the picture."""
    entry = next(
        e
        for e in json.loads((EXAMPLES / "annotations.json").read_text())["entries"]
        if e["id"] == name
    )
    image = cv2.imread(str(EXAMPLES / entry["image"]))
    for x, y in entry["contacts"]:
        b, g, r = (int(v) for v in image[y, x])
        assert max(b, g, r) - min(b, g, r) > 100, (name, x, y)  # saturated: a finger's colour
    assert np.asarray(entry["contacts"]).shape == (3, 2)
