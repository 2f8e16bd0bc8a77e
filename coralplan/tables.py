"""One writer for every table: LaTeX (booktabs), Markdown and CSV with provenance.

A table is a list of rows of display strings, already rounded by the caller
from one scored Parquet file. `±` in a cell becomes `$\\pm$` in LaTeX; `--`
marks an unreported cell, as in the paper. Provenance goes into a `%` comment
(.tex), an HTML comment (.md) and `#` header lines (.csv; read it back with
`pandas.read_csv(path, comment="#")`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path
from typing import Any

from coralplan.io import write_text


@dataclass
class Row:
    cells: Sequence[str]
    bold: Sequence[int] = ()  # indices of cells printed in bold
    shade: bool = False  # grey background (the paper's class-frequency rows)
    rule_before: bool = False  # a \midrule above the row (LaTeX only), e.g. before 'Overall'


@dataclass
class Section:
    """A full-width italic sub-heading row, e.g. 'Full model'."""

    title: str
    rule_before: bool = True


@dataclass
class Table:
    name: str
    caption: str
    columns: Sequence[str]
    rows: list[Row | Section] = field(default_factory=list)
    colspec: str | None = None  # LaTeX column spec, default '@{}l' + 'c'*(n-1) + '@{}'
    tex_header: Sequence[str] | None = None  # LaTeX header lines replacing the column labels
    notes: Sequence[str] = ()

    def add(
        self, *cells: Any, bold: Sequence[int] = (), shade: bool = False, rule_before: bool = False
    ) -> None:
        self.rows.append(Row([str(c) for c in cells], bold, shade, rule_before))

    def section(self, title: str, rule_before: bool = True) -> None:
        self.rows.append(Section(title, rule_before))


def round_half_up(value: float, digits: int = 1) -> str:
    """Round as printed tables do (half away from zero): 81.25 -> '81.3'.

    Python's own formatting rounds the binary value half to even; the decimal
    shortest representation of the float is rounded instead.
    """
    quantum = Decimal(1).scaleb(-digits)
    return str(Decimal(repr(float(value))).quantize(quantum, rounding=ROUND_HALF_UP))


def _missing(value: float | None) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def fmt_pct(fraction: float, digits: int = 1) -> str:
    """A fraction as a percentage string, '--' when undefined."""
    if _missing(fraction):
        return "--"
    return round_half_up(100.0 * fraction, digits)


def fmt_num(value: float, digits: int = 1) -> str:
    if _missing(value):
        return "--"
    return round_half_up(value, digits)


def fmt_mean_sd(mean: float, sd: float | None, digits: int = 1) -> str:
    """'mean ± sd' (both already on the display scale); just the mean when sd is undefined."""
    if _missing(mean):
        return "--"
    if _missing(sd):
        return round_half_up(mean, digits)
    return f"{round_half_up(mean, digits)} ± {round_half_up(sd, digits)}"


def fmt_count(k: int, n: int, fraction_digits: int = 1) -> str:
    """'84.0 (121/144)'."""
    return f"{fmt_pct(k / n if n else float('nan'), fraction_digits)} ({k}/{n})"


_TEX_SPECIAL = {"&": r"\&", "%": r"\%", "_": r"\_", "#": r"\#", "$": r"\$"}


def _tex_escape(text: str) -> str:
    return re.sub(r"[&%_#$]", lambda m: _TEX_SPECIAL[m.group()], text)


# For header lines a caller writes itself (Table.tex_header).
tex_escape = _tex_escape


def _tex_cell(text: str, bold: bool) -> str:
    if "±" in text:
        mean, sd = (part.strip() for part in text.split("±"))
        body = f"{mean}\\pm{sd}"
        return f"$\\mathbf{{{body}}}$" if bold else f"${body}$"
    out = _tex_escape(text)
    return f"\\textbf{{{out}}}" if bold and out != "--" else out


def render_tex(table: Table, provenance: Mapping[str, Any]) -> str:
    ncol = len(table.columns)
    colspec = table.colspec or "@{}l" + "c" * (ncol - 1) + "@{}"
    lines = [f"% {line}" for line in _provenance_lines(provenance)]
    lines += [
        r"\begin{table}[t]",
        r"\centering",
        f"\\caption{{{table.caption}}}",
        f"\\label{{tab:{table.name}}}",
        r"\footnotesize",
        f"\\begin{{tabular}}{{{colspec}}}",
        r"\toprule",
    ]
    if table.tex_header:
        lines += list(table.tex_header)
    else:
        lines.append(" & ".join(_tex_escape(c) for c in table.columns) + r" \\")
    lines.append(r"\midrule")
    first = True
    for row in table.rows:
        if isinstance(row, Section):
            if row.rule_before and not first:
                lines.append(r"\midrule")
            lines.append(
                f"\\multicolumn{{{ncol}}}{{@{{}}l}}{{\\emph{{{_tex_escape(row.title)}}}}}\\\\"
            )
        else:
            cells = [_tex_cell(c, i in row.bold) for i, c in enumerate(row.cells)]
            if row.rule_before and not first:
                lines.append(r"\midrule")
            prefix = r"\rowcolor{black!6} " if row.shade else ""
            lines.append(prefix + " & ".join(cells) + r" \\")
        first = False
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def _md_escape(text: str) -> str:
    return str(text).replace("|", r"\|")


def render_md(table: Table, provenance: Mapping[str, Any]) -> str:
    lines = [f"<!-- {line} -->" for line in _provenance_lines(provenance)]
    lines += [f"**Table: {table.caption}**", ""]
    lines.append("| " + " | ".join(_md_escape(c) for c in table.columns) + " |")
    lines.append("|" + "|".join(["---"] * len(table.columns)) + "|")
    for row in table.rows:
        if isinstance(row, Section):
            lines.append(f"| *{_md_escape(row.title)}* |" + " |" * (len(table.columns) - 1))
        else:
            cells = [
                f"**{_md_escape(c)}**" if i in row.bold and c != "--" else _md_escape(c)
                for i, c in enumerate(row.cells)
            ]
            lines.append("| " + " | ".join(cells) + " |")
    for note in table.notes:
        lines += ["", note]
    return "\n".join(lines) + "\n"


def render_csv(table: Table, provenance: Mapping[str, Any]) -> str:
    buf = io.StringIO()
    buf.write(csv_provenance_header(provenance))
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["section", *table.columns])
    section = ""
    for row in table.rows:
        if isinstance(row, Section):
            section = row.title
        else:
            writer.writerow([section, *row.cells])
    return buf.getvalue()


def ordered_levels(values: Sequence[Any], order: Sequence[str] = ()) -> list[str]:
    """The levels present in `values` in the config's order (`sim.targets`,
    `sim.turbidity`: clear < low < medium < high, `sim.lighting`), never alphabetical;
    a level the order does not name follows, sorted. Missing values are dropped."""
    present = {str(v) for v in values if v is not None and v == v}
    return [o for o in order if o in present] + sorted(present - set(order))


def csv_provenance_header(provenance: Mapping[str, Any]) -> str:
    """The `#` lines that open every CSV the workflow writes."""
    return "".join(f"# {line}\n" for line in _provenance_lines(provenance))


def _provenance_lines(provenance: Mapping[str, Any]) -> list[str]:
    lines = []
    for key in sorted(provenance):
        value = provenance[key]
        text = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
        lines.append(f"{key}: {text}")
    return lines


def write_table(stem: str | Path, table: Table, provenance: Mapping[str, Any]) -> list[Path]:
    """Write `<stem>.tex`, `<stem>.md` and `<stem>.csv`; return the paths."""
    stem = Path(stem)
    outputs = []
    for suffix, render in ((".tex", render_tex), (".md", render_md), (".csv", render_csv)):
        path = stem.with_suffix(suffix)
        write_text(path, render(table, provenance))
        outputs.append(path)
    return outputs
