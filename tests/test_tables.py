import pandas as pd

from coralplan.tables import Table, fmt_count, fmt_mean_sd, fmt_pct, render_tex, write_table


def _table():
    table = Table("demo", "Demo 100% table", ["Setting", "O|S=1", "Prim"])
    table.section("References")
    table.add("Majority_class", "--", "31.1", shade=True)
    table.section("Full model")
    table.add("CoralPlan", "58.8", fmt_mean_sd(74.44, 1.06), bold=[0, 2])
    table.add("Overall", "1", "2", rule_before=True)
    return table


def test_formatters_round_as_printed():
    assert fmt_pct(97 / 144) == "67.4"
    assert fmt_pct(float("nan")) == "--"
    assert fmt_mean_sd(74.44, 1.06) == "74.4 ± 1.1"
    assert fmt_mean_sd(74.44, float("nan")) == "74.4"
    assert fmt_count(121, 144) == "84.0 (121/144)"
    assert fmt_pct(39 / 48) == "81.3"  # 81.25: half up, as the paper prints it
    assert fmt_pct(-0.00125, 2) == "-0.13"


def test_tex_uses_booktabs_pm_and_escapes():
    tex = render_tex(_table(), {"config_hash": "abc"})
    assert tex.startswith("% config_hash: abc\n")
    assert r"\toprule" in tex and r"\midrule" in tex and r"\bottomrule" in tex
    assert r"$\mathbf{74.4\pm1.1}$" in tex
    assert r"\rowcolor{black!6} Majority\_class & -- & 31.1 \\" in tex
    assert "\\midrule\nOverall & 1 & 2 \\\\" in tex
    assert r"\caption{Demo 100% table}" in tex  # captions are LaTeX, passed through


def test_all_three_files_and_provenance(tmp_path):
    paths = write_table(tmp_path / "demo", _table(), {"config_hash": "abc", "packages": {"x": "1"}})
    assert [p.suffix for p in paths] == [".tex", ".md", ".csv"]
    md = (tmp_path / "demo.md").read_text()
    assert r"O\|S=1" in md and "**74.4 ± 1.1**" in md
    frame = pd.read_csv(tmp_path / "demo.csv", comment="#")
    assert frame.columns.tolist() == ["section", "Setting", "O|S=1", "Prim"]
    assert frame.loc[1, "Prim"] == "74.4 ± 1.1"
    assert "# config_hash: abc" in (tmp_path / "demo.csv").read_text()
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind
