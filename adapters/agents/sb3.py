"""Stable-Baselines3 on a GuidedEnv: store what was executed, and choose advice with eq. 5.

When a `GuidedEnv` follows an advisor, the environment executes the
advisor's action, not the one SB3's policy chose; SB3 would store its own. Two pieces fix
that and let SB3's off-policy algorithms (TD3, SAC, DDPG) use the advice as LEA does:

* `ExecutedActionReplayBuffer`, a ``replay_buffer_class``: every transition keeps
  ``info["executed_action"]`` (scaled to ``[-1, 1]`` as SB3 stores Box actions);
* `LEASelection`, a ``VecEnv`` wrapper: at a step with no commitment running, with
  probability ``reuse_prob``, it scores the advice and the agent's own action with the agent's
  critic (eq. 5) and commits the sub-env to the advisor that wins.

Example (see the docs' "Your own agent" page for a run)::

    venv = LEASelection(DummyVecEnv([lambda: GuidedEnv(gym.make("Pendulum-v1"), advisors)]))
    model = TD3("MlpPolicy", venv, replay_buffer_class=ExecutedActionReplayBuffer)
    venv.attach(model)
    model.learn(20_000)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from adapters._optional import require

require("stable_baselines3", "sb3", "The Stable-Baselines3 integration")

import torch  # noqa: E402
from stable_baselines3.common.buffers import ReplayBuffer  # noqa: E402
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper  # noqa: E402

from advice_gym.guided_env import AGENT  # noqa: E402

__all__ = ["ExecutedActionReplayBuffer", "LEASelection"]


class ExecutedActionReplayBuffer(ReplayBuffer):
    """A replay buffer that stores the action a GuidedEnv executed, not the policy's.

    Pass it as ``replay_buffer_class`` to TD3, SAC or DDPG. On steps where an advisor acted
    (``info["acted_by"] >= 0``) the stored action is ``info["executed_action"]``, scaled to
    ``[-1, 1]`` like every Box action SB3 stores; other steps are stored as SB3 does.
    """

    def add(  # type: ignore[override]
        self,
        obs: NDArray[Any],
        next_obs: NDArray[Any],
        action: NDArray[Any],
        reward: NDArray[Any],
        done: NDArray[Any],
        infos: list[dict[str, Any]],
    ) -> None:
        """Store the transitions, with the executed actions of advisor steps."""
        action = np.array(action, copy=True)
        low, high = self.action_space.low, self.action_space.high  # type: ignore[attr-defined]
        for i, info in enumerate(infos):
            if int(info.get("acted_by", AGENT)) >= 0:
                executed = np.asarray(info["executed_action"], dtype=np.float64)
                scaled = 2.0 * (executed - low) / (high - low) - 1.0
                action[i] = scaled.reshape(action[i].shape)
        super().add(obs, next_obs, action, reward, done, infos)


class LEASelection(VecEnvWrapper):
    """LEA's acting rule (eq. 5 and commitment) for an SB3 agent on a VecEnv of GuidedEnvs.

    Args:
        venv: a VecEnv whose sub-envs are (wrapped) `GuidedEnv`.
        reuse_prob: chance, at a step with no commitment running, to consult the advice.
        seed: of the consultation draws.

    Call `attach` with the model once it exists. Until the model's ``learning_starts``
    steps have passed (SB3 acts at random then), no advice is consulted.
    """

    def __init__(self, venv: VecEnv, *, reuse_prob: float = 0.2, seed: int | None = None) -> None:
        if not 0.0 <= reuse_prob <= 1.0:
            raise ValueError(f"reuse_prob must be in [0, 1], got {reuse_prob}")
        super().__init__(venv)
        self.reuse_prob = reuse_prob
        self.rng = np.random.default_rng(seed)
        self.model: Any = None
        self.commits = 0
        self._obs: Any = None
        self._infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]

    def attach(self, model: Any) -> LEASelection:
        """Score advice with ``model``'s critic from now on (TD3, SAC or DDPG)."""
        if not hasattr(getattr(model, "critic", None), "q1_forward"):
            raise TypeError(
                f"LEASelection needs an SB3 off-policy model with a critic, got {type(model)}"
            )
        self.model = model
        return self

    def reset(self) -> Any:
        """Reset, keeping each sub-env's advice for the first observation."""
        obs = self.venv.reset()
        self._obs, self._infos = obs, [dict(i) for i in self.venv.reset_infos]
        return obs

    def step_async(self, actions: NDArray[Any]) -> None:
        """Commit the sub-envs where eq. 5 prefers an advisor, then step."""
        for i, k in self._choices(actions).items():
            self.venv.env_method("commit", k, indices=[i])
            self.commits += 1
        self.venv.step_async(actions)

    def step_wait(self) -> Any:
        """Step, keeping each sub-env's advice for its new observation."""
        obs, rewards, dones, infos = self.venv.step_wait()
        self._obs = obs
        self._infos = [
            dict(self.venv.reset_infos[i]) if done else info
            for i, (done, info) in enumerate(zip(dones, infos, strict=True))
        ]
        return obs, rewards, dones, infos

    @torch.no_grad()
    def _choices(self, actions: NDArray[Any]) -> dict[int, int]:
        """``{env index: advisor index}`` for the sub-envs to commit at this step."""
        model = self.model
        if model is None or self._obs is None or model.num_timesteps < model.learning_starts:
            return {}
        consult = [
            i
            for i, info in enumerate(self._infos)
            if "advice" in info
            and int(info.get("commitment_left", 0)) == 0
            and self.rng.random() < self.reuse_prob
        ]
        if not consult:
            return {}
        advice = np.stack([self._infos[i]["advice"] for i in consult])  # (n, K, A)
        valid = np.stack([self._infos[i]["advice_valid"] for i in consult])
        n, k, _ = advice.shape
        candidates = np.concatenate([advice, np.asarray(actions)[consult][:, None]], axis=1)
        scaled = model.policy.scale_action(candidates.reshape(n * (k + 1), -1))
        obs, _ = model.policy.obs_to_tensor(np.asarray(self._obs)[consult])
        repeated = obs.repeat_interleave(k + 1, dim=0)
        values = model.critic.q1_forward(
            repeated, torch.as_tensor(scaled, dtype=torch.float32, device=model.device)
        )
        values = values.reshape(n, k + 1).cpu().numpy()
        values[:, :k][~valid] = -np.inf
        best = values.argmax(axis=1)
        return {i: int(b) for i, b in zip(consult, best, strict=True) if b < k}
