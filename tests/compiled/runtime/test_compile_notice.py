"""The compile notice says what happens (compiling or loading), once the
work has taken DELAY, in whole lines: to logging when it is configured,
else to standard output."""

import logging
import time

import pytest

from smtrack_blocks.compiled.runtime import compile_notice as notice


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(notice, "DELAY", 0.01)
    monkeypatch.setattr(notice, "_ENABLED", True)


def test_a_load_says_loading_and_a_compile_compiling(quick, caplog):
    caplog.set_level(logging.INFO, logger="smtrack_blocks")
    with notice.compile_notice("the kernel of 'loop'", cached=True):
        time.sleep(0.1)
    with notice.compile_notice("the kernel of 'other'", cached=False):
        time.sleep(0.1)
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == "loading the kernel of 'loop' from the kernel cache ..."
    assert lines[1].startswith("loaded the kernel of 'loop' in ")
    assert lines[2] == "compiling the kernel of 'other' with numba ..."
    assert lines[3].startswith("compiled the kernel of 'other' in ")
    assert all(r.levelno == logging.INFO for r in caplog.records)


def test_without_logging_the_lines_go_to_standard_output(quick, capsys,
                                                         monkeypatch):
    alone = logging.getLogger("smtrack_blocks_unconfigured_test")
    alone.propagate = False
    monkeypatch.setattr(notice, "_LOG", alone)
    with notice.compile_notice("the kernel of 'loop'"):
        time.sleep(0.1)
    out, err = capsys.readouterr()
    assert err == ""
    lines = out.splitlines()
    assert lines[0] == ("smtrack_blocks: compiling the kernel of 'loop' with "
                        "numba ...")
    assert lines[1].startswith("smtrack_blocks: compiled the kernel of "
                               "'loop' in ") and lines[1].endswith(" s")


def test_quick_work_says_nothing_and_counts(quick, capsys, monkeypatch):
    monkeypatch.setattr(notice, "DELAY", 5.0)
    before = notice.totals()
    with notice.compile_notice("x", cached=True):
        pass
    assert capsys.readouterr() == ("", "")
    after = notice.totals()
    assert after["loaded"] == before["loaded"] + 1
    assert after["compiled"] == before["compiled"]
