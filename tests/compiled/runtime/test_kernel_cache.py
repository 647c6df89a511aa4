"""A second Python process loads the kernel from the disk cache."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

SCRIPT = textwrap.dedent("""
    import json
    import control as ct
    import smtrack_blocks as sb
    from smtrack_blocks.compiled import compile
    lag = ct.tf([1.0], [0.2, 1.0], inputs="e", outputs="y", name="lag")
    sw = sb.switching_block(1, "sign", input="v", output="w", name="sw")
    sys = ct.interconnect([lag, sw], connections=[["lag.e", "sw.w[0]"],
                                                  ["sw.v[0]", "-lag.y"]],
                          inplist=[], outlist=["lag.y"], name="relay")
    c = compile(sys)
    r = c.run(0.05, [1.0], method="rk4", dt=1e-3)
    print(json.dumps({"log": c.compile_log, "hit": c.cache_hit,
                      "path": str(c.source_path), "y": float(r.outputs.reshape(-1)[-1])}))
""")


def _run(env):
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_second_process_loads_from_cache(tmp_path):
    env = {**os.environ, "SMTRACK_CACHE_DIR": str(tmp_path)}
    env.pop("NUMBA_CACHE_DIR", None)
    first = _run(env)
    assert first["log"]["_fixed_rk4"]["cache_misses"] == 1
    assert not first["hit"]
    assert first["path"].startswith(str(tmp_path))
    second = _run(env)
    assert second["hit"], second["log"]
    assert second["log"]["_fixed_rk4"]["cache_hits"] == 1
    assert second["log"]["_fixed_rk4"]["cache_misses"] == 0
    assert second["y"] == first["y"]
    assert second["path"] == first["path"]


def test_simulate_reuses_compiled_systems_and_releases_old_ones():
    import gc
    import weakref

    import control as ct

    from smtrack_blocks.compiled import engine

    def lag():
        # Same structure and name each time: one kernel, loaded once.
        return ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], name="lag")

    first = lag()
    compiled = engine.compiled_for(first)
    assert engine.compiled_for(first) is compiled
    alive = weakref.ref(first)
    del first, compiled
    for _ in range(engine._COMPILED_MAX):
        engine.compiled_for(lag())
    gc.collect()
    assert alive() is None
    assert len(engine._COMPILED) == engine._COMPILED_MAX


# -- who may write the cache: its code runs in this process --------------------
def _private_cache(tmp_path, monkeypatch, name="cache"):
    folder = tmp_path / name
    folder.mkdir(mode=0o700)
    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(folder))
    return folder


@pytest.mark.parametrize("where", [".", "__pycache__"])
def test_a_cache_others_can_write_is_refused(tmp_path, monkeypatch, where):
    from smtrack_blocks.compiled.runtime.kernel_cache import UnsafeCacheError, cache_dir

    folder = _private_cache(tmp_path, monkeypatch)
    target = folder / where
    target.mkdir(exist_ok=True)
    assert cache_dir() == folder                 # private: accepted
    target.chmod(0o777)
    with pytest.raises(UnsafeCacheError) as err:
        cache_dir()
    message = str(err.value)
    assert f"kernel cache '{target}' is writable" in message  # "." drops
    assert "is writable by other users (mode 0o777)" in message
    assert "chmod go-w" in message and "SMTRACK_CACHE_DIR" in message


@pytest.mark.skipif(os.name != "posix" or os.geteuid() != 0,
                    reason="giving a folder to another user needs root")
def test_a_cache_of_another_user_is_refused(tmp_path, monkeypatch):
    from smtrack_blocks.compiled.runtime.kernel_cache import UnsafeCacheError, cache_dir

    folder = _private_cache(tmp_path, monkeypatch)
    os.chown(folder, 65534, 65534)               # nobody
    with pytest.raises(UnsafeCacheError, match=r"belongs to user id 65534, "
                       r"not to this user \(0\)"):
        cache_dir()


def test_a_new_cache_is_created_private(tmp_path, monkeypatch):
    from smtrack_blocks.compiled.runtime.kernel_cache import cache_dir

    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(tmp_path / "a" / "new"))
    assert cache_dir().stat().st_mode & 0o077 == 0


def test_the_kernel_run_is_the_source_in_memory_not_the_file(tmp_path,
                                                             monkeypatch):
    from smtrack_blocks.compiled.runtime import kernel_cache as cache

    folder = _private_cache(tmp_path, monkeypatch)
    source = f"VALUE = 1  # {tmp_path}\n"
    path = folder / f"k_{cache.kernel_key(source, {})}.py"
    # a file swapped after the cache wrote it
    monkeypatch.setattr(cache, "_write_once", lambda path, text: None)
    path.write_text("raise SystemExit('planted code ran')\n")
    path.chmod(0o600)
    module, where = cache.load_kernel(source, {})
    assert module.VALUE == 1 and where == path


def test_a_kernel_file_others_can_write_is_refused(tmp_path, monkeypatch):
    from smtrack_blocks.compiled.runtime import kernel_cache as cache

    folder = _private_cache(tmp_path, monkeypatch)
    source = f"VALUE = 2  # {tmp_path}\n"
    path = folder / f"k_{cache.kernel_key(source, {})}.py"
    path.write_text(source)
    path.chmod(0o666)
    with pytest.raises(cache.UnsafeCacheError, match=f"kernel cache "
                       f"'{path}' is writable by other users"):
        cache.load_kernel(source, {})


def _closing_over(values):
    gains = np.array(values)

    def output(t, x, u, p, y):
        y[0] = gains[0] * u[0]
    return output


def test_the_cache_key_sees_every_digit_of_an_array_a_kernel_closes_over():
    # numba freezes a closure's array into the code; numpy's repr rounds
    # it to 8 digits, so the key must hash its bytes (a stale kernel with
    # the old gain was loaded from the disk cache before)
    from smtrack_blocks.compiled.runtime.jitting import function_fingerprint

    same = function_fingerprint(_closing_over([2.0, 0.0]))
    assert function_fingerprint(_closing_over([2.0, 0.0])) == same
    assert function_fingerprint(_closing_over([2.000000001, 0.0])) != same
    assert function_fingerprint(_closing_over([2.0] * 2000)) != \
        function_fingerprint(_closing_over([2.0] * 1999 + [3.0]))
