"""``grasplens reproduce context-transfer``: the paper's protocol on built-ins, end to end (real
simulation, 200 hypotheses, 2 workers), its resume, its JSON and report, the pose rule and the
one-line errors of bad options."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.analysis import paper_seed001 as paper
from grasplens.cli import main
from grasplens.database import summary
from grasplens.errors import ConfigError
from grasplens.objects import load_object
from grasplens.report import render_report
from grasplens.report.reproduction import reproduction_sections
from grasplens.reproduce import choose_poses, parse_mass, parse_object

N_HYP = 200
OBJECTS = ["--object", "cup=mug", "--object", "tomato=sphere:0.033",
           "--object", "corny=box:0.07x0.19x0.28"]  # fmt: skip


def _grasplens(*argv: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run(
        [sys.executable, "-m", "grasplens", *argv],
        capture_output=True, text=True, timeout=900, env=env,
    )  # fmt: skip


def _reproduce(out: Path, *extra: str) -> subprocess.CompletedProcess:
    return _grasplens(
        "reproduce", "context-transfer", *OBJECTS, "--hypotheses", str(N_HYP), "--workers", "2",
        "--no-progress", "--out", str(out), *extra,
    )  # fmt: skip


@pytest.fixture(scope="module")
def first(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("reproduce") / "context-transfer"
    done = _reproduce(out, "--json")
    assert done.returncode == 0, done.stderr
    return out, done


@pytest.fixture(scope="module")
def second(first) -> subprocess.CompletedProcess:
    out, _ = first
    done = _reproduce(out)
    assert done.returncode == 0, done.stderr
    return done


# ------------------------------------------------------------------------------------ end to end
def test_the_json_has_every_paper_cell_with_ours_and_the_difference(first):
    out, done = first
    data = json.loads(done.stdout)
    tables = data["tables"]
    assert {k: len(v) for k, v in tables.items()} == {"table2": 90, "table3": 120, "table4": 30}
    for records in tables.values():
        for r in records:
            assert {
                "object",
                "context",
                "gripper",
                "preshape",
                "paper",
                "ours",
                "difference",
            } <= set(r)
            if r["paper"] is not None and r["ours"] is not None:
                assert r["difference"] == pytest.approx(r["ours"] - r["paper"])
            else:
                assert r["difference"] is None
    # Every object was simulated, so every Table 2 and Table 3 cell has a value of ours.
    assert all(r["ours"] is not None for r in tables["table2"] if r["measure"] == "with collisions")
    assert all(isinstance(r["ours"], int) for r in tables["table3"])
    assert json.loads((out / "context-transfer.json").read_text()) == data


def test_our_table2_is_what_the_databases_hold(first):
    out, done = first
    data = json.loads(done.stdout)
    rows = summary(out / "cup-sdh")
    rate = rows[(rows["preshape"] == "cpar") & (rows["context"] == "free_float")].iloc[0]
    (cell,) = [
        r for r in data["tables"]["table2"]
        if (r["object"], r["context"], r["preshape"], r["measure"])
        == ("cup", "float", "cpar", "with collisions")
    ]  # fmt: skip
    assert cell["ours"] == pytest.approx(100 * rate["success_rate_all"])
    assert cell["paper"] == 42.6
    # Table 3's four cells of a matrix count the paired, non-colliding hypotheses.
    cells = [
        r["ours"] for r in data["tables"]["table3"]
        if (r["object"], r["context"], r["preshape"]) == ("cup", "upright", "cpar")
    ]  # fmt: skip
    assert len(cells) == 4 and 0 < sum(cells) <= N_HYP


def test_the_chosen_poses_are_printed_and_recorded(first):
    out, done = first
    data = json.loads(done.stdout)
    contexts = 0
    for text in OBJECTS[1::2]:  # "cup=mug", ...
        name, _, spec = text.partition("=")
        side, upright = choose_poses(load_object(spec), name)
        for pose in (side, upright):
            assert f"pose: {pose.describe()}" in done.stderr  # printed before simulating
            assert pose.to_dict() in data["poses"]
        contexts += len({"free_float", side.context, upright.context})
    poses = {(p["object"], p["label"]): p for p in data["poses"]}
    assert poses[("cup", "upright")]["z_angle_deg"] == pytest.approx(0.0, abs=1.0)
    assert poses[("cup", "side")]["z_angle_deg"] == pytest.approx(90.0, abs=1.0)
    # Each object with each gripper (1 + 4 preshapes) in float, side and upright.
    assert data["simulated"] == N_HYP * 5 * contexts
    assert data["already_stored"] == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == [
        f"{o}-{g}" for o in ("corny", "cup", "tomato") for g in ("parallel_jaw", "sdh")
    ]


def test_a_second_run_resumes_without_simulating(first, second):
    out, done = first
    assert f"0 trials simulated, {json.loads(done.stdout)['simulated']} already stored" in (
        second.stderr
    )
    assert "Table 2: success %" in second.stdout and "Table 4: MCC" in second.stdout
    assert f"report: {out / 'report.html'}" in second.stdout
    again = json.loads((out / "context-transfer.json").read_text())
    assert again["tables"] == json.loads(done.stdout)["tables"]
    assert again["simulated"] == 0


def test_the_text_lays_ours_beside_the_paper_s_numbers(second):
    text = second.stdout
    # Table 4's row for the cup on its side starts with the paper's 0.55 in the cpar column.
    table4 = text[text.index("Table 4: MCC") :]
    (row,) = [line for line in table4.splitlines() if line.startswith("cup ")]
    assert row.split()[:3] == ["cup", "side", "0.55"]
    assert "SDH-2 cpar" in text and "PG 70" in text and "c0" not in text
    for pattern in paper.PATTERNS:
        assert f"- {pattern.name}: paper holds" in text


class _Parser(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.open: list[str] = []
        self.sections: list[str] = []
        self._in_h2 = False

    def handle_starttag(self, tag, attrs):
        if tag not in {"meta", "img", "br", "link"}:
            self.open.append(tag)
        self._in_h2 = tag == "h2"

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, (self.open[-3:], tag)
        self.open.pop()
        self._in_h2 = False

    def handle_data(self, data):
        if self._in_h2:
            self.sections.append(data)


def test_the_report_renders_the_reproduction_sections(first):
    out, _ = first
    document = (out / "report.html").read_text(encoding="utf-8")
    parser = _Parser()
    parser.feed(document)
    assert parser.open == []  # every element closed in order
    assert parser.sections == [
        "Context transfer of grasp databases reproduced: setup and findings",
        "Table 2 beside the paper's: success rates",
        "Table 3 beside the paper's: confusion matrices",
        "Table 4 beside the paper's: MCC",
    ]
    assert "data:image/png;base64," in document
    assert "<td>933</td>" in document  # a paper cell: corny, side, cpar, FP


def test_a_resume_with_another_object_under_the_same_name_is_refused(first, capsys):
    out, _ = first
    argv = ["reproduce", "context-transfer", "--object", "cup=box", "--hypotheses", str(N_HYP),
            "--workers", "1", "--no-progress", "--out", str(out)]  # fmt: skip
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0
    assert err[-1].startswith("error: ") and "cup-parallel_jaw" in err[-1]


# ------------------------------------------------------------------------------------- the poses
def test_upright_stands_the_object_on_its_base_and_side_lays_it_on_its_largest_face():
    box = load_object("box:0.07x0.19x0.28")
    side, upright = choose_poses(box, "corny")
    assert upright.z_angle == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(upright.down, (0, 0, -1), atol=1e-9)
    assert side.z_angle == pytest.approx(90.0, abs=1e-6)
    np.testing.assert_allclose(np.abs(side.down), (1, 0, 0), atol=1e-9)  # on the 0.19 x 0.28 face
    assert not side.nearest and not upright.nearest
    assert side.probability > upright.probability


def test_upright_is_never_the_object_upside_down():
    mug = load_object("mug")
    side, upright = choose_poses(mug, "cup")
    assert upright.down[2] == pytest.approx(-1.0)  # its foot down, not its rim
    assert side.z_angle == pytest.approx(90.0, abs=1e-6)


def _tilted_box(path: Path) -> Path:
    """A 4 x 6 x 8 cm box whose object z axis is its body diagonal: every face normal is
    54.7 deg from z, so no resting pose has z within 30 deg of up or of horizontal."""
    import trimesh

    box = trimesh.creation.box(extents=(0.04, 0.06, 0.08))
    diagonal = np.ones(3) / np.sqrt(3)
    box.apply_transform(trimesh.geometry.align_vectors(diagonal, [0, 0, 1]))
    box.export(path)
    return path


def test_without_a_pose_in_the_tolerance_the_nearest_is_taken_and_marked(tmp_path):
    model = load_object(_tilted_box(tmp_path / "tilted.obj"), mass=0.1, decomposition="hull")
    side, upright = choose_poses(model, "corny")
    assert side.nearest and upright.nearest
    assert upright.z_angle == pytest.approx(54.7, abs=0.5)  # closest to up: z 54.7 deg away
    assert "(nearest: none within the tolerance)" in upright.describe()


def test_side_and_upright_on_one_pose_share_one_context(tmp_path, monkeypatch):
    import grasplens.reproduce as reproduce

    chosen = reproduce.choose_poses

    def one_pose(model, name):
        side, _ = chosen(model, name)
        return side, dataclasses.replace(side, label="upright")

    monkeypatch.setattr(reproduce, "choose_poses", one_pose)
    result = reproduce.reproduce_seed001(
        [parse_object("cup=mug")], tmp_path / "out", hypotheses=10, workers=1
    )
    assert result.simulated == 10 * 5 * 2  # free_float and the one table context
    assert any("side and upright are the same stable pose" in n for n in result.notes)
    t4 = result.comparison["table4"]
    cup = t4[(t4["object"] == "cup") & (t4["preshape"] == "cpar")]
    assert list(cup["context"]) == ["side", "upright"]
    assert cup["ours"].iloc[0] == cup["ours"].iloc[1] or cup["ours"].isna().all()


# ------------------------------------------------------------------------------------ bad values
@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--object", "cup"], "--object 'cup'; expected NAME=SPEC"),
        (["--object", "=mug"], "--object '=mug'; expected NAME=SPEC"),
        (["--object", "cup="], "--object 'cup='; expected NAME=SPEC"),
        (
            ["--object", "plate=mug"],
            "'plate' is not an object of the paper's experiment; expected one of corny",
        ),
        (["--object", "cup=nosuch"], "--object cup=nosuch: object 'nosuch'"),
        (["--object", "cup=/nonexistent/cup.obj"], "--object cup=/nonexistent/cup.obj: mesh"),
        (["--object", "cup=mug", "--object", "cup=box"], "--object cup=... is given twice"),
        (["--object", "cup=mug", "--mass", "cup=-1"], "--mass 'cup=-1'; expected NAME=KG"),
        (["--object", "cup=mug", "--mass", "cup"], "--mass 'cup'; expected NAME=KG"),
        (["--object", "cup=mug", "--mass", "corny=0.4"], "--mass for 'corny', which no --object"),
        (["--out", "x"], "Missing option '--object'"),
    ],
)
def test_bad_options_are_one_line_errors(capsys, tmp_path, argv, expected):
    full = ["reproduce", "context-transfer", "--no-progress", *argv]
    if "--out" not in argv:
        full += ["--out", str(tmp_path / "out")]
    code = main(full)
    err = capsys.readouterr().err
    assert code != 0
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ") and expected in lines[0], lines[0]
    assert not (tmp_path / "out").exists()  # nothing simulated or written


def test_a_paper_without_a_reproduction_is_refused_by_its_name(capsys, tmp_path):
    code = main(["reproduce", "power-grasp", "--object", "cup=mug", "--out", str(tmp_path)])
    assert code != 0
    err = capsys.readouterr().err
    assert "'power-grasp' (Power grasp on incomplete point clouds) has no reproduction" in err
    assert "expected one of context-transfer" in err


def test_parse_functions_make_paths_absolute_and_read_masses(tmp_path, monkeypatch):
    mesh = tmp_path / "can.obj"
    mesh.write_text("v 0 0 0\n")
    monkeypatch.chdir(tmp_path)
    assert parse_object("tomato=can.obj").spec == str(mesh.resolve())
    assert parse_object(" cup = mug ").spec == "mug"
    assert parse_mass("corny=0.411") == ("corny", 0.411)
    with pytest.raises(ConfigError, match="positive mass"):
        parse_mass("corny=nan")


def test_help_has_examples(capsys):
    assert main(["reproduce", "--help"]) == 0
    out = capsys.readouterr().out
    assert "Examples:" in out and "grasplens reproduce context-transfer --object cup=mug" in out
    assert "seed" not in out.replace("--seed", "").replace("Random seed", "")


# ---------------------------------------------------------------------------- the report section
def test_the_section_shows_paper_ours_and_difference_in_each_cell():
    cells = paper.paper_cells()
    ours = {k: v.copy() for k, v in cells.items()}
    ours["table4"]["value"] = ours["table4"]["value"] + 0.1
    comparison = paper.compare(ours)
    setup = pd.DataFrame([{"object": "cup", "ours": "mug <b>", "side": "table:0"}])
    sections = reproduction_sections(
        comparison, paper.pattern_table(comparison), setup, notes=["a note"], hypotheses=200
    )
    assert [s.title for s in sections][1:] == [
        "Table 2 beside the paper's: success rates",
        "Table 3 beside the paper's: confusion matrices",
        "Table 4 beside the paper's: MCC",
    ]
    table4 = sections[3].html
    assert "<td>0.86</td><td>0.96</td><td>+0.10</td>" in table4  # cup, side, PG 70
    assert "mug &lt;b&gt;" in sections[0].html  # text from data is escaped
    assert "200 hypotheses per object" in sections[0].html
    render_report("r", sections, meta={})  # renders as a whole
