"""The LSTM policy of the "Adaptive" baseline (LLIRL ``normal_mlp.py``:46-87, ``NormalLSTMPolicy``).

The network, on a window of the last k <= 5 observations s_{t-k+1}, ..., s_t (time-major, the
current observation last), with the LSTM's state set to zeros at every call (``normal_mlp.py``:75,
``init_hidden``)::

    e_j   = ReLU(W_e s_j + b_e)                          embedding, 200 wide
    h_j   = LSTM(e_j, h_{j-1}, c_{j-1}),  h = c = 0 before the window's first step
    mu    = W_mu ReLU(h_t) + b_mu                        the output at the window's LAST step
    sigma = exp(clamp(log_std, log 1e-6, log 1e6))       one vector, state-independent
    pi(a | window) = prod_j N(a_j; mu_j, sigma_j^2)

The LSTM cell, gates in torch's order i, f, g, o (``torch.nn.LSTM``)::

    z_j = W_ih x_j + b_ih + W_hh h_{j-1} + b_hh          (4H,) = [z_i; z_f; z_g; z_o]
    i = sigma(z_i),  f = sigma(z_f),  g = tanh(z_g),  o = sigma(z_o)
    c_j = f * c_{j-1} + i * g
    h_j = o * tanh(c_j)

W_ih (4H, D), W_hh (4H, H), b_ih, b_hh (4H,) are torch's ``weight_ih_l0``, ``weight_hh_l0``,
``bias_ih_l0``, ``bias_hh_l0`` in the same row-block layout [i; f; g; o]. The two bias vectors are
kept apart, as torch trains them: each gets the same gradient, so an SGD step moves their sum
by twice what one bias would, and both count in the gradient-norm clip.

Windows of different lengths in one array (:func:`batch_windows`): every window is stored in
S = 5 slots, right-aligned, with a validity flag v_j per slot; slots before the episode's start are
invalid (v = 0). The cell runs over all S slots and its state is multiplied by v after each::

    c_j = v_j (f * c_{j-1} + i * g),   h_j = v_j o * tanh(f * c_{j-1} + i * g)

so the state is exactly zero when the first valid slot is reached, and the output at the last
slot is that of a fresh LSTM run on the valid slots only (what the LLIRL code computes with a
shorter sequence, ``reinforce.py``:53). Invalid slots give no gradient to anything.

Backward (BPTT), with dy_j = dL/dh_j from the output at slot j, and dh, dc the gradients arriving
from slot j+1 (zero after the last slot)::

    dh_j  = dy_j + dh,   dh~ = v_j dh_j,   dc~ = v_j dc + dh~ * o * (1 - tanh^2 c~_j)
    do = dh~ * tanh c~_j,   di = dc~ * g,   dg = dc~ * i,   df = dc~ * c_{j-1}
    dz_j = [di i(1-i); df f(1-f); dg (1-g^2); do o(1-o)]
    dc <- dc~ * f,   dh <- dz_j W_hh          (to slot j-1)
    dW_ih = sum_j dz_j^T x_j,  dW_hh = sum_j dz_j^T h_{j-1},  db_ih = db_hh = sum_j dz_j,
    dx_j = dz_j W_ih

The window, as the LLIRL code forms it (the same at sampling and at training time):

- sampling (``sampler.py``:33, :38, :63): the last 5 rows of the history of the B observations,
  ``np.stack(obs_hist)[-5:]``, so at step t the window is s_{max(0, t-4)}, ..., s_t: fewer than 5
  observations (not zero padding) for t < 4; every episode of the batch starts at t = 0 (one
  episode per worker: ``baselines.py``:151 ``num_workers=args.batch_size``).
- training (``reinforce.py``:52-57, ``ppo.py``:39-43 and :57-61): for each step t of the
  zero-padded (H, B) batch, ``obs[:t+1]`` for t < 5, ``obs[t-4:t+1]`` after, one policy call on
  the (k, B, obs_dim) window, the log-prob of the action of step t. Steps after an episode's end
  (mask 0) see the batch's zero padding as observations; their weight in the loss is zero.

This module does the training-time loop over t for all (t, b) at once: :func:`batch_windows`
builds an (H, B, S, .) array and its (H, B, S) validity, and one forward runs the H * B
windows. What acts on one slot alone (the embedding and the LSTM's input projection W_ih e_j)
runs once per observation, before the windows are cut: an observation sits in up to S windows,
and projecting it once is S times cheaper than projecting every slot (backward, each
observation's gradient is the sum over its windows, :func:`window_sums`). Only the recurrence
runs per window.

Parameters, one flat vector :attr:`LSTMPolicy.params` in :func:`param_layout` order
(``embed.weight, embed.bias, lstm.weight_ih_l0, lstm.weight_hh_l0, lstm.bias_ih_l0,
lstm.bias_hh_l0, mu.weight, mu.bias, log_std``; the LLIRL names are the same, with ``sigma`` for
``log_std``, which torch lists first). Initialisation (``normal_mlp.py``:63 ``self.apply(weight_init)``,
``policy.py``:6-9): the two Linear layers Xavier-uniform with zero biases; ``weight_init`` touches
only ``nn.Linear`` modules, so the LSTM keeps torch's default, every weight and bias
U(-1/sqrt(H), 1/sqrt(H)); log_std = log(1.0) = 0.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from dgcrl_ref.layers import Linear, ReLU
from dgcrl_ref.pg.flat import FlatParameters
from dgcrl_ref.pg.gaussian import INIT_LOG_STD, LOG_SQRT_2PI, MAX_STD, MIN_STD, xavier_uniform

SEQ_LEN = 5
"""Observations per window (LLIRL ``sampler.py``:27 and ``reinforce.py``:39 ``seq_len=5``; ``ppo.py``:26)."""
EMBED_SIZE = 200
"""Width of the embedding Linear (LLIRL ``normal_mlp.py``:54, fixed, not ``--hidden_size``)."""
HIDDEN_SIZE = 200
"""Width of the LSTM's state (LLIRL ``normal_mlp.py``:55)."""


