"""The TD3 benchmark: its matmul reference is exactly the update's products, and it runs."""
from collections import Counter

import numpy as np
import pytest

import dgcrl_ref.layers as layers
from dgcrl_ref import bench
from dgcrl_ref.learner import Batch, TD3Config


def recorded_products(monkeypatch, obs, act, hidden, B, updates):
    """(rows, cols, inner) of every matrix product the MLP computes in ``updates`` TD3 updates,
    a stack of k products counted k times."""
    from dgcrl_ref.td3 import NumpyTD3

    products = Counter()
    real = layers.matmul_into

    def recording(a, b, out):
        stack = out.shape[0] if out.ndim == 3 else 1
        products[(out.shape[-2], out.shape[-1], a.shape[-1])] += stack
        return real(a, b, out)

    rng = np.random.default_rng(0)
    learner = NumpyTD3(obs, act, 1.0, TD3Config(hidden=hidden), rng)
    batch = Batch(
        obs=rng.standard_normal((B, obs)),
        action=rng.uniform(-1, 1, (B, act)),
        reward=rng.standard_normal(B),
        next_obs=rng.standard_normal((B, obs)),
        terminated=np.zeros(B),
    )
    monkeypatch.setattr(layers, "matmul_into", recording)
    for _ in range(updates):
        learner.update(batch)
    return products


@pytest.mark.parametrize("obs,act,hidden,B", [(2, 2, (40, 30), 16), (11, 3, (24, 24, 8), 5)])
def test_matmul_reference_is_the_updates_products(monkeypatch, obs, act, hidden, B):
    delay = TD3Config().policy_delay
    expected = Counter((rows, cols, inner) for _, rows, cols, inner in bench.td3_gemms(obs, act, hidden, B, delay))
    assert recorded_products(monkeypatch, obs, act, hidden, B, delay) == expected


def test_bench_prints_both_tables_and_warns_that_a_busy_machine_spoils_them(capsys, monkeypatch):
    monkeypatch.setattr(bench.os, "getloadavg", lambda: (64.0, 1.0, 1.0))
    bench.main(["td3", "--threads", "1", "--seconds", "0.4", "--repeats", "1", "--hidden", "16", "16"])
    printed = capsys.readouterr()
    assert printed.err.count("\n") == 1 and "the 1-minute load is 64.00" in printed.err
    assert "the timings are suspect" in printed.err
    lines = printed.out.splitlines()
    assert lines[-1].startswith("load before measuring: 64.00 (1-minute average)")
    rate_row = lines[2].split()
    split_header, split_row = lines[3].split(), lines[4].split()
    assert rate_row[0] == "1" and float(rate_row[1]) > 0
    fraction = float(rate_row[-1])
    assert 0 < fraction < 1.5
    assert split_header[:5] == ["threads", "ms/update", "matmul", "optimizer", "rest"]
    total, matmul, optimizer, rest = map(float, split_row[1:5])
    assert total == pytest.approx(1e3 / float(rate_row[1]), rel=1e-2)
    assert matmul > 0 and optimizer > 0
    assert matmul + optimizer + rest == pytest.approx(total, abs=2e-3)


@pytest.mark.parametrize("load,cores,threads,warns", [
    (0.9, 2, 1, False), (1.1, 2, 1, True), (0.1, 2, 2, True), (3.9, 8, 4, False), (None, 2, 2, False),
])
def test_a_warning_when_the_load_exceeds_the_cores_left_free(load, cores, threads, warns):
    warning = bench.load_warning(load, cores, threads)
    assert (warning is not None) == warns
    if warns:
        assert f"{load:.2f} on {cores} cores" in warning and "\n" not in warning


def test_the_worker_estimate_covers_the_networks_and_the_matmul_operands():
    args = bench._parser().parse_args(["td3", "--hidden", "1000", "1000", "--batch", "4", "--obs", "2",
                                        "--act", "2", "--dtype", "float64"])
    # the 1000 x 1000 layers of the actor and both critics, five copies each (parameters,
    # gradients, two Adam moments, targets), in float64
    assert bench.worker_memory(args) >= 3 * 5 * 1000 * 1000 * 8
