"""The paper's "Adaptive" baseline (LLIRL ``baselines.py``:147-178): Robust Policy with an LSTM policy.

Exactly the procedure of :mod:`dgcrl_ref.pg.robust` (domain-randomised pre-training for
``num_iter`` iterations, then per task reload the pre-trained weights and fine-tune ``num_iter``
iterations with a learner made once), with the policy :class:`~dgcrl_ref.pg.lstm.LSTMPolicy`:
Linear(state, 200) + ReLU, LSTM(200), ReLU, Linear mean, state-independent std, reading the last
5 observations of its episode with its state zeroed on every call (``baselines.py``:149, :163
``NormalLSTMPolicy``; sampled and trained with ``recurrent=True``, :157, :159, :173, :175). The
learner is the domain's (REINFORCE on navigation, PPO on MuJoCo), as for every other method.

Metrics (:mod:`dgcrl_ref.pg.protocol`): as Robust's, p_i(T) with the policy fine-tuned on the last task.

Arithmetic: float32 by default (:data:`DTYPE`), the other four methods float64.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg.lstm import EMBED_SIZE, HIDDEN_SIZE, LSTMPolicy
from dgcrl_ref.pg.protocol import OnIteration, PGResult, Policy, dims
from dgcrl_ref.pg.robust import DomainRandomised
from dgcrl_ref.pg.sampler import BATCH_SIZE

METHOD = "adaptive"
DTYPE = "float32"
"""The LSTM policy's arithmetic, and so its learner's: torch's default float32, in which the LLIRL
code runs every policy (its sampler casts each observation window with ``.float()``,
``sampler.py``:39). Here it runs more than twice as fast as float64 (measured on a 2-vCPU AMD
EPYC, AVX2, one thread, beside two other jobs, 2026-12-21: a 1600-window update 1.30 s against
3.05 s, 100 sampling steps of 16 windows 0.98 s against 2.60 s). float64 stays available
(``dtype=``) for gradient checks and parity tests."""


class Adaptive(DomainRandomised):
    """:class:`~dgcrl_ref.pg.robust.DomainRandomised` with the LSTM policy (embedding and LSTM
    widths 200 by default, LLIRL ``normal_mlp.py``:54-55)."""

    method = METHOD

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 embed_size: int = EMBED_SIZE, hidden_size: int = HIDDEN_SIZE, dtype: str = DTYPE,
                 **settings):
        self.embed_size, self.hidden_size, self.dtype = embed_size, hidden_size, np.dtype(dtype)
        super().__init__(env_name, tasks, iterations, rng, **settings)

    def make_policy(self, rng: np.random.Generator) -> Policy:
        return LSTMPolicy(*dims(self.env), rng, embed_size=self.embed_size, hidden_size=self.hidden_size,
                          dtype=self.dtype)


def run(env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
        embed_size: int = EMBED_SIZE, hidden_size: int = HIDDEN_SIZE, dtype: str = DTYPE,
        pretrain_iterations: int | None = None, batch_size: int = BATCH_SIZE,
        env_kwargs: dict | None = None, legal_only: bool = False, evaluate: bool = True,
        on_iteration: OnIteration | None = None) -> PGResult:
    """Adaptive, uninterrupted (:class:`Adaptive`)."""
    return Adaptive(env_name, tasks, iterations, rng, embed_size=embed_size, hidden_size=hidden_size,
                    dtype=dtype,
                    pretrain_iterations=pretrain_iterations, batch_size=batch_size,
                    env_kwargs=env_kwargs, legal_only=legal_only, evaluate=evaluate,
                    on_iteration=on_iteration).run()
