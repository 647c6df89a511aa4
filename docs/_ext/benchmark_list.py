"""The benchmarks page, built from the repository when the docs are:

* ``{benchmark-list}``: the scripts in ``benchmarks/``, each with the first
  paragraph of its docstring;
* ``{benchmark-results}``: every ``benchmarks/results/*.json`` the scripts
  wrote with ``--record``, with its commit, date, machine and command.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _summary(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return doc.strip().split("\n\n")[0].replace("\n", " ")


class BenchmarkList(SphinxDirective):
    def run(self):
        rows = [(nodes.literal(command, command), nodes.Text(_summary(path)))
                for path in sorted(BENCHMARKS.glob("*.py"))
                if not path.name.startswith("_")
                for command in [f"python benchmarks/{path.name}"]]
        return [_table(rows, (30, 70))]


def _flat(figures: dict, prefix: str = "") -> list[tuple[str, str]]:
    rows = []
    for key, value in figures.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            rows += _flat(value, f"{name}: ")
        elif isinstance(value, float):
            rows.append((name, f"{value:.4g}"))
        else:
            rows.append((name, str(value)))
    return rows


def _table(rows, widths) -> nodes.table:
    """A two-column table of ``rows``, each cell a string or a node."""
    table = nodes.table()
    group = nodes.tgroup(cols=2)
    table += group
    for width in widths:
        group += nodes.colspec(colwidth=width)
    body = nodes.tbody()
    group += body
    for cells in rows:
        row = nodes.row()
        for cell in cells:
            entry = nodes.entry()
            entry += nodes.paragraph("", "", nodes.Text(cell)
                                     if isinstance(cell, str) else cell)
            row += entry
        body += row
    return table


class BenchmarkResults(SphinxDirective):
    def run(self):
        out = []
        for path in sorted((BENCHMARKS / "results").glob("*.json")):
            self.env.note_dependency(str(path))
            data = json.loads(path.read_text())
            stamp = data["stamp"]
            section = nodes.section(ids=[f"results-{path.stem}"])
            section += nodes.title("", data["benchmark"])
            section += nodes.paragraph(
                "", f"Commit {stamp['commit']}, {stamp['date']}, "
                    f"{stamp['machine']}: ")
            section += nodes.literal_block(data["command"], data["command"])
            section += _table(_flat(data["figures"]), (70, 30))
            out.append(section)
        if not out:
            out.append(nodes.paragraph("", "No recorded results yet: run a "
                                           "benchmark with --record."))
        return out


def setup(app):
    app.add_directive("benchmark-list", BenchmarkList)
    app.add_directive("benchmark-results", BenchmarkResults)
    return {"parallel_read_safe": True}
