"""What a result records about its machine, and what a rerun says when this machine differs."""
import json
import os
import platform
import subprocess
import sys

import numpy as np
import pytest
from numpy.lib.introspect import opt_func_info

from dgcrl_ref.provenance import blas, differing_machine, machine_info, numpy_simd
from dgcrl_ref.rerun import machine_note

AVX512_TARGETS = "X86_V4 AVX512_ICL AVX512_SPR"
"""NumPy 2.4's AVX-512 dispatch targets; NPY_DISABLE_CPU_FEATURES may name them on any x86-64
CPU (on one without them they are off already)."""


x86_64 = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                            reason="NumPy refuses to disable x86 targets it does not dispatch to")


def python_output(code: str, disabled: str | None) -> str:
    """stdout of ``code`` in a fresh interpreter with NPY_DISABLE_CPU_FEATURES set to
    ``disabled`` (None: unset), the only way to choose NumPy's targets (read at import)."""
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    if disabled:
        env["NPY_DISABLE_CPU_FEATURES"] = disabled
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True).stdout


def simd_in_subprocess(disabled: str | None) -> dict:
    code = ("import json; from numpy.lib.introspect import opt_func_info; "
            "from dgcrl_ref.provenance import numpy_simd; "
            "exp = opt_func_info(func_name='^exp$', signature='float64')['exp']['dd']['current']; "
            "print(json.dumps({'simd': numpy_simd(), 'exp': exp}))")
    return json.loads(python_output(code, disabled))


def test_the_recorded_targets_include_the_one_float64_exp_runs():
    """The targets are the ones NumPy's loops use: exp's current loop is one of them (or the
    baseline, which is never listed)."""
    current = opt_func_info(func_name="^exp$", signature="float64")["exp"]["dd"]["current"]
    assert current in numpy_simd() or current.startswith("baseline")
    assert machine_info()["numpy_simd"] == numpy_simd()


@x86_64
def test_npy_disable_cpu_features_turns_the_recorded_targets_off():
    plain, disabled = simd_in_subprocess(None), simd_in_subprocess(AVX512_TARGETS)
    assert not set(AVX512_TARGETS.split()) & set(disabled["simd"])
    assert set(disabled["simd"]) <= set(plain["simd"])
    assert disabled["exp"] in disabled["simd"] or disabled["exp"].startswith("baseline")


def test_the_machine_here_differs_in_nothing_from_itself():
    assert differing_machine(machine_info()) == []


def test_another_kernel_or_other_targets_are_named_both_ways():
    here = machine_info()
    other = {**here, "blas": {**here["blas"], "kernel": "Prescott"}, "numpy_simd": ["X86_V3", "NEW"]}
    kernel_line, simd_line = differing_machine(other)
    assert kernel_line == f"OpenBLAS kernel Prescott (recorded) vs {blas()['kernel']} (here)"
    assert simd_line.startswith("NumPy SIMD targets X86_V3 NEW (recorded) vs ")
    assert differing_machine({"blas": here["blas"]}) == [
        f"NumPy SIMD targets not recorded; here {' '.join(numpy_simd()) or 'none'}"]


def test_a_rerun_notes_a_differing_machine_and_is_silent_otherwise(tmp_path):
    assert machine_note(tmp_path) is None  # no summary.json: an unfinished run
    (tmp_path / "summary.json").write_text(json.dumps({"machine": machine_info()}))
    assert machine_note(tmp_path) is None
    other = {**machine_info(), "numpy_simd": ["X86_V3"] if "X86_V4" in numpy_simd() else ["X86_V4"]}
    (tmp_path / "summary.json").write_text(json.dumps({"machine": other}))
    note = machine_note(tmp_path)
    assert note.startswith("note: NumPy SIMD targets ") and "NPY_DISABLE_CPU_FEATURES" in note


@x86_64
def test_the_avx512_loops_are_why_it_matters():
    """float64 exp under the targets this machine runs against the same with AVX-512 off: equal
    where the CPU lacks AVX-512, different bits where it has it (measured with NumPy 2.4.6)."""
    x = np.linspace(-30, 30, 100_001)
    code = ("import numpy as np, sys; "
            "sys.stdout.write(np.exp(np.linspace(-30, 30, 100_001)).tobytes().hex())")
    without = np.frombuffer(bytes.fromhex(python_output(code, AVX512_TARGETS)), dtype=np.float64)
    current = opt_func_info(func_name="^exp$", signature="float64")["exp"]["dd"]["current"]
    if current == "X86_V4":
        assert not np.array_equal(np.exp(x), without)
        np.testing.assert_allclose(np.exp(x), without, rtol=1e-15, atol=0)
    else:
        assert np.array_equal(np.exp(x), without)
