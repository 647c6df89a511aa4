"""``{benchmark-list}``: a table of the scripts in ``benchmarks/``, each with
the first line of its docstring and how to run it, read when the docs are
built (so the page follows the scripts)."""

from __future__ import annotations

import ast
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


def setup(app):
    app.add_directive("benchmark-list", BenchmarkList)
    return {"parallel_read_safe": True}
