"""The fmu CLI commands and the packaging of the C sources."""

import argparse
import re
import tomllib
from pathlib import Path

from fmpy.validation import validate_fmu

from smtrack_blocks.cli.fmu_commands import add_fmu_commands

ROOT = Path(__file__).resolve().parents[2]


def _parse(argv):
    parser = argparse.ArgumentParser(prog="smtrack")
    add_fmu_commands(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_cli_export(tmp_path, capsys):
    out = tmp_path / "plant.fmu"
    args = _parse(["fmu", "export", "--fmi", "3", "--out", str(out), "--n", "3"])
    assert args.func(args) == 0
    assert validate_fmu(str(out)) == []
    assert "FMI 3.0" in capsys.readouterr().out


def test_cli_export_error_exit_code(tmp_path, capsys):
    args = _parse(["fmu", "export", "--out", str(tmp_path / "no" / "p.fmu")])
    assert args.func(args) == 2
    assert "does not exist" in capsys.readouterr().err


def test_cli_crosscheck_short(fmus, capsys):
    args = _parse(["fmu", "crosscheck", "--fmu", str(fmus[2]), "--setups",
                   "fig3", "--interfaces", "ME", "--horizon", "0.2",
                   "--window", "0.1"])
    assert args.func(args) == 0
    out = capsys.readouterr().out
    assert "max_position_deviation" in out and "fig3" in out


def test_every_subpackage_is_listed_for_setuptools():
    """pyproject lists packages explicitly (fmu/ is mapped in): keep it whole."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"][
        "setuptools"]
    listed = set(config["packages"])
    found = {".".join(p.parent.relative_to(ROOT / "src").parts)
             for p in (ROOT / "src" / "smtrack_blocks").rglob("*.py")
             if "__pycache__" not in p.parts}
    assert found <= listed, f"add to pyproject packages: {found - listed}"
    assert config["package-dir"]["smtrack_blocks.fmu_sources"] == "fmu"
    shipped = config["package-data"]["smtrack_blocks.fmu_sources"]
    for source in (ROOT / "fmu").iterdir():
        assert any(re.fullmatch(g.replace(".", r"\.").replace("*", ".*"),
                                source.name) for g in shipped), source
