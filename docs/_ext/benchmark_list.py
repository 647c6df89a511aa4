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
        table = nodes.table()
        group = nodes.tgroup(cols=2)
        table += group
        for width in (30, 70):
            group += nodes.colspec(colwidth=width)
        body = nodes.tbody()
        group += body
        for path in sorted(BENCHMARKS.glob("*.py")):
            if path.name.startswith("_"):
                continue
            row = nodes.row()
            for text, literal in ((f"python benchmarks/{path.name}", True),
                                  (_summary(path), False)):
                entry = nodes.entry()
                entry += nodes.paragraph(
                    "", "", nodes.literal(text, text) if literal
                    else nodes.Text(text))
                row += entry
            body += row
        return [table]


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


def _table(rows) -> nodes.table:
    table = nodes.table()
    group = nodes.tgroup(cols=2)
    table += group
    for width in (70, 30):
        group += nodes.colspec(colwidth=width)
    body = nodes.tbody()
    group += body
    for name, value in rows:
        row = nodes.row()
        for text in (name, value):
            entry = nodes.entry()
            entry += nodes.paragraph("", text)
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
            section += _table(_flat(data["figures"]))
            out.append(section)
        if not out:
            out.append(nodes.paragraph("", "No recorded results yet: run a "
                                           "benchmark with --record."))
        return out


def setup(app):
    app.add_directive("benchmark-list", BenchmarkList)
    app.add_directive("benchmark-results", BenchmarkResults)
    return {"parallel_read_safe": True}
