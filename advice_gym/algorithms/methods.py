"""The table of training methods: each declared once, with everything the trainer needs.

A `Method` names its learner class, how many advisors it takes, whether it runs on a
`GuidedEnv`, what its transitions store besides ``(s, a, r, s', done)``, its acting rule, and
the model of its own options (``advice.options``). The configuration holds data only;
`resolve` checks ``advice.method`` and ``advice.options`` against this table for the trainer,
the sweep specs and the command line alike. The command line's ``--method`` derives from
`METHODS`, so adding a method is one module and one `register_method` call.

    >>> sorted(METHODS)
    ['a2t', 'finetune', 'ibrl', 'jsrl', 'lea-p', 'lea-v', 'none', 'rpl']
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from advice_gym.advisors.base import Advisor
from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.algorithms.common.config import (
    AdviceConfig,
    ConfigError,
    TrainConfig,
    validation_problems,
)
from advice_gym.algorithms.common.networks import Actor
from advice_gym.algorithms.composed import A2T, RPL, composed_act
from advice_gym.algorithms.ibrl import IBRL, IBRLOptions, ibrl_act
from advice_gym.algorithms.jsrl import JSRL, JSRLOptions, jsrl_act, jsrl_choice
from advice_gym.algorithms.lea import (
    LEAP,
    LEAV,
    LEAOptions,
    LEAPOptions,
    LEAVOptions,
    lea_act,
    select_advice,
)
from advice_gym.algorithms.td3 import TD3
from advice_gym.guided_env import GuidedEnv

__all__ = [
    "METHODS",
    "ActingRule",
    "FinetuneOptions",
    "GuidedChoice",
    "Method",
    "canonical_dump",
    "method_named",
    "options_to_learner",
    "read_config",
    "register_method",
    "resolve",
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
    options = getattr(agent, "options", None)
    which = options.selection_critic if isinstance(options, LEAOptions) else "target"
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


class FinetuneOptions(BaseModel):
    """The options of ``finetune`` (``advice.options``).

    Attributes:
        advisor: the name of the advisor whose weights start the actor (an MLP advisor).
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    advisor: str