@functools.lru_cache(maxsize=None)
def _gate_scales(H: int, dtype: np.dtype) -> tuple[np.ndarray, np.ndarray]:
    """The per-block scale [1/2, 1/2, 1, 1/2] and shift [1/2, 1/2, 0, 1/2] of
    :func:`_gate_nonlinearities`, each block H wide (read-only: they are shared)."""
    half = np.full(4 * H, 0.5, dtype)
    half[2 * H:3 * H] = 1.0
    shift = np.full(4 * H, 0.5, dtype)
    shift[2 * H:3 * H] = 0.0
    half.flags.writeable = shift.flags.writeable = False
    return half, shift


def _gate_nonlinearities(z: np.ndarray, H: int, out: np.ndarray) -> np.ndarray:
    """[sigma(z_i); sigma(z_f); tanh(z_g); sigma(z_o)] of z (N, 4H), written into ``out``.

    sigma(z) = 1 / (1 + exp(-z)) is computed as tanh(z / 2) / 2 + 1/2: the same function, no
    overflow at any z, and so all four gates take one tanh pass over z scaled by
    [1/2, 1/2, 1, 1/2] per block, then one affine step (scale and shift 1/2 on the sigmoid
    blocks, 1 and 0 on g)."""
    half, shift = _gate_scales(H, z.dtype)
    np.multiply(z, half, out=out)
    np.tanh(out, out=out)
    out *= half
    out += shift
    return out


def _views(flat: np.ndarray, layout: list[tuple[str, tuple[int, ...]]]) -> dict[str, np.ndarray]:
    """name -> reshaped view of ``flat``, the entries laid out one after another in ``layout`` order."""
    views, offset = {}, 0
    for name, shape in layout:
        size = math.prod(shape)
        views[name] = flat[offset : offset + size].reshape(shape)
        offset += size
    if offset != flat.size:
        raise ValueError(f"flat buffer of {flat.size} entries for a layout of {offset}")
    return views


# --------------------------------------------------------------------------------------------
# The LSTM cell over a window
# --------------------------------------------------------------------------------------------
def lstm_layout(input_size: int, hidden_size: int) -> list[tuple[str, tuple[int, ...]]]:
    """torch.nn.LSTM's parameters (one layer, unidirectional), in its order."""
    H4 = 4 * hidden_size
    return [("weight_ih_l0", (H4, input_size)), ("weight_hh_l0", (H4, hidden_size)),
            ("bias_ih_l0", (H4,)), ("bias_hh_l0", (H4,))]


