"""The table of training methods: each declared once, with everything the trainer needs.

A `Method` names its learner class, how many advisors it takes, whether it runs on a
`GuidedEnv`, what its transitions store besides ``(s, a, r, s', done)``,
its acting rule, and the learner's options drawn from the configuration. The configuration's
``advice.method`` choices and the command line's ``--method`` derive from `METHODS`, so
adding a method is one `register_method` call.

    >>> sorted(METHODS)
    ['a2t', 'finetune', 'ibrl', 'jsrl', 'lea-p', 'lea-v', 'none', 'rpl']
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel, ValidationError

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.algorithms.common.config import AdviceConfig, validation_problems
from advice_gym.algorithms.common.networks import Actor
from advice_gym.algorithms.composed import A2T, RPL, composed_act
from advice_gym.algorithms.ibrl import IBRL, IBRLOptions, ibrl_act
from advice_gym.algorithms.jsrl import JSRL, JSRLOptions, jsrl_act
from advice_gym.algorithms.lea import LEAP, LEAV, LEAVOptions, lea_act, select_advice
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import GuidedEnv

__all__ = [
    "METHODS",
    "ActingRule",
    "GuidedChoice",
    "Method",
    "register_method",
    "student_act",
]

ActingRule = Callable[
    [
        TD3,
        np.ndarray,
        dict[str, Any],
        "GuidedEnv[Any, Any] | None",
        np.random.Generator,
        AdviceConfig,
    ],
    np.ndarray,
]
"""``act(agent, obs, info, guided_env, rng, advice_config) -> action``.

Called after the warm-up, outside commitments and epsilon-random steps; ``info`` is the info
that came with ``obs`` (with ``info["advice"]`` on a GuidedEnv)."""


GuidedChoice = Callable[[TD3, np.ndarray, dict[str, Any], AdviceConfig, np.ndarray], int]
"""``choice(agent, obs, info, advice_config, student_action) -> index`` (``K``: the student)."""


def lea_choice(
    agent: TD3, obs: np.ndarray, info: dict[str, Any], advice: AdviceConfig, student: np.ndarray
) -> int:
    """Eq. 5 at test time: the best of the advice and the student's action, always consulted."""
    which = advice.selection_critic
    return select_advice(agent, obs, info["advice"], info["advice_valid"], student, which)


def ibrl_choice(
    agent: TD3, obs: np.ndarray, info: dict[str, Any], advice: AdviceConfig, student: np.ndarray
) -> int:
    """IBRL's rule at test time: the higher pessimistic value, by argmax."""
    assert isinstance(agent, IBRL)
    return agent.choose(obs, info["advice"], info["advice_valid"], student, None)


def student_act(
    agent: TD3,
    obs: np.ndarray,
    info: dict[str, Any],
    guided: GuidedEnv[Any, Any] | None,
    rng: np.random.Generator,
    advice: AdviceConfig,
) -> np.ndarray:
    """The student's action with its exploration noise (DDPG's acting rule)."""
    return agent.act(obs, rng)


def _finetune_from(agent: TD3, advisors: Sequence[Advisor], advice: AdviceConfig) -> None:
    """Initialise the actor (and its target) from the advisor ``advice.finetune_from``."""
    name = advice.finetune_from or ""
    chosen = [a for a in advisors if a.name == name]
    if not chosen:
        raise ValueError(f"finetune_from={name!r}: no such advisor in {[a.name for a in advisors]}")
    if not isinstance(chosen[0], MLPAdvisor):
        raise ValueError(f"finetune_from={name!r}: fine-tuning needs an MLP advisor")
    if not isinstance(agent.actor, Actor):
        raise ValueError(f"fine-tuning needs a plain actor, not {type(agent.actor).__name__}")
    agent.actor.load_advisor(chosen[0])
    agent.actor_target.load_state_dict(agent.actor.state_dict())


def _no_options(advice: AdviceConfig, advisors: Sequence[Advisor]) -> dict[str, Any]:
    return {}


