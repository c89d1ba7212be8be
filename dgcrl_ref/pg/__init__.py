"""The policy-gradient learners of the paper's five baselines (Naive, Robust Policy, Adaptive, MAML
and LLIRL, as run by the LLIRL code, github.com/HeyuanMingong/llirl), written in NumPy:

- policies: the Gaussian MLP (:mod:`~dgcrl_ref.pg.gaussian`) and Adaptive's LSTM policy
  (:mod:`~dgcrl_ref.pg.lstm`), both on one flat parameter vector (:mod:`~dgcrl_ref.pg.flat`);
- rollouts: 16 episodes as one batch of environments (:mod:`~dgcrl_ref.pg.sampler`);
- learners: REINFORCE on navigation (:mod:`~dgcrl_ref.pg.reinforce`); PPO on MuJoCo
  (:mod:`~dgcrl_ref.pg.ppo`) with the linear feature baseline (:mod:`~dgcrl_ref.pg.baseline`)
  and GAE (:mod:`~dgcrl_ref.pg.gae`); gradient-norm clipping (:mod:`~dgcrl_ref.pg.clipping`);
- MAML's second-order meta-gradient through one inner step, with an exact Hessian-vector
  product (:mod:`~dgcrl_ref.pg.hvp`, :mod:`~dgcrl_ref.pg.maml`);
- LLIRL's environment clustering: the CRP prior and posterior (:mod:`~dgcrl_ref.pg.crp`) and the
  mixture of environment models with one EM step per task (:mod:`~dgcrl_ref.pg.env_models`).

- the five methods as task loops over a sequence, one module each: :mod:`~dgcrl_ref.pg.naive`
  (``pg-naive``), :mod:`~dgcrl_ref.pg.robust`, :mod:`~dgcrl_ref.pg.adaptive`,
  :mod:`~dgcrl_ref.pg.maml_method`, :mod:`~dgcrl_ref.pg.llirl`, on the shared pieces of
  :mod:`~dgcrl_ref.pg.protocol` (p_i: the mean return of 16 stochastic rollouts) and the
  resumable loop of :mod:`~dgcrl_ref.pg.task_loop`;
- a run of one of them from a run directory, with checkpoints and resume
  (:mod:`~dgcrl_ref.pg.config`, :mod:`~dgcrl_ref.pg.runner`; ``python -m dgcrl_ref ENV --method robust``).

Each part is tested against finite differences, hand-worked numbers and torch.
"""