class LSTM:
    """One LSTM layer run over windows of S slots, forward and backward (BPTT) (module docstring).

    Args:
        input_size, hidden_size: D and H.
        params, grads: 1-D views of length ``4H (D + H + 2)`` to live in (a policy's flat buffer);
            zeros of their own when None.
        dtype: of the parameters and the arithmetic.

    :attr:`p` and :attr:`g` map torch's names (``weight_ih_l0`` ...) to views of
    :attr:`params` and :attr:`grads`.
    """

    def __init__(self, input_size: int, hidden_size: int, params: np.ndarray | None = None,
                 grads: np.ndarray | None = None, dtype=np.float64):
        self.input_size, self.hidden_size = int(input_size), int(hidden_size)
        self.dtype = np.dtype(dtype)
        self.layout = lstm_layout(self.input_size, self.hidden_size)
        n = sum(math.prod(shape) for _, shape in self.layout)
        self.params = np.zeros(n, self.dtype) if params is None else params
        self.grads = np.zeros(n, self.dtype) if grads is None else grads
        self.p, self.g = _views(self.params, self.layout), _views(self.grads, self.layout)

    def init(self, rng: np.random.Generator) -> None:
        """torch.nn.LSTM.reset_parameters: every weight and bias ~ U(-1/sqrt(H), 1/sqrt(H)),
        drawn from ``rng`` in :func:`lstm_layout` order (the LLIRL policy keeps this default)."""
        bound = 1.0 / math.sqrt(self.hidden_size)
        for name, shape in self.layout:
            self.p[name][...] = rng.uniform(-bound, bound, size=shape)

    def project(self, x: np.ndarray) -> np.ndarray:
        """The input side of every gate, x W_ih^T + b_ih + b_hh: x (..., D) -> (..., 4H).

        It depends on x alone, so an input shared by several windows is projected once
        (:meth:`LSTMPolicy._batch_means`)."""
        # One product over all rows (a stacked matmul would run one small product per window).
        zx = x.reshape(-1, self.input_size) @ self.p["weight_ih_l0"].T
        zx += self.p["bias_ih_l0"] + self.p["bias_hh_l0"]
        return zx.reshape(x.shape[:-1] + (4 * self.hidden_size,))

    def recur(self, zx: np.ndarray, valid: np.ndarray | None = None):
        """Outputs h_j of every slot from the projected inputs zx (N, S, 4H) (:meth:`project`),
        state zero before slot 0.

        ``valid`` (N, S), 1/True where the slot holds an input; a row's valid slots must be its
        last ones (right-aligned windows). None: all valid. Returns ``(h, saved)``, h of shape
        (N, S, H) (zero at invalid slots) and ``saved`` for :meth:`backward_recurrence`.
        """
        N, S, _ = zx.shape
        Hd = self.hidden_size
        v = np.ones((N, S), self.dtype) if valid is None else np.asarray(valid, self.dtype)
        gates = np.empty((N, S, 4 * Hd), self.dtype)  # i, f, g, o after their nonlinearities
        c_new = np.empty((N, S, Hd), self.dtype)  # c~_j, before the validity mask
        tanh_c = np.empty((N, S, Hd), self.dtype)
        h = np.empty((N, S, Hd), self.dtype)  # h_j = v_j o tanh(c~_j)
        c = np.empty((N, S, Hd), self.dtype)  # c_j = v_j c~_j
        c_prev = np.zeros((N, Hd), self.dtype)
        W_hhT = self.p["weight_hh_l0"].T
        for j in range(S):
            # h_{-1} = 0: slot 0 has no recurrent term, so no product is spent on it.
            z = zx[:, j] if j == 0 else zx[:, j] + h[:, j - 1] @ W_hhT
            a = gates[:, j]
            _gate_nonlinearities(z, Hd, out=a)
            i, f, g, o = a[:, :Hd], a[:, Hd:2 * Hd], a[:, 2 * Hd:3 * Hd], a[:, 3 * Hd:]
            c_new[:, j] = f * c_prev + i * g
            tanh_c[:, j] = np.tanh(c_new[:, j])
            vj = v[:, j, None]
            c[:, j] = vj * c_new[:, j]
            h[:, j] = vj * (o * tanh_c[:, j])
            c_prev = c[:, j]
        return h, (v, gates, tanh_c, h, c)

    def forward(self, x: np.ndarray, valid: np.ndarray | None = None):
        """Outputs h_j of every slot for inputs x (N, S, D): :meth:`recur` of :meth:`project`.
        Returns ``(h, saved)``, ``saved`` for :meth:`backward`."""
        h, saved = self.recur(self.project(x), valid)
        return h, (x, saved)

    def backward_recurrence(self, dh_out: np.ndarray, saved, param_grads: bool = True) -> np.ndarray:
        """BPTT (module docstring) from dL/dh_j (N, S, H) of every slot's output to dz_j (N, S, 4H),
        the gradient at the gates' inputs, ``saved`` from :meth:`recur`.

        With ``param_grads`` writes (not accumulates) dL/dW_hh; W_ih and the biases get theirs
        from :meth:`backward_projection` of dz.
        """
        v, gates, tanh_c, h, c = saved
        N, S, Hd = h.shape
        W_hh = self.p["weight_hh_l0"]
        dz = np.empty((N, S, 4 * Hd), self.dtype)
        dh, dc = np.zeros((N, Hd), self.dtype), np.zeros((N, Hd), self.dtype)
        for j in range(S - 1, -1, -1):
            a = gates[:, j]
            i, f, g, o = a[:, :Hd], a[:, Hd:2 * Hd], a[:, 2 * Hd:3 * Hd], a[:, 3 * Hd:]
            vj = v[:, j, None]
            dh_tilde = vj * (dh_out[:, j] + dh)
            dc_tilde = vj * dc + dh_tilde * o * (1.0 - tanh_c[:, j] ** 2)
            c_prev = c[:, j - 1] if j > 0 else np.zeros((N, Hd), self.dtype)
            d = dz[:, j]
            d[:, :Hd] = dc_tilde * g * i * (1.0 - i)  # through i = sigmoid(z_i)
            d[:, Hd:2 * Hd] = dc_tilde * c_prev * f * (1.0 - f)  # f
            d[:, 2 * Hd:3 * Hd] = dc_tilde * i * (1.0 - g * g)  # g = tanh(z_g)
            d[:, 3 * Hd:] = dh_tilde * tanh_c[:, j] * o * (1.0 - o)  # o
            dc = dc_tilde * f
            if j > 0:  # nothing reads h_{-1}
                dh = d @ W_hh
        if param_grads:
            # dW_hh = sum_j dz_j^T h_{j-1}; slot 0 reads h_{-1} = 0 and adds nothing.
            np.matmul(dz[:, 1:].reshape(-1, 4 * Hd).T, h[:, :-1].reshape(-1, Hd),
                      out=self.g["weight_hh_l0"])
        return dz

    def backward_projection(self, dz: np.ndarray, x: np.ndarray, param_grads: bool = True,
                            input_grad: bool = True) -> np.ndarray | None:
        """Back through :meth:`project`: dz (..., 4H) at the gates' inputs, x (..., D) the inputs
        it projected. With ``param_grads`` writes dL/dW_ih and dL/db_ih = dL/db_hh; returns
        dL/dx (..., D) when ``input_grad``."""
        dz_rows = dz.reshape(-1, 4 * self.hidden_size)
        if param_grads:
            np.matmul(dz_rows.T, x.reshape(-1, self.input_size), out=self.g["weight_ih_l0"])
            self.g["bias_ih_l0"][...] = dz_rows.sum(axis=0)
            self.g["bias_hh_l0"][...] = self.g["bias_ih_l0"]
        if not input_grad:
            return None
        return (dz_rows @ self.p["weight_ih_l0"]).reshape(x.shape)

    def backward(self, dh_out: np.ndarray, saved, param_grads: bool = True,
                 input_grad: bool = True) -> np.ndarray | None:
        """dL/dx (N, S, D) from dL/dh_j (N, S, H), ``saved`` from :meth:`forward`:
        :meth:`backward_recurrence`, then :meth:`backward_projection`.

        With ``param_grads`` writes (not accumulates) dL/dtheta into :attr:`grads`.
        """
        x, recur_saved = saved
        dz = self.backward_recurrence(dh_out, recur_saved, param_grads)
        return self.backward_projection(dz, x, param_grads, input_grad)


