"""TD3's update, which is DDPG when configured so (one critic, no delay, no target smoothing).

Read top to bottom: the networks and their targets, acting with Gaussian noise, and one
update: critic regression on ``r + gamma (1 - terminated) V'(s')``, then (every
``policy_delay`` updates) the actor ascending ``Q(s, mu(s))`` and Polyak averaging of the
targets. `advice_gym.algorithms.lea` overrides two hooks of the update:
`TD3.next_state_value` (LEA-V) and `TD3.actor_loss` (LEA-P).

The update is written once for one seed or many: every tensor of it may carry a leading seed
axis. A learner's own networks take batches ``(B, ...)``; a learner whose networks are the
stacked ones of ``S`` seeds (`advice_gym.algorithms.stacked`) runs the same code on batches
``(S, B, ...)``, each seed's random draws from its own stream (`TD3.streams`).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any, cast

import numpy as np
import torch
from gymnasium import spaces
from numpy.typing import NDArray

from advice_gym.advisors.mlp import MLPAdvisor
from advice_gym.algorithms.common.buffer import Batch
from advice_gym.algorithms.common.config import AgentConfig
from advice_gym.algorithms.common.networks import Actor, Critic
from advice_gym.algorithms.common.stacked_networks import SeedStack, StackedActor

__all__ = [
    "TD3",
    "TrainingDivergedError",
    "check_finite",
    "make_optimizer",
    "numpy_forward",
    "polyak",
    "smoothed_action",
    "soft_choice",
]

NumpyLayers = list[tuple[NDArray[np.float32], NDArray[np.float32]]]
"""``(weight (out, in), bias (out,))`` of each linear layer of an MLP."""


def numpy_forward(
    layers: NumpyLayers, x: NDArray[np.float32], *, columns: bool = False
) -> NDArray[np.float32]:
    """An MLP (ReLU between layers, no output activation) on rows ``x`` with numpy (or on
    the columns of ``x``, ``(in, B)``, with ``columns``); the outputs as rows ``(B, out)``.

    It computes in columns, ``h <- W h + b`` with torch's ``(out, in)`` weights as they lie
    in memory: for a few rows that is several times faster than ``x @ W.T``, for which numpy
    takes a slower path with the transposed operand.
    """
    h = x if columns else np.ascontiguousarray(x.T)
    last = len(layers) - 1
    for i, (weight, bias) in enumerate(layers):
        h = weight @ h
        h += bias[:, None]
        if i < last:
            np.maximum(h, 0.0, out=h)
    return h.T


def make_optimizer(params: Any, config: AgentConfig, lr: float) -> torch.optim.Optimizer:
    """``config.optimizer`` over ``params``: Adam (fused where available) or RMSprop."""
    params = list(params)
    if config.optimizer == "rmsprop":
        return torch.optim.RMSprop(params, lr=lr, foreach=True)
    try:
        return torch.optim.Adam(params, lr=lr, fused=True)
    except (RuntimeError, TypeError):  # pragma: no cover - older torch on this device
        return torch.optim.Adam(params, lr=lr, foreach=True)


def soft_choice(
    values: torch.Tensor, beta: float, generator: torch.Generator | None = None
) -> torch.Tensor:
    """Row-wise indices drawn from ``softmax(beta * values)``; ``-inf`` values are never drawn.

    Examples:
        >>> values = torch.tensor([[0.0, 1.0, -torch.inf]])
        >>> [round(p, 3) for p in torch.softmax(1.0 * values, dim=1)[0].tolist()]
        [0.269, 0.731, 0.0]
        >>> int(soft_choice(values, 1.0)[0]) in (0, 1)
        True
    """
    probabilities = torch.softmax(beta * values, dim=1)
    return torch.multinomial(probabilities, 1, generator=generator)[:, 0]


class TrainingDivergedError(RuntimeError):
    """A loss became NaN or infinite."""


def smoothed_action(
    action: torch.Tensor,
    noise: torch.Tensor,
    config: AgentConfig,
    scale: torch.Tensor,
    low: torch.Tensor,
    high: torch.Tensor,
) -> torch.Tensor:
    """TD3's target smoothing: ``noise`` (standard normal, the shape of ``action``) scaled by
    ``target_policy_noise`` and clipped, added in units of the half-range, then the action
    clipped to ``[low, high]``. The one implementation, for one learner and for stacked ones.
    """
    noise = noise * config.target_policy_noise
    noise = noise.clamp(-config.target_noise_clip, config.target_noise_clip)
    return torch.max(torch.min(action + noise * scale, high), low)


@torch.no_grad()
def polyak(targets: list[torch.Tensor], sources: list[torch.Tensor], tau: float) -> None:
    """``target <- (1 - tau) target + tau source`` for every pair, in one fused call."""
    torch._foreach_lerp_(targets, sources, tau)


def check_finite(metrics: dict[str, float], update: int, who: str = "") -> None:
    """Raise `TrainingDivergedError` when a logged loss or value is NaN or infinite."""
    for name, value in metrics.items():
        if not np.isfinite(value):
            raise TrainingDivergedError(
                f"{name}{who} became {value} at update {update}; stopping (the last "
                "checkpoint is kept)"
            )


class TD3:
    """The learner: TD3's update, configured by `AgentConfig` (``algorithm`` picks the
    DDPG or TD3 preset of critics, policy delay and target smoothing).

    Args:
        obs_size: flattened observation size.
        action_space: the env's ``Box`` action space.
        config: hyperparameters.
        device: torch device.

    Examples:
        >>> import gymnasium as gym
        >>> import numpy as np
        >>> env = gym.make("Pendulum-v1")
        >>> agent = TD3(3, env.action_space, AgentConfig(algorithm="td3", hidden_sizes=(16,)))
        >>> len(agent.critic.q), agent.config.policy_delay  # TD3's two critics and its delay
        (2, 2)
        >>> action = agent.act(np.zeros(3, dtype=np.float32), rng=np.random.default_rng(0))
        >>> bool(np.all(np.abs(action) <= 2.0))  # clipped to Pendulum's torque bounds
        True
    """

    def __init__(
        self, obs_size: int, action_space: spaces.Box, config: AgentConfig, device: str = "cpu"
    ) -> None:
        self.config = config
        self.device = torch.device(device)
        self.act_size = int(np.prod(action_space.shape))
        self.low = action_space.low.reshape(-1).astype(np.float32)
        self.high = action_space.high.reshape(-1).astype(np.float32)
        self.actor = self.make_actor(obs_size, action_space).to(self.device)
        self.critic = Critic(
            obs_size,
            self.act_size,
            config.hidden_sizes,
            n=config.n_critics,
            layer_norm=config.critic_layer_norm,
        ).to(self.device)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_optimizer = make_optimizer(self.actor.parameters(), config, config.actor_lr)
        self.critic_optimizer = make_optimizer(self.critic.parameters(), config, config.critic_lr)
        self.updates = 0
        self._members = list(range(config.n_critics))  # the members of the target's minimum
        # parameter lists, gathered once: walking the module tree every update costs more
        self._params = {
            name: list(getattr(self, name).parameters())
            for name in ("actor", "critic", "actor_target", "critic_target")
        }
        self._scale = torch.as_tensor((self.high - self.low) / 2, device=self.device)
        self._low_t = torch.as_tensor(self.low, device=self.device)
        self._high_t = torch.as_tensor(self.high, device=self.device)
        self._numpy_views: dict[int, tuple[int, NumpyLayers]] = {}
        self.streams: list[torch.Generator] | None = None
        """Per-seed torch generators of a stacked learner; ``None``: torch's global stream."""

    def make_actor(self, obs_size: int, action_space: spaces.Box) -> torch.nn.Module:
        """The policy network (a hook: baselines that compose advice override it)."""
        return Actor(obs_size, action_space, self.config.hidden_sizes)

    def stack_actors(self, actors: Sequence[torch.nn.Module]) -> torch.nn.Module:
        """The policy networks of several seeds as one network on a leading seed axis, for a
        stacked learner (a hook, as `make_actor`)."""
        return StackedActor(cast(Sequence[Actor], actors))

    def student_advisor(self, name: str) -> MLPAdvisor | None:
        """The student as a standalone advisor, or ``None`` when it needs its advisors."""
        return self.actor.to_advisor(name)  # type: ignore[operator]

    # ------------------------------------------------------------------ acting
    def tensor(self, array: NDArray[Any]) -> torch.Tensor:
        """A float32 tensor on the agent's device."""
        return torch.as_tensor(np.asarray(array, dtype=np.float32), device=self.device)

    @torch.no_grad()
    def act(self, obs: NDArray[Any], rng: np.random.Generator | None = None) -> NDArray[np.float32]:
        """``mu(s)``, plus Gaussian exploration noise when ``rng`` is given, clipped."""
        return self.explore(self.policy_mean(obs), rng)

    def policy_mean(self, obs: NDArray[Any], which: str = "online") -> NDArray[np.float32]:
        """``mu(s)`` (or the target actor's) for one observation, without noise."""
        actor = cast(Actor, self.actor if which == "online" else self.actor_target)
        layers = self._numpy_layers(actor.net)
        if layers is None:
            return actor.act(self.tensor(obs).reshape(1, -1))[0].cpu().numpy()
        x = np.asarray(obs, dtype=np.float32).reshape(1, -1)
        out = np.tanh(numpy_forward(layers, x))[0]
        scale, bias = cast(torch.Tensor, actor.action_scale), cast(torch.Tensor, actor.action_bias)
        return out * scale.numpy() + bias.numpy()

    @torch.no_grad()
    def first_critic_values(
        self, obs: NDArray[Any], actions: NDArray[Any], which: str = "online"
    ) -> NDArray[np.float32]:
        """``Q_1(s_i, a_i)`` of a few rows ``(M, O)`` and ``(M, A)`` -> ``(M,)``."""
        critic = cast(Critic, self.critic if which == "online" else self.critic_target)
        layers = self._numpy_layers(cast(torch.nn.Sequential, critic.q[0]))
        if layers is None:
            return critic.values(self.tensor(obs), self.tensor(actions))[0].cpu().numpy()
        columns = np.empty((obs.shape[1] + actions.shape[1], len(obs)), np.float32)
        columns[: obs.shape[1]], columns[obs.shape[1] :] = obs.T, actions.T
        return numpy_forward(layers, columns, columns=True)[:, 0]

    def _numpy_layers(self, net: torch.nn.Sequential) -> NumpyLayers | None:
        """Numpy views of ``net``'s weights when ``config.acting`` is ``"numpy"``, on CPU.

        The views share the parameters' memory, which updates change in place, so they are
        always current.
        """
        if self.config.acting != "numpy" or self.device.type != "cpu":
            return None
        if any(isinstance(m, torch.nn.LayerNorm) for m in net):
            return None  # the numpy path knows linear layers and ReLU only
        key = id(net)
        cached = self._numpy_views.get(key)
        first = next(net.parameters())
        if cached is None or cached[0] != first.data_ptr():
            layers = [
                (m.weight.detach().numpy(), m.bias.detach().numpy())
                for m in net
                if isinstance(m, torch.nn.Linear)
            ]
            cached = (first.data_ptr(), layers)
            self._numpy_views[key] = cached
        return cached[1]

    def explore(self, action: NDArray[Any], rng: np.random.Generator | None) -> NDArray[np.float32]:
        """``action`` plus Gaussian exploration noise when ``rng`` is given, clipped."""
        if rng is not None and self.config.exploration_noise > 0:
            noise = rng.normal(0.0, self.config.exploration_noise, self.act_size)
            action = action + noise.astype(np.float32) * (self.high - self.low) / 2
        return np.clip(action, self.low, self.high).astype(np.float32)

    @torch.no_grad()
    def candidate_values(
        self,
        obs: torch.Tensor,
        candidates: torch.Tensor,
        which: str = "online",
        *,
        twin_min: bool = False,
    ) -> torch.Tensor:
        """Values of every candidate: obs ``(B, O)``, candidates ``(B, M, A)`` -> ``(B, M)``.

        ``Q_1(s, a)``, or with ``twin_min`` the Bellman target's pessimistic value (`pessimistic`:
        the minimum over the critics, or over the update's random subset of them).
        """
        critic = cast(Critic, self.critic if which == "online" else self.critic_target)
        *seeds, batch, m, _ = candidates.shape
        repeated = obs[..., None, :].expand(*seeds, batch, m, obs.shape[-1])
        repeated = repeated.reshape(*seeds, batch * m, -1)
        flat = candidates.reshape(*seeds, batch * m, -1)
        if twin_min:
            chosen = critic.values(repeated, flat, self._members).min(dim=0).values
        else:
            chosen = critic.values(repeated, flat, [0])[0]
        return chosen.reshape(*seeds, batch, m)

    def draw_target_members(self) -> None:
        """Draw the members whose minimum makes this update's target (``target_critics`` of
        them, without replacement, from torch's stream), as IBRL does at each update."""
        m, n = self.config.target_critics, self.config.n_critics
        if m is None or m >= n:
            return
        if self.streams is None:
            self._members = sorted(int(i) for i in torch.randperm(n)[:m])
        else:  # a list per seed, each from its own stream
            draws = [torch.randperm(n, generator=g)[:m] for g in self.streams]
            self._members = [sorted(int(i) for i in drawn) for drawn in draws]  # type: ignore[misc]

    def standard_normal(self, like: torch.Tensor) -> torch.Tensor:
        """Standard normal noise of ``like``'s shape: from torch's stream, or each seed's
        slice from its own (`streams`)."""
        if self.streams is None:
            return torch.randn_like(like)
        return torch.stack(
            [torch.randn(like.shape[1:], generator=g, device=like.device) for g in self.streams]
        )

    def draw_index(self, values: torch.Tensor, beta: float) -> torch.Tensor:
        """Indices drawn row by row from ``softmax(beta * values)`` over the last axis
        (`soft_choice`), each seed's from its own stream."""
        if self.streams is None:
            return soft_choice(values, beta)
        draws = [soft_choice(v, beta, g) for v, g in zip(values, self.streams, strict=True)]
        return torch.stack(draws)

    # ------------------------------------------------------------------ learning hooks
    def target_action(self, next_obs: torch.Tensor) -> torch.Tensor:
        """``mu'(s')``, with TD3's clipped smoothing noise."""
        return self.smoothed(self.actor_target(next_obs))

    def smoothed(self, next_action: torch.Tensor) -> torch.Tensor:
        """TD3's target smoothing: clipped Gaussian noise added, then clipped to the bounds."""
        if self.config.target_policy_noise > 0:
            noise = self.standard_normal(next_action)
            return smoothed_action(
                next_action, noise, self.config, self._scale, self._low_t, self._high_t
            )
        return next_action

    def next_state_value(self, batch: Batch, next_obs: torch.Tensor) -> torch.Tensor:
        """``V'(s')`` for the Bellman target: ``min_i Q'_i(s', mu'(s'))`` (over the update's
        members, `pessimistic`)."""
        action = self.target_action(next_obs)
        return self.critic_target(next_obs, action, self._members).min(dim=0).values

    def policy_value(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """What the actor ascends: ``Q_1(s, a)``, or the minimum over the members when
        ``actor_q`` is ``"min"``."""
        if self.config.actor_q == "min":
            return self.critic(obs, action).min(dim=0).values
        return self.critic(obs, action, [0])[0]

    def actor_loss(
        self, batch: Batch, obs: torch.Tensor
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """DDPG's policy loss ``-Q_1(s, mu(s))`` (eq. 1), averaged over the batch (of each
        seed), and what to log beside it."""
        return -self.policy_value(obs, self.actor(obs)).mean(dim=-1), {}

    def after_evaluation(
        self,
        student_return: float,
        guided_return: float | None = None,
        guided_lengths: Sequence[int] | None = None,
    ) -> dict[str, float]:
        """Called after each evaluation with the student's mean return, and the guided
        policy's mean return and episode lengths where the method has one; what it returns is
        logged with them (a hook for curricula such as JSRL's)."""
        return {}

    def extra_state(self) -> dict[str, Any]:
        """State of a subclass to keep in checkpoints (a hook)."""
        return {}

    def load_extra_state(self, state: dict[str, Any]) -> None:
        """Restore `extra_state`."""

    # ------------------------------------------------------------------ one update
    def update(self, batch: Batch) -> dict[str, float]:
        """One gradient step on the critic, and on the actor every ``policy_delay`` steps."""
        metrics = {name: float(value) for name, value in self.update_seeds(batch).items()}
        check_finite(metrics, self.updates)
        return metrics

    def update_seeds(self, batch: Batch) -> dict[str, torch.Tensor]:
        """`update` on a batch with an optional leading seed axis; the logged values, one
        per seed (0-d for a learner of one seed, ``(S,)`` for a stack), unchecked."""
        obs, actions = self.tensor(batch.obs), self.tensor(batch.actions)
        rewards, terminated = self.tensor(batch.rewards), self.tensor(batch.terminated)
        next_obs = self.tensor(batch.next_obs)
        self.draw_target_members()
        with torch.no_grad():
            target = rewards + self.config.gamma * (1.0 - terminated) * self.next_state_value(
                batch, next_obs
            )
        q = self.critic(obs, actions)
        critic_loss = ((q - target[None]) ** 2).mean(dim=-1).sum(dim=0)
        self.critic_optimizer.zero_grad(set_to_none=True)
        critic_loss.sum().backward()
        self._clip_gradients("critic")
        self.critic_optimizer.step()
        logged = {"critic_loss": critic_loss.detach(), "q_mean": q[0].detach().mean(dim=-1)}

        self.updates += 1
        if self.updates % self.config.policy_delay == 0:
            self._critic_requires_grad(False)  # the actor's loss needs no critic gradients
            try:
                actor_loss, extra = self.actor_loss(batch, obs)
                self.actor_optimizer.zero_grad(set_to_none=True)
                actor_loss.sum().backward()
            finally:
                self._critic_requires_grad(True)
            self._clip_gradients("actor")
            self.actor_optimizer.step()
            logged["actor_loss"] = actor_loss.detach()
            logged.update({name: value.detach() for name, value in extra.items()})
            self._polyak("actor")
            self._polyak("critic")
        return logged

    def _clip_gradients(self, name: str) -> None:
        max_norm = self.config.max_grad_norm
        if max_norm is None:
            return
        net = getattr(self, name)
        if isinstance(net, SeedStack):
            net.clip_gradients(max_norm)  # each seed's norm on its own
        else:
            torch.nn.utils.clip_grad_norm_(self._params[name], max_norm)

    def _critic_requires_grad(self, flag: bool) -> None:
        for param in self._params["critic"]:
            param.requires_grad_(flag)

    def _polyak(self, name: str) -> None:
        """``target <- (1 - tau) target + tau net``, all parameters in one fused call."""
        polyak(self._params[f"{name}_target"], self._params[name], self.config.tau)

    # ------------------------------------------------------------------ checkpoints
    def state_dict(self) -> dict[str, Any]:
        """Networks, targets, optimisers and the update counter."""
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optimizer": self.actor_optimizer.state_dict(),
            "critic_optimizer": self.critic_optimizer.state_dict(),
            "updates": self.updates,
            "extra": self.extra_state(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore `state_dict`."""
        for name in (
            "actor",
            "critic",
            "actor_target",
            "critic_target",
            "actor_optimizer",
            "critic_optimizer",
        ):
            getattr(self, name).load_state_dict(state[name])
        self.updates = int(state["updates"])
        self.load_extra_state(dict(state.get("extra", {})))
