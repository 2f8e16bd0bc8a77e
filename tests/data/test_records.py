import json

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from coralplan.data import records


def _record(rid, image, **overrides):
    row = {
        "record_id": rid,
        "image": image,
        "health": "healthy",
        "instruction": "Circle the colony and look at it from every side.",
        "plan": {
            "primitive": "orbit",
            "view": "oblique",
            "priority": "high",
            "task_type": "structure_inspection",
        },
        "source": "synthetic",
    }
    row.update(overrides)
    return row


@pytest.fixture
def release(tmp_path):
    root = tmp_path / "release"
    (root / "img").mkdir(parents=True)
    for i in range(3):
        Image.fromarray(np.full((8, 8, 3), 40 * i, np.uint8)).save(root / "img" / f"{i}.png")
    return root


def _write_manifest(root, rows, name="manifest.jsonl"):
    path = root / name
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return name


def test_release_loads_and_copies_images(release, tmp_path):
    rows = [_record(f"r{i}", f"img/{i}.png") for i in range(3)]
    out = tmp_path / "out"
    table = records.load_release(release, _write_manifest(release, rows), out)
    assert list(table.columns) == list(records.RECORD_COLUMNS)
    assert table["primitive"].tolist() == ["orbit"] * 3
    assert (out / "images" / "r1.png").read_bytes() == (release / "img" / "1.png").read_bytes()


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"health": None}, "record bad: missing slot 'health'"),
        ({"health": "sick"}, "record bad: unknown health label 'sick'"),
        (
            {
                "plan": {
                    "primitive": "hover",
                    "view": "oblique",
                    "priority": "high",
                    "task_type": "reconstruction",
                }
            },
            "unknown primitive label 'hover'",
        ),
        (
            {"plan": {"view": "oblique", "priority": "high", "task_type": "reconstruction"}},
            "missing slot 'primitive'",
        ),
        ({"image": "img/missing.png"}, "does not exist"),
        ({"image": "../outside.png"}, "escapes the data root"),
        ({"image": "/etc/passwd"}, "is absolute"),
        ({"image": "img/broken.png"}, "is unreadable"),
        ({"source": "drone"}, "unknown source 'drone'"),
        ({"record_id": "../x"}, "record_id must be"),
    ],
)
def test_each_validation_error_names_the_record_and_writes_nothing(
    release, tmp_path, override, message
):
    (release / "img" / "broken.png").write_bytes(b"not a png")
    (release.parent / "outside.png").write_bytes((release / "img" / "0.png").read_bytes())
    bad = {**_record("bad", "img/1.png"), **override}
    rows = [_record("good", "img/0.png"), bad]
    out = tmp_path / "out"
    with pytest.raises(records.RecordError, match=message.replace("(", r"\(").replace(")", r"\)")):
        records.load_release(release, _write_manifest(release, rows), out)
    assert not out.exists()


def test_duplicate_ids_and_bad_json_lines(release, tmp_path):
    rows = [_record("same", "img/0.png"), _record("same", "img/1.png")]
    with pytest.raises(records.RecordError, match="record same: duplicate record_id"):
        records.load_release(release, _write_manifest(release, rows), tmp_path / "o")
    (release / "broken.jsonl").write_text('{"record_id": "a"}\n{oops\n')
    with pytest.raises(records.RecordError, match="line 2: invalid JSON"):
        records.load_release(release, "broken.jsonl", tmp_path / "o")


def test_csv_and_parquet_manifests_with_flat_plans(release, tmp_path):
    flat = []
    for i in range(3):
        row = _record(f"r{i}", f"img/{i}.png")
        flat.append({**{k: v for k, v in row.items() if k != "plan"}, **row["plan"]})
    frame = pd.DataFrame(flat)
    frame.to_csv(release / "m.csv", index=False)
    frame.to_parquet(release / "m.parquet")
    a = records.load_release(release, "m.csv", tmp_path / "a")
    b = records.load_release(release, "m.parquet", tmp_path / "b")
    pd.testing.assert_frame_equal(a, b)


def test_incomplete_wild_records_may_lack_labels(release, tmp_path):
    rows = [_record("w1", "img/0.png", source="wild", complete=False, health=None, plan=None)]
    table = records.load_release(release, _write_manifest(release, rows), tmp_path / "o")
    assert not table["complete"].iloc[0]