@dataclass(frozen=True)
class Method:
    """A training method.

    Attributes:
        name: what ``advice.method`` calls it.
        description: one line for help texts.
        learner: the learner class (a `TD3`).
        act: the acting rule.
        guided: train on a `GuidedEnv` holding the advisors.
        random_advisor: whether the GuidedEnv may add its random advisor
            (``advice.random_advisor``); methods built on a fixed library say no.
        min_advisors, max_advisors: how many advisors it takes (``None``: no limit).
        stores: what transitions keep besides ``(s, a, r, s', done)``: ``"advice"`` (at
            ``s``) and/or ``"next_advice"`` (at ``s'``).
        learner_options: the learner's keyword arguments, from the advice configuration and
            the advisors.
        prepare: called once with the new learner and the advisors (e.g. to copy weights).
        options: the pydantic model of the method's own options (``advice.options``); its
            learner receives them parsed, as ``options=``. ``None``: it takes none.
        guided_choice: how the guided policy picks at test time (no noise, no exploration):
            ``choice(agent, obs, info, advice_config, student_action) -> index``, ``K`` for the
            student. Evaluations then score the guided policy too, beside the student alone.
    """

    name: str
    description: str
    learner: type[TD3]
    act: ActingRule = student_act
    guided: bool = False
    random_advisor: bool = True
    min_advisors: int = 0
    max_advisors: int | None = None
    stores: frozenset[str] = field(default_factory=frozenset)
    learner_options: Callable[[AdviceConfig, Sequence[Advisor]], Mapping[str, Any]] = _no_options
    prepare: Callable[[TD3, Sequence[Advisor], AdviceConfig], None] | None = None
    options: type[BaseModel] | None = None
    guided_choice: GuidedChoice | None = None

    def parse_options(self, advice: AdviceConfig) -> BaseModel | None:
        """``advice.options`` as the method's options model.

        Raises:
            ValueError: options the method does not take, named with their dotted keys.
        """
        if self.options is None:
            if advice.options:
                raise ValueError(
                    f"method {self.name!r} takes no advice.options, got {sorted(advice.options)}"
                )
            return None
        try:
            return self.options.model_validate(advice.options)
        except ValidationError as error:
            problems = "; ".join(validation_problems(error, prefix="advice.options."))
            raise ValueError(f"method {self.name!r}: {problems}") from None

    @property
    def uses_advisors(self) -> bool:
        """Whether the method reads its advisor library at all (``none`` does not)."""
        return self.guided or self.prepare is not None

    def offers_random_advisor(self, advice: AdviceConfig) -> bool:
        """Whether its `GuidedEnv` adds the random advisor to the library."""
        return self.guided and self.random_advisor and advice.random_advisor

    def check(self, advice: AdviceConfig, advisors: Sequence[Advisor] | Sequence[str]) -> None:
        """Raise a ``ValueError`` naming the method when it cannot run with ``advisors``
        (advisors, or their names): too few or too many, or any for a method that would
        ignore them. The random advisor the `GuidedEnv` adds counts towards the minimum."""
        self.parse_options(advice)
        names = [a if isinstance(a, str) else a.name for a in advisors]
        if not self.uses_advisors:
            if names:
                raise ValueError(
                    f"method {self.name!r} uses no advisors, but {len(names)} were given "
                    f"({', '.join(names)}): drop them, or choose a method that uses them"
                )
            return
        self.check_advisors(len(names) + self.offers_random_advisor(advice), names)

    def check_advisors(self, n: int, names: Sequence[str] | None = None) -> None:
        """Raise a ``ValueError`` naming the method when it does not take ``n`` advisors."""
        if n < self.min_advisors:
            raise ValueError(
                f"method {self.name!r} needs at least {self.min_advisors} advisor(s), got {n}"
            )
        if self.max_advisors is not None and n > self.max_advisors:
            listed = f": {list(names)}" if names is not None else ""
            raise ValueError(
                f"method {self.name!r} takes at most {self.max_advisors} advisor(s), got {n}"
                + listed
            )


METHODS: dict[str, Method] = {}
"""The registered methods, by name."""


def _parsed_options(advice: AdviceConfig, advisors: Sequence[Advisor]) -> dict[str, Any]:
    return {"options": METHODS[advice.method].parse_options(advice)}


def register_method(method: Method) -> Method:
    """Add ``method`` to `METHODS` (a name may be registered once)."""
    if method.name in METHODS:
        raise ValueError(f"a method named {method.name!r} is already registered")
    unknown = set(method.stores) - {"advice", "next_advice"}
    if unknown:
        raise ValueError(f"method {method.name!r}: unknown stored fields {sorted(unknown)}")
    METHODS[method.name] = method
    return method


register_method(Method("none", "DDPG or TD3 without advice", TD3))
register_method(
    Method(
        "finetune",
        "DDPG or TD3 with the actor initialised from one advisor (advice.finetune_from)",
        TD3,
        min_advisors=1,
        prepare=_finetune_from,
    )
)
register_method(
    Method(
        "lea-v",
        "LEA-V: eq. 5 acting, the Bellman target maximised over the next-state advice (eq. 6)",
        LEAV,
        act=lea_act,
        guided=True,
        min_advisors=1,
        stores=frozenset({"next_advice"}),
        learner_options=_parsed_options,
        options=LEAVOptions,
        guided_choice=lea_choice,
    )
)
register_method(
    Method(
        "lea-p",
        "LEA-P: eq. 5 acting, DDPG's actor loss plus beta_A times imitation of the best advice",
        LEAP,
        act=lea_act,
        guided=True,
        min_advisors=1,
        stores=frozenset({"advice"}),
        learner_options=lambda advice, advisors: {
            "beta_a": advice.beta_a,
            "selection_critic": advice.selection_critic,
        },
        guided_choice=lea_choice,
    )
)


def _with_advisors(advice: AdviceConfig, advisors: Sequence[Advisor]) -> dict[str, Any]:
    return {"advisors": advisors}


register_method(
    Method(
        "rpl",
        "RPL: DDPG on base advisor + a learned residual (one advisor)",
        RPL,
        act=composed_act,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        max_advisors=1,
        stores=frozenset({"advice", "next_advice"}),
        learner_options=_with_advisors,
    )
)
register_method(
    Method(
        "a2t",
        "A2T: DDPG on an attention-weighted sum of the advisors and a base network",
        A2T,
        act=composed_act,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        stores=frozenset({"advice", "next_advice"}),
        learner_options=_with_advisors,
    )
)


register_method(
    Method(
        "ibrl",
        "IBRL: act with the higher-Q of the student's and the advisors' actions, the same "
        "choice in the target, a pessimistic ensemble critic (advice.options: beta, ensemble)",
        IBRL,
        act=ibrl_act,
        guided=True,
        min_advisors=1,
        stores=frozenset({"next_advice"}),
        learner_options=_parsed_options,
        options=IBRLOptions,
        guided_choice=ibrl_choice,
    )
)
register_method(
    Method(
        "jsrl",
        "JSRL: the advisor acts for the first h steps of each episode, h shrinking on a "
        "curriculum (advice.options: strategy, stages, tolerance)",
        JSRL,
        act=jsrl_act,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        max_advisors=1,
        learner_options=_parsed_options,
        options=JSRLOptions,
    )
)