def _finetune_from(agent: TD3, advisors: Sequence[Advisor], advice: AdviceConfig) -> None:
    """Initialise the actor (and its target) from the advisor ``advice.options.advisor``."""
    options = resolve(advice).parse_options(advice)
    assert isinstance(options, FinetuneOptions)
    name = options.advisor
    chosen = [a for a in advisors if a.name == name]
    if not chosen:
        raise ValueError(
            f"advice.options.advisor={name!r}: no such advisor in {[a.name for a in advisors]}"
        )
    if not isinstance(chosen[0], MLPAdvisor):
        raise ValueError(f"advice.options.advisor={name!r}: fine-tuning needs an MLP advisor")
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
        uses_advisors: whether it reads the advisor library at all (``none`` does not).
        is_baseline: the method that the reports compare every other one with.
        guided: train on a `GuidedEnv` holding the advisors.
        random_advisor: whether the GuidedEnv may add its random advisor
            (``advice.random_advisor``); methods built on a fixed library say no.
        min_advisors, max_advisors: how many advisors it takes (``None``: no limit).
        stores_advice: transitions keep the advice on offer at ``s`` besides
            ``(s, a, r, s', done)``.
        stores_next_advice: they keep the advice on offer at ``s'``.
        learner_options: the learner's keyword arguments, from the advice configuration and
            the advisors.
        prepare: called once with the new learner and the advisors (e.g. to copy weights).
        options: the pydantic model of the method's own options (``advice.options``); its
            learner receives them parsed, as ``options=``. ``None``: it takes none.
        former_keys: flat ``advice`` keys of earlier versions that are now options of this
            method (``{"beta_a": "beta_a"}``); `read_config` moves them.
        guided_choice: how the guided policy picks at test time (no noise, no exploration):
            ``choice(agent, obs, info, advice_config, student_action) -> index``, ``K`` for the
            student. Evaluations then score the guided policy too, beside the student alone.
        selects_advice: it chooses among the advisors by their worth at every step (eq. 5,
            IBRL's rule), so the advisor gate (``advice.gate``) can serve it.
    """

    name: str
    description: str
    learner: type[TD3]
    act: ActingRule = student_act
    uses_advisors: bool = False
    is_baseline: bool = False
    guided: bool = False
    random_advisor: bool = True
    min_advisors: int = 0
    max_advisors: int | None = None
    stores_advice: bool = False
    stores_next_advice: bool = False
    learner_options: Callable[[AdviceConfig, Sequence[Advisor]], Mapping[str, Any]] = _no_options
    prepare: Callable[[TD3, Sequence[Advisor], AdviceConfig], None] | None = None
    options: type[BaseModel] | None = None
    guided_choice: GuidedChoice | None = None
    selects_advice: bool = False
    former_keys: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (self.guided or self.min_advisors or self.prepare) and not self.uses_advisors:
            raise ValueError(
                f"method {self.name!r} trains on advisors (guided, min_advisors or prepare) "
                "but says uses_advisors=False"
            )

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


def method_named(name: str) -> Method:
    """The entry called ``name``.

    Raises:
        ConfigError: no method has that name; the message lists those that exist.

    Examples:
        >>> method_named("lea-v").guided
        True
        >>> try:
        ...     method_named("lea")
        ... except ConfigError as error:
        ...     print(error)
        unknown method 'lea'; choose from none, finetune, lea-v, lea-p, rpl, a2t, ibrl, jsrl
    """
    method = METHODS.get(name)
    if method is None:
        known = ", ".join(METHODS)
        raise ConfigError(f"unknown method {name!r}; choose from {known}")
    return method


def resolve(advice: AdviceConfig) -> Method:
    """The entry of ``advice.method``, with ``advice.options`` checked against its model.

    The one check of a configuration's method, used by the trainer, the sweep specs and the
    command line.

    Raises:
        ConfigError: an unknown method, or options it does not take (named by dotted key).

    Examples:
        >>> resolve(AdviceConfig(method="lea-p", options={"beta_a": 10})).name
        'lea-p'
        >>> try:
        ...     resolve(AdviceConfig(method="lea-p", options={"beta": 10}))
        ... except ConfigError as error:
        ...     print(error)
        method 'lea-p': advice.options.beta: unknown key
    """
    try:
        method = method_named(advice.method)
    except ConfigError as error:
        raise ConfigError(f"advice.method: {error}") from None
    try:
        method.parse_options(advice)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    if advice.gate is not None and not method.selects_advice:
        selecting = ", ".join(m.name for m in METHODS.values() if m.selects_advice)
        raise ConfigError(
            f"advice.gate: method {method.name!r} selects no advice to gate (the gate serves "
            f"{selecting})"
        )
    return method


def read_config(data: Mapping[str, Any]) -> TrainConfig:
    """A configuration as a run folder or checkpoint holds it, written by this version or an
    earlier one.

    Earlier versions spelled some method options as flat ``advice`` keys (``beta_a``,
    ``selection_critic``, ``finetune_from``). Each moves into ``advice.options`` when the
    run's method reads it (`Method.former_keys`); any other is dropped, as the method never
    read it.

    Raises:
        pydantic.ValidationError: a configuration this version cannot read.

    Examples:
        >>> old = {"advice": {"method": "lea-p", "beta_a": 10.0, "finetune_from": None}}
        >>> read_config(old).advice.options
        {'beta_a': 10.0}
    """
    given = data.get("advice")
    if not isinstance(given, Mapping):
        return TrainConfig.model_validate(data)
    advice = dict(given)
    method = METHODS.get(str(advice.get("method", AdviceConfig.model_fields["method"].default)))
    former = {key for entry in METHODS.values() for key in entry.former_keys}
    moved = {key: advice.pop(key) for key in sorted(former & advice.keys())}
    options = dict(advice.get("options") or {})
    if method is not None:
        for key, value in moved.items():
            option = method.former_keys.get(key)
            if option is not None and option not in options:
                options[option] = value
    advice["options"] = options
    return TrainConfig.model_validate({**data, "advice": advice})


def canonical_dump(config: TrainConfig) -> dict[str, Any]:
    """``config`` as JSON data, its method's options complete with their defaults, so that two
    configurations that train alike compare equal.

    Examples:
        >>> from advice_gym.algorithms.common.config import load_config
        >>> given = load_config(overrides={"advice.method": "lea-p"})
        >>> spelled = load_config(overrides={"advice.method": "lea-p", "advice.options.beta_a": 1})
        >>> canonical_dump(given) == canonical_dump(spelled)
        True
    """
    dump = config.model_dump(mode="json")
    method = METHODS.get(config.advice.method)
    if method is not None and method.options is not None:
        try:
            parsed = method.options.model_validate(config.advice.options)
        except ValidationError:  # left as given: the comparison then names the key
            return dump
        dump["advice"]["options"] = parsed.model_dump(mode="json")
    return dump


def options_to_learner(advice: AdviceConfig, advisors: Sequence[Advisor]) -> dict[str, Any]:
    """``learner_options`` of a method whose learner takes its parsed options as ``options=``."""
    return {"options": resolve(advice).parse_options(advice)}


def register_method(method: Method) -> Method:
    """Add ``method`` to `METHODS` (a name may be registered once)."""
    if method.name in METHODS:
        raise ValueError(f"a method named {method.name!r} is already registered")
    METHODS[method.name] = method
    return method


register_method(Method("none", "DDPG or TD3 without advice", TD3, is_baseline=True))
register_method(
    Method(
        "finetune",
        "DDPG or TD3 with the actor initialised from one advisor (advice.options: advisor)",
        TD3,
        uses_advisors=True,
        min_advisors=1,
        prepare=_finetune_from,
        options=FinetuneOptions,
        former_keys={"finetune_from": "advisor"},
    )
)
register_method(
    Method(
        "lea-v",
        "LEA-V: eq. 5 acting, the Bellman target maximised over the next-state advice (eq. 6)",
        LEAV,
        act=lea_act,
        uses_advisors=True,
        guided=True,
        min_advisors=1,
        stores_next_advice=True,
        learner_options=options_to_learner,
        options=LEAVOptions,
        guided_choice=lea_choice,
        selects_advice=True,
        former_keys={"selection_critic": "selection_critic"},
    )
)
register_method(
    Method(
        "lea-p",
        "LEA-P: eq. 5 acting, DDPG's actor loss plus beta_A times imitation of the best advice "
        "(advice.options: beta_a, selection_critic)",
        LEAP,
        act=lea_act,
        uses_advisors=True,
        guided=True,
        min_advisors=1,
        stores_advice=True,
        learner_options=options_to_learner,
        options=LEAPOptions,
        guided_choice=lea_choice,
        selects_advice=True,
        former_keys={"beta_a": "beta_a", "selection_critic": "selection_critic"},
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
        uses_advisors=True,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        max_advisors=1,
        stores_advice=True,
        stores_next_advice=True,
        learner_options=_with_advisors,
    )
)
register_method(
    Method(
        "a2t",
        "A2T: DDPG on an attention-weighted sum of the advisors and a base network",
        A2T,
        act=composed_act,
        uses_advisors=True,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        stores_advice=True,
        stores_next_advice=True,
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
        uses_advisors=True,
        guided=True,
        min_advisors=1,
        stores_next_advice=True,
        learner_options=options_to_learner,
        options=IBRLOptions,
        guided_choice=ibrl_choice,
        selects_advice=True,
    )
)
register_method(
    Method(
        "jsrl",
        "JSRL: the advisor acts for the first h steps of each episode, h shrinking on a "
        "curriculum (advice.options: strategy, stages, max_horizon, tolerance, judge)",
        JSRL,
        act=jsrl_act,
        uses_advisors=True,
        guided=True,
        random_advisor=False,
        min_advisors=1,
        max_advisors=1,
        learner_options=options_to_learner,
        options=JSRLOptions,
        guided_choice=jsrl_choice,
    )
)
