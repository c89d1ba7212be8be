"""A policy-gradient method's run as a loop that can stop after any task and continue bit for bit.

Every method of :mod:`dgcrl_ref.pg` is a :class:`TaskLoop`: :meth:`~TaskLoop.prepare` once before
the first task (pre-training, meta-training, clustering, or just the first policy), then
:meth:`~TaskLoop.learn` for task i = 0, 1, ... (``num_iter`` iterations of the domain's learner
on the policy the method trains on task i, then p_i(i Delta)), and :meth:`~TaskLoop.result` after
the last (p_i(T) with the policy the method holds for each task at the end). A subclass says
only which policy trains on task i (:meth:`~TaskLoop.start_task`) and which one answers for it
at the end (:meth:`~TaskLoop.policy_for`).

The policies and learners live in named *slots* (``"policy"``, ``"pretrained"``,
``"cluster3"``, ...), in the order they were made. Between tasks the whole state is:

- :meth:`~TaskLoop.arrays`: the learning curves (``learning_curves``, as results.npz and the
  report name them), p_i(i Delta) and the method's extras;
- :meth:`~TaskLoop.state_dict`: each slot's flat parameters (``policy_<slot>``) and its
  learner's state (``learner_<slot>_<name>``, e.g. Adam's moments);
- :meth:`~TaskLoop.json_state`: the slots' order, which have learners, the generators' states;

and :meth:`~TaskLoop.restore` puts a fresh loop back into it (the driver,
:mod:`dgcrl_ref.pg.run`, writes them as a checkpoint after every task). The evaluation
generators are made fresh per task (:meth:`~dgcrl_ref.pg.protocol.Streams.evaluation_rng`), so
they hold no state.
"""
from __future__ import annotations

import numpy as np

from dgcrl_ref.pg.protocol import (STREAMS, Evaluator, Learner, OnIteration, PGResult, Policy,
                                   Streams, check_inputs, family, learner_for, make_env, set_task,
                                   train_on_task)
from dgcrl_ref.pg.sampler import BATCH_SIZE

GENERATORS = STREAMS[:-1]
"""The streams whose state moves (the evaluation parent is only ever split)."""