# --------------------------------------------------------------------------------------------
# Windows of past observations
# --------------------------------------------------------------------------------------------
def recent_window(obs: np.ndarray, t: int, seq_len: int = SEQ_LEN) -> np.ndarray:
    """The sampler's window at step t: ``obs[max(0, t - seq_len + 1) : t + 1]``, shape (k, ...),
    k = min(t + 1, seq_len), time-major, s_t last (LLIRL ``sampler.py``:38 ``np.stack(obs_hist)[-5:]``).

    ``obs`` is the episode batch's time-major history with row t already holding s_t.
    """
    return obs[max(0, t - seq_len + 1) : t + 1]


def batch_windows(obs: np.ndarray, mask: np.ndarray | None = None,
                  seq_len: int = SEQ_LEN) -> tuple[np.ndarray, np.ndarray]:
    """The window of every step of a time-major batch, for all steps at once.

    Args:
        obs: (H, ..., obs_dim), obs[t] = s_t of every episode; each episode starts at row 0
            (:class:`~dgcrl_ref.pg.sampler.Batch`).
        mask: optional (H, ...), 1 where step t belongs to the episode; observations where it is
            0 are set to zero (the LLIRL batch's padding, ``episode.py``:24-34), as they are in
            our Batch already. It does not change the windows' validity: a step after an
            episode's end sees the zeros, as in the LLIRL code (and has weight 0 in every loss).
        seq_len: S.

    Returns:
        windows (H, ..., S, obs_dim): ``windows[t, ..., k] = obs[t - S + 1 + k]`` where
        ``t - S + 1 + k >= 0``, else 0 (right-aligned: slot S-1 is s_t), and valid (H, ..., S),
        True on those slots: the LLIRL training windows ``obs[:t+1]`` (t < S) and
        ``obs[t-S+1:t+1]`` (``reinforce.py``:53-54) with the missing slots marked invalid.
    """
    obs = np.asarray(obs)
    if mask is not None:
        obs = obs * np.asarray(mask, obs.dtype)[..., None]
    H = obs.shape[0]
    windows = np.zeros(obs.shape[:-1] + (seq_len, obs.shape[-1]), obs.dtype)
    valid = np.zeros(obs.shape[:-1] + (seq_len,), bool)
    for k in range(seq_len):
        lag = seq_len - 1 - k  # slot k holds s_{t - lag}
        windows[lag:, ..., k, :] = obs[: max(H - lag, 0)]
        valid[lag:, ..., k] = True
    return windows, valid


