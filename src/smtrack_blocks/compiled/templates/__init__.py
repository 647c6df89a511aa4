"""numba source the generated kernel modules include, as real files (read
as text, never imported by the package).

A template is a module that stands alone for readers and linters: its
imports, and placeholders for the names the generated module defines,
come first; the line ``CUT`` follows, and what is below it is the text
the generated modules get.  A template of a method's step loop
(:func:`method_text`) also keeps each method's stages above the cut, as
functions whose bodies are pasted into the loop.
"""

import ast
import re
import textwrap
from pathlib import Path

__all__ = ["CUT", "text", "body", "method_text"]

# the line after which a template's text starts
CUT = "# ---- templates.text(): the generated module's text from here on ----"


def _source(name: str) -> str:
    return (Path(__file__).parent / f"{name}.py").read_text()


def text(name: str) -> str:
    """The code of template ``name``: what follows its line ``CUT``."""
    _, cut, tail = _source(name).partition(f"\n{CUT}\n")
    if not cut:
        raise ValueError(f"template {name!r} has no line {CUT!r}")
    return tail


def body(name: str, function: str) -> str:
    """The body of ``function``, a function of template ``name`` above its
    cut, dedented (without its docstring; with the comments above its first
    statement)."""
    source = _source(name)
    node = next((n for n in ast.parse(source).body
                 if isinstance(n, ast.FunctionDef) and n.name == function),
                None)
    if node is None:
        raise ValueError(f"template {name!r} defines no {function}")
    lines = source.splitlines(keepends=True)
    if f"{CUT}\n" in lines[:node.lineno]:
        raise ValueError(f"{function} of template {name!r} is below its cut "
                         f"(the generated module would define it too)")
    statements = node.body
    docstring = (isinstance(statements[0], ast.Expr)
                 and isinstance(statements[0].value, ast.Constant)
                 and isinstance(statements[0].value.value, str))
    if docstring:
        start = statements[0].end_lineno       # the line after it
    else:
        start = statements[0].lineno - 1
        while lines[start - 1].lstrip().startswith("#"):
            start -= 1
    return textwrap.dedent("".join(lines[start:node.end_lineno]))


def method_text(name: str, method: str, stages: str | None = None) -> str:
    """The text of template ``name`` for ``method``: its line calling
    ``_stage_NAME`` replaced by the body of the function
    ``_stage_<method>`` of template ``stages`` (default: ``name``),
    indented as that line, then every ``NAME`` (its functions' names end
    in it) by ``method``."""
    code = text(name)
    calls = re.findall(r"^( *)_stage_NAME\(.*\)\n", code, flags=re.M)
    if len(calls) != 1:
        raise ValueError(f"template {name!r} calls _stage_NAME "
                         f"{len(calls)} times, not once")
    stages = textwrap.indent(body(stages or name, f"_stage_{method}"),
                             calls[0])
    code = re.sub(r"^ *_stage_NAME\(.*\)\n", lambda _: stages, code,
                  flags=re.M)
    return code.replace("NAME", method)