class TaskLoop:
    """The shared loop; subclasses set :attr:`method` and the hooks below."""

    method = ""

    def __init__(self, env_name: str, tasks: np.ndarray, iterations: int, rng: np.random.Generator, *,
                 batch_size: int = BATCH_SIZE, env_kwargs: dict | None = None, evaluate: bool = True,
                 on_iteration: OnIteration | None = None):
        self.env_name, self.iterations, self.batch_size = env_name, iterations, batch_size
        self.env_kwargs, self.on_iteration = env_kwargs, on_iteration
        self.tasks = check_inputs(tasks, iterations)
        self.streams = Streams.from_rng(rng)
        self.family = family(env_name)
        self.env = make_env(env_name, env_kwargs)
        self.evaluator = Evaluator(env_name, self.tasks, self.streams, evaluate, env_kwargs)
        n = len(self.tasks)
        self.curves = np.full((n, iterations), np.nan)
        self.p_end = np.full(n, np.nan)
        self.extras: dict[str, np.ndarray] = self.empty_extras()
        self.policies: dict[str, Policy] = {}
        self.learners: dict[str, Learner] = {}
        self.tasks_done = 0

    # -- the hooks ----------------------------------------------------------------------------
    def make_policy(self, rng: np.random.Generator) -> Policy:
        """A new policy of the method's architecture, its weights drawn from ``rng``."""
        raise NotImplementedError

    def empty_extras(self) -> dict[str, np.ndarray]:
        """The method's extra arrays before :meth:`prepare` fills them (their final shapes)."""
        return {}

    def prepare(self) -> None:
        """What comes before task 1 (at least the first slot)."""
        raise NotImplementedError

    def start_task(self, i: int) -> str:
        """The slot that trains on task i, made ready for it (reloaded, opened, ...)."""
        raise NotImplementedError

    def policy_for(self, i: int) -> Policy:
        """The policy the method holds for task i now (p_i(T) after the last task)."""
        raise NotImplementedError

    # -- slots --------------------------------------------------------------------------------
    def add_slot(self, name: str, policy: Policy, learner: bool = True) -> Policy:
        """Keep ``policy`` as slot ``name``, with a new learner of the domain if ``learner``."""
        if name in self.policies:
            raise ValueError(f"slot {name!r} exists already")
        self.policies[name] = policy
        if learner:
            self.learners[name] = learner_for(self.family, policy)
        return policy

    # -- the loop -----------------------------------------------------------------------------
    def learn(self, i: int) -> None:
        """Task i: ``iterations`` iterations on its slot, then p_i(i Delta)."""
        if i != self.tasks_done:
            raise ValueError(f"task {i} cannot come after {self.tasks_done} finished tasks")
        slot = self.start_task(i)
        set_task(self.env, self.tasks[i])
        self.curves[i] = train_on_task(self.policies[slot], self.learners[slot], self.env,
                                       self.iterations, self.streams.train, i, self.on_iteration,
                                       self.batch_size)
        self.p_end[i] = self.evaluator(i, self.policies[slot])
        self.tasks_done = i + 1

    def result(self) -> PGResult:
        """After the last task: p_i(T) for every task, and everything recorded."""
        if self.tasks_done != len(self.tasks):
            raise ValueError(f"{self.tasks_done} of {len(self.tasks)} tasks are done")
        p_final = self.evaluator.final(self.policy_for)
        return PGResult(self.method, self.curves.copy(), self.p_end.copy(), p_final,
                        {name: value.copy() for name, value in self.extras.items()})

    def run(self) -> PGResult:
        """The whole run, uninterrupted."""
        self.prepare()
        for i in range(len(self.tasks)):
            self.learn(i)
        return self.result()

    # -- the state between tasks ---------------------------------------------------------------
    def arrays(self) -> dict[str, np.ndarray]:
        return {"learning_curves": self.curves, "p_end_of_task": self.p_end, **self.extras}

    def state_dict(self) -> dict[str, np.ndarray]:
        out = {f"policy_{name}": policy.flat() for name, policy in self.policies.items()}
        for name, learner in self.learners.items():
            out.update({f"learner_{name}_{key}": value for key, value in learner.state_dict().items()})
        return out

    def json_state(self) -> dict:
        return {"tasks_done": self.tasks_done, "slots": list(self.policies),
                "learners": list(self.learners),
                "generators": {name: getattr(self.streams, name).bit_generator.state
                               for name in GENERATORS}}

    def restore(self, arrays: dict[str, np.ndarray], params: dict[str, np.ndarray], state: dict) -> None:
        """Put this fresh loop (made with the run's settings) back into a saved state, or ValueError."""
        try:
            slots, with_learner = list(state["slots"]), list(state["learners"])
            done, generators = int(state["tasks_done"]), state["generators"]
            for name in GENERATORS:
                getattr(self.streams, name).bit_generator.state = generators[name]
        except (KeyError, TypeError) as err:
            raise ValueError(f"damaged loop state ({err!r})") from err
        if not 1 <= done <= len(self.tasks) or not set(with_learner) <= set(slots):
            raise ValueError(f"damaged loop state: tasks_done {done}, slots {slots}, learners {with_learner}")
        expected = {f"policy_{name}" for name in slots}
        missing = sorted(expected - set(params))
        if missing:
            raise ValueError(f"the checkpoint lacks {missing}")
        scratch = np.random.default_rng(0)  # weights overwritten below
        self.policies, self.learners = {}, {}
        for name in slots:
            policy = self.add_slot(name, self.make_policy(scratch), learner=name in with_learner)
            policy.set_flat(params[f"policy_{name}"])
            if name in self.learners:
                prefix = f"learner_{name}_"
                self.learners[name].load_state_dict(
                    {key[len(prefix):]: value for key, value in params.items() if key.startswith(prefix)})
        self.curves[...] = arrays["learning_curves"]
        self.p_end[...] = arrays["p_end_of_task"]
        for name in self.extras:
            self.extras[name] = np.array(arrays[name], dtype=self.extras[name].dtype)
        self.tasks_done = done