def window_sums(d_windows: np.ndarray) -> np.ndarray:
    """The adjoint of :func:`batch_windows`: d_windows (H, ..., S, F) -> (H, ..., F), row t the
    sum of the slots that hold s_t (slot k of the window of step t + S - 1 - k). Backward through
    the windows, it gives each observation the gradient of every window it sits in."""
    S, H = d_windows.shape[-2], d_windows.shape[0]
    sums = np.zeros(d_windows.shape[:-2] + d_windows.shape[-1:], d_windows.dtype)
    for k in range(S):
        lag = S - 1 - k
        sums[: max(H - lag, 0)] += d_windows[lag:, ..., k, :]
    return sums


def _as_slots(window: np.ndarray, seq_len: int) -> tuple[np.ndarray, np.ndarray]:
    """A sampler window (k, ..., F), k <= seq_len, as right-aligned slots (..., seq_len, F) with
    their validity (the first seq_len - k slots invalid); F is obs_dim for observations, 4H for
    their projections (:meth:`LSTMPolicy.mean`)."""
    k = window.shape[0]
    if not 1 <= k <= seq_len:
        raise ValueError(f"a window of {k} observations; expected 1 to {seq_len}")
    slots = np.zeros(window.shape[1:-1] + (seq_len, window.shape[-1]), window.dtype)
    slots[..., seq_len - k :, :] = np.moveaxis(window, 0, -2)
    valid = np.zeros(window.shape[1:-1] + (seq_len,), bool)
    valid[..., seq_len - k :] = True
    return slots, valid


# --------------------------------------------------------------------------------------------
# The Adaptive policy
# --------------------------------------------------------------------------------------------
def param_layout(obs_dim: int, act_dim: int, embed_size: int = EMBED_SIZE,
                 hidden_size: int = HIDDEN_SIZE) -> list[tuple[str, tuple[int, ...]]]:
    """Names and shapes of :attr:`LSTMPolicy.params`, in flat order (the LLIRL ``state_dict``
    names, ``log_std`` for its ``sigma``, put last as in :class:`~dgcrl_ref.pg.gaussian.GaussianPolicy`)."""
    return ([("embed.weight", (embed_size, obs_dim)), ("embed.bias", (embed_size,))]
            + [(f"lstm.{name}", shape) for name, shape in lstm_layout(embed_size, hidden_size)]
            + [("mu.weight", (act_dim, hidden_size)), ("mu.bias", (act_dim,)), ("log_std", (act_dim,))])


