"""The report commands on small hand-made stage outputs (what the rules run)."""

from __future__ import annotations

import json
import logging

import numpy as np
import pandas as pd
import pytest
import yaml
from PIL import Image

from coralplan.io import write_parquet
from coralplan.layout import REPO_ROOT
from coralplan.provenance import provenance
from coralplan.report.__main__ import main
from coralplan.workflow import validate_config

from .test_compare import factorial, paired
from .test_figures import EPISODE, orbit_frames


@pytest.fixture(scope="module")
def cfg_json() -> str:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        cfg = validate_config(yaml.safe_load(fh))
    cfg["report"]["dpi"] = 50
    return json.dumps(cfg)


def assert_drawn(tmp_path, name, cfg_json):
    """Both files of figure `name` hold a drawn figure stamped with this config's provenance:
    a PNG that decodes to more than a blank canvas, and a PDF."""
    prov = provenance(json.loads(cfg_json))
    stamp = f"coralplan; config {prov['config_hash']}; data: {prov['data_source']}"
    with Image.open(tmp_path / f"{name}.png") as png:
        assert png.format == "PNG" and png.info["Description"] == stamp
        pixels = np.asarray(png.convert("L"))
    assert pixels.std() > 0 and (pixels < 128).mean() > 0.001  # lines and text, not blank
    pdf = (tmp_path / f"{name}.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    # The PDF Subject is a PDF string: its parentheses are escaped.
    escaped = stamp.replace("(", r"\(").replace(")", r"\)")
    assert f"/Subject ({escaped})".encode() in pdf


def outs(tmp_path, name):
    return ["--out", str(tmp_path / f"{name}.png"), str(tmp_path / f"{name}.pdf")]


def test_fig_orbit_picks_and_draws_an_episode(tmp_path, cfg_json, caplog):
    scores = factorial()
    scores["coverage_measure"] = 160.0
    scores.loc[3, ["executed_primitive", "coverage_measure"]] = ["orbit", 132.0]
    eid = scores.loc[3, "episode_id"]
    write_parquet(tmp_path / "Main.parquet", scores)
    episodes = tmp_path / "episodes"
    write_parquet(episodes / f"{eid}.parquet", orbit_frames(132.0), metadata={"episode": {**EPISODE, "episode_id": eid}})  # fmt: skip
    with caplog.at_level(logging.INFO):
        main(["fig-orbit", "--config-json", cfg_json, "--scores", str(tmp_path / "Main.parquet"),
              "--episodes-dir", str(episodes), *outs(tmp_path, "orbit")])  # fmt: skip
    # The one orbit that falls short of the criterion is the episode drawn.
    assert f"orbit sweep of episode {eid}" in caplog.text
    assert_drawn(tmp_path, "orbit", cfg_json)


def test_fig_orbit_missing_episode_log_names_it(tmp_path, cfg_json):
    scores = factorial().assign(coverage_measure=100.0)
    write_parquet(tmp_path / "Main.parquet", scores)
    with pytest.raises(SystemExit, match="does not exist"):
        main(["fig-orbit", "--config-json", cfg_json, "--scores", str(tmp_path / "Main.parquet"),
              "--episodes-dir", str(tmp_path), *outs(tmp_path, "orbit")])  # fmt: skip


def test_fig_kc_sensitivity_conditions(tmp_path, cfg_json):
    write_parquet(tmp_path / "paired.parquet", paired().assign(hw_platform="hardware_emulated"))
    main(["fig-kc", "--config-json", cfg_json, "--paired", str(tmp_path / "paired.parquet"),
          *outs(tmp_path, "kc")])  # fmt: skip
    args = []
    for setting in json.loads(cfg_json)["scoring"]["settings"]:
        write_parquet(tmp_path / f"{setting}.parquet", factorial())
        args += ["--scores", f"{setting}={tmp_path / f'{setting}.parquet'}"]
    main(["fig-sensitivity", "--config-json", cfg_json, *args, *outs(tmp_path, "sens")])
    main(["fig-conditions", "--config-json", cfg_json, "--scores", str(tmp_path / "Main.parquet"),
          *outs(tmp_path, "cond")])  # fmt: skip
    for name in ("kc", "sens", "cond"):
        assert_drawn(tmp_path, name, cfg_json)


def test_fig_confusion_needs_every_reference_predicted(tmp_path, cfg_json):
    ref = pd.DataFrame({"record_id": ["a", "b", "c"], "primitive": ["orbit", "patch", None]})
    pred = pd.DataFrame({"record_id": ["a", "b", "c"], "primitive": ["orbit", "survey", "orbit"],
                         "accepted": [True, False, True]})  # fmt: skip
    for split in ("test", "wild"):
        write_parquet(tmp_path / f"ref_{split}.parquet", ref)
        write_parquet(tmp_path / f"pred_{split}.parquet", pred)
    base = ["fig-confusion", "--config-json", cfg_json, "--references",
            str(tmp_path / "ref_test.parquet"), str(tmp_path / "ref_wild.parquet")]  # fmt: skip
    main([*base, "--predictions", str(tmp_path / "pred_test.parquet"),
          str(tmp_path / "pred_wild.parquet"), *outs(tmp_path, "conf")])  # fmt: skip
    assert_drawn(tmp_path, "conf", cfg_json)
    write_parquet(tmp_path / "pred_wild.parquet", pred.iloc[:1])
    with pytest.raises(SystemExit, match="no prediction for"):
        main([*base, "--predictions", str(tmp_path / "pred_test.parquet"),
              str(tmp_path / "pred_wild.parquet"), *outs(tmp_path, "conf")])  # fmt: skip