class LSTMPolicy(FlatParameters):
    """pi(a | last <= 5 observations): the LLIRL Adaptive policy (module docstring).

    The interface of :class:`~dgcrl_ref.pg.gaussian.GaussianPolicy`, where the observation
    argument is a history:

    - :meth:`mean`, :meth:`act`, :meth:`sample` take the sampler's window (k, ..., obs_dim) of
      the last k <= :attr:`seq_len` observations, time-major, the current one last
      (:func:`recent_window`), and give one action per episode (..., act_dim);
    - :meth:`log_prob`, :meth:`grad_log_prob_weighted`, :meth:`step_means` take a whole
      time-major batch (H, ..., obs_dim) (``Batch.obs``; row 0 is every episode's first step)
      and give one value per step, each step's window formed by :func:`batch_windows`.

    Args:
        obs_dim, act_dim: sizes of s and a.
        rng: draws the initial weights: embed.weight, the LSTM's four tensors, mu.weight, in order.
        seq_len, embed_size, hidden_size: 5, 200, 200 (LLIRL).
        dtype: of every parameter and activation.
    """

    recurrent = True
    """The sampler passes a window of past observations (LLIRL's ``recurrent=True``,
    ``baselines.py``:157, :159)."""

    def __init__(self, obs_dim: int, act_dim: int, rng: np.random.Generator,
                 seq_len: int = SEQ_LEN, embed_size: int = EMBED_SIZE,
                 hidden_size: int = HIDDEN_SIZE, dtype=np.float64):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.seq_len, self.embed_size, self.hidden_size = int(seq_len), int(embed_size), int(hidden_size)
        self.dtype = np.dtype(dtype)
        self.layout = param_layout(self.obs_dim, self.act_dim, self.embed_size, self.hidden_size)
        n = sum(math.prod(shape) for _, shape in self.layout)
        self.params = np.zeros(n, self.dtype)
        """All parameters, flat, :func:`param_layout` order."""
        self.grads = np.zeros_like(self.params)
        """The latest :meth:`grad_log_prob_weighted`, same layout."""
        self.p, self.g = _views(self.params, self.layout), _views(self.grads, self.layout)
        self.log_std = self.p["log_std"]
        """View of the log-std vector (unclamped parameter)."""

        self.embed = Linear(0, self.obs_dim, self.embed_size)
        self.embed.bind({"weight": self.p["embed.weight"], "bias": self.p["embed.bias"]},
                        {"weight": self.g["embed.weight"], "bias": self.g["embed.bias"]},
                        self.dtype, False, True)
        self.embed_relu, self.head_relu = ReLU(), ReLU()
        for relu in (self.embed_relu, self.head_relu):
            relu.bind({}, {}, self.dtype, False, True)
        lstm_names = [f"lstm.{name}" for name, _ in lstm_layout(self.embed_size, self.hidden_size)]
        lo = self._offset(lstm_names[0])
        hi = self._offset(lstm_names[-1]) + self.p[lstm_names[-1]].size
        self.lstm = LSTM(self.embed_size, self.hidden_size, self.params[lo:hi], self.grads[lo:hi], self.dtype)
        self.mu = Linear(1, self.hidden_size, self.act_dim)
        self.mu.bind({"weight": self.p["mu.weight"], "bias": self.p["mu.bias"]},
                     {"weight": self.g["mu.weight"], "bias": self.g["mu.bias"]}, self.dtype, False, True)

        # Initialisation (normal_mlp.py:58-63, policy.py:6-9): Linear layers Xavier, zero bias;
        # the LSTM torch's default; log_std = log(init_std = 1.0) (normal_mlp.py:48, :62).
        self.p["embed.weight"][...] = xavier_uniform(rng, self.embed_size, self.obs_dim)
        self.lstm.init(rng)
        self.p["mu.weight"][...] = xavier_uniform(rng, self.act_dim, self.hidden_size)
        self.log_std[:] = INIT_LOG_STD
        self._saved = None

    def _offset(self, name: str) -> int:
        offset = 0
        for n, shape in self.layout:
            if n == name:
                return offset
            offset += math.prod(shape)
        raise KeyError(name)

    # -- parameters --------------------------------------------------------------------------
    def export(self) -> dict[str, np.ndarray]:
        """Named float64 copies of the parameters (:func:`param_layout` names)."""
        return {name: view.astype(np.float64) for name, view in self.p.items()}

    def load(self, named: dict[str, np.ndarray]) -> None:
        """Copy named arrays (the :meth:`export` names) into the flat buffer."""
        for name, view in self.p.items():
            value = np.asarray(named[name])
            if value.shape != view.shape:
                raise ValueError(f"{name}: expected shape {view.shape}, got {value.shape}")
            view[...] = value

    # -- the network -------------------------------------------------------------------------
    def _clamped_log_std(self) -> np.ndarray:
        return np.clip(self.log_std, math.log(MIN_STD), math.log(MAX_STD))

    @property
    def std(self) -> np.ndarray:
        """sigma = exp(clamp(log_std)), shape (act_dim,) (LLIRL ``normal_mlp.py``:85)."""
        return np.exp(self._clamped_log_std())

    def _projected(self, obs: np.ndarray):
        """The per-observation part of the network for obs (..., obs_dim): the embedding e =
        ReLU(W_e s + b_e) (``normal_mlp.py``:78) and the LSTM's input projection of e,
        (..., 4H); with what :meth:`_backward` needs."""
        obs = np.asarray(obs, self.dtype)
        z, x_saved = self.embed.forward(obs.reshape(-1, self.obs_dim), None)
        e, e_saved = self.embed_relu.forward(z, None)
        zx = self.lstm.project(e).reshape(obs.shape[:-1] + (self.feature_size,))
        return zx, (e, x_saved, e_saved)

    def _head(self, zx_slots: np.ndarray, valid: np.ndarray):
        """mu (N, act_dim) of N windows of projected inputs (N, S, 4H): the LSTM over the slots
        (:81) and the mean head on its last slot's output, ReLU(lstm_out[-1]) (:84)."""
        hs, lstm_saved = self.lstm.recur(zx_slots, valid)
        r, r_saved = self.head_relu.forward(hs[:, -1].copy(), None)
        mu, mu_saved = self.mu.forward(r, None)
        return mu, (lstm_saved, r_saved, mu_saved)

    def _batch_means(self, obs: np.ndarray) -> np.ndarray:
        """mu at every step of a time-major batch (H, ..., obs_dim), rows (H * M, act_dim); keeps
        what :meth:`_backward` needs.

        Every observation is embedded and projected once and the projections are cut into
        windows (:func:`batch_windows`); the per-slot arithmetic is that of the windows of
        observations, as the embedding and the projection act on each slot alone."""
        zx, projected_saved = self._projected(obs)
        zx_windows, valid = batch_windows(zx, seq_len=self.seq_len)
        mu, head_saved = self._head(zx_windows.reshape(-1, self.seq_len, self.feature_size),
                                    valid.reshape(-1, self.seq_len))
        self._saved = (zx_windows.shape, projected_saved, head_saved)
        return mu

    def _backward(self, dmu: np.ndarray) -> None:
        """Parameter gradients of the latest :meth:`_batch_means` from dL/dmu (H * M, act_dim),
        written into :attr:`grads` (log_std's entries are left to the caller): back through the
        head, the LSTM (BPTT), the windows (:func:`window_sums`, each observation's gradient
        summed over the windows that hold it), the projection and the embedding."""
        windows_shape, (e, x_saved, e_saved), (lstm_saved, r_saved, mu_saved) = self._saved
        N, S = dmu.shape[0], self.seq_len
        dr = self.mu.backward(dmu, mu_saved, None, True)
        dh_last = self.head_relu.backward(dr, r_saved, None, True)
        dhs = np.zeros((N, S, self.hidden_size), self.dtype)
        dhs[:, -1] = dh_last  # only the last slot's output reaches mu
        dz_windows = self.lstm.backward_recurrence(dhs, lstm_saved, param_grads=True)
        dz_obs = window_sums(dz_windows.reshape(windows_shape)).reshape(-1, self.feature_size)
        de = self.lstm.backward_projection(dz_obs, e, param_grads=True, input_grad=True)
        dz = self.embed_relu.backward(de, e_saved, None, True)
        self.embed.backward(dz, x_saved, None, True, input_grad=False)

    # -- the distribution, at sampling time ---------------------------------------------------
    def mean(self, window: np.ndarray) -> np.ndarray:
        """mu for the sampler's window (k, ..., obs_dim), k <= seq_len, s_t last; (..., act_dim).

        LLIRL's ``policy(obs_seq)`` on ``obs_seq`` (k, B, obs_dim) (``sampler.py``:38-40).
        """
        return self._mean_of_features(self.features(window))

    @property
    def feature_size(self) -> int:
        """Width of :meth:`features`: 4H."""
        return 4 * self.hidden_size

    def features(self, obs: np.ndarray) -> np.ndarray:
        """What the policy keeps of each observation (..., obs_dim): the LSTM's input projection
        of its embedding, (..., 4H). A window's mean depends on its observations only through
        these, so the sampler computes them once per step (:meth:`act_on_features`), not once
        for each of the 5 windows an observation sits in."""
        return self._projected(obs)[0]

    def act_on_features(self, feature_window: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """:meth:`act` on the window's :meth:`features` (k, ..., 4H) instead of its observations."""
        return self._mean_of_features(feature_window) + self.std * noise

    def _mean_of_features(self, feature_window: np.ndarray) -> np.ndarray:
        """mu (..., act_dim) of the window whose :meth:`features` are ``feature_window`` (k, ..., 4H)."""
        slots, valid = _as_slots(feature_window, self.seq_len)
        lead = slots.shape[:-2]
        mu, _ = self._head(slots.reshape(-1, self.seq_len, self.feature_size),
                           valid.reshape(-1, self.seq_len))
        return mu.reshape(lead + (self.act_dim,))

    def act(self, window: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """a = mu(window) + sigma * eps for given standard-normal ``noise`` (..., act_dim)."""
        return self.act_on_features(self.features(window), noise)

    def sample(self, window: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """a ~ pi(.|window), unbounded (the environment clips), noise drawn from ``rng``."""
        window = np.asarray(window)
        return self.act(window, rng.standard_normal(window.shape[1:-1] + (self.act_dim,)))

    # -- the distribution, at training time ---------------------------------------------------
    def step_means(self, obs: np.ndarray) -> np.ndarray:
        """mu at every step of a time-major batch: obs (H, ..., obs_dim) -> (H, ..., act_dim)."""
        obs = np.asarray(obs)
        return self._batch_means(obs).reshape(obs.shape[:-1] + (self.act_dim,))

    def log_prob(self, obs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """log pi(a_t | window_t), summed over action dimensions, for a batch: obs (H, ..., obs_dim),
        actions (H, ..., act_dim) -> (H, ...) (LLIRL ``reinforce.py``:52-64)."""
        log_std = self._clamped_log_std()
        z = (np.asarray(actions, dtype=self.dtype) - self.step_means(obs)) / np.exp(log_std)
        return np.sum(-0.5 * z * z - log_std - LOG_SQRT_2PI, axis=-1)

    def grad_log_prob_weighted(self, obs: np.ndarray, actions: np.ndarray,
                               weights: np.ndarray) -> np.ndarray:
        """d/dtheta sum_{t,b} w_tb log pi(a_tb | window_tb), flat (:attr:`params` layout); also
        left in :attr:`grads`. obs (H, ..., obs_dim), actions (H, ..., act_dim), weights (H, ...).

        dF/dmu = w (a - mu) / sigma^2 goes back through the head, the LSTM (BPTT over the
        window) and the embedding; dF/dlog_std_j = [inside the clamp] sum w ((a - mu)^2 / sigma^2 - 1).
        """
        log_std = self._clamped_log_std()
        var = np.exp(2.0 * log_std)
        mu = self._batch_means(obs)
        diff = np.asarray(actions, dtype=self.dtype).reshape(mu.shape) - mu
        w = np.asarray(weights, dtype=self.dtype).reshape(-1, 1)
        self._backward(w * diff / var)
        inside = (self.log_std >= math.log(MIN_STD)) & (self.log_std <= math.log(MAX_STD))
        self.g["log_std"][...] = np.sum(w * (diff * diff / var - 1.0), axis=0) * inside
        return self.grads.copy()
