"""Training hyper-parameters from ``agents/hyperparams/<algo>.yml``, keyed by env id.

rl-baselines3-zoo's layout, parsed with ``yaml.safe_load`` into frozen, typed dataclasses:
an unknown algorithm, env id or key, or a value of the wrong type is a ``ValueError``
naming it. Nothing in the files is evaluated as code (activations are names).
"""

from __future__ import annotations

import dataclasses
import pathlib
import typing
from typing import Any

HYPERPARAMS_DIR = pathlib.Path(__file__).parent / "hyperparams"
ACTIVATIONS = ("tanh", "relu")
VEC_ENVS = ("dummy", "subproc")


@dataclasses.dataclass(frozen=True)
class _Common:
    policy: str = "MultiInputPolicy"
    n_envs: int = 1
    n_timesteps: int = 100_000
    imu_window: typing.Optional[int] = None  # observe the last k IMU samples (IMUWindow)
    learning_rate: float = 3e-4
    batch_size: int = 64
    gamma: float = 0.99
    net_arch: tuple[int, ...] = (64, 64)
    activation: str = "tanh"
    #: train on the task's reward terms reweighted (:class:`~softgrasp_gym.wrappers.RewardWeights`)
    reward_weights: typing.Optional[dict] = None
    #: generalised state-dependent exploration (SB3's gSDE): noise that stays correlated over
    #: ``sde_sample_freq`` steps (-1: a rollout) instead of white noise at 70 Hz
    use_sde: bool = False
    sde_sample_freq: int = -1
    #: the training envs' SB3 vector env: ``dummy`` (all in this process) or ``subproc`` (a
    #: process each, ``SubprocVecEnv``); the same seeds give the same model either way
    vec_env: str = "dummy"

    def __post_init__(self) -> None:
        for name in ("n_envs", "n_timesteps", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"hyper-parameter {name} must be >= 1, got {getattr(self, name)}")
        if self.imu_window is not None and self.imu_window < 1:
            raise ValueError(f"hyper-parameter imu_window must be >= 1 or null, got {self.imu_window}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"hyper-parameter activation must be one of {ACTIVATIONS}, got {self.activation!r}")
        if not self.net_arch or any(width < 1 for width in self.net_arch):
            raise ValueError(f"hyper-parameter net_arch must be a non-empty list of widths >= 1, got {self.net_arch}")
        if self.reward_weights is not None:
            from softgrasp_gym.wrappers.reward_weights import check_reward_weights

            object.__setattr__(self, "reward_weights", check_reward_weights(self.reward_weights))
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"hyper-parameter vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if self.sde_sample_freq < -1 or self.sde_sample_freq == 0:
            raise ValueError(f"hyper-parameter sde_sample_freq must be -1 or >= 1, got {self.sde_sample_freq}")

    #: fields that configure the run rather than the SB3 algorithm's constructor
    _RUN_FIELDS = ("policy", "n_envs", "n_timesteps", "imu_window", "net_arch", "activation", "reward_weights", "vec_env")
    #: fields passed to the policy's constructor as they are (``policy_kwargs``)
    _POLICY_FIELDS: typing.ClassVar[tuple[str, ...]] = ()

    def algorithm_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of the SB3 algorithm (``policy_kwargs`` built from names)."""
        import torch

        skip = self._RUN_FIELDS + self._POLICY_FIELDS
        kwargs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[self.activation]
        policy_kwargs: dict[str, Any] = {"net_arch": list(self.net_arch), "activation_fn": activation}
        policy_kwargs.update({name: getattr(self, name) for name in self._POLICY_FIELDS})
        kwargs["policy_kwargs"] = policy_kwargs
        return kwargs


@dataclasses.dataclass(frozen=True)
class PPOHyperparams(_Common):
    n_steps: int = 2048
    n_epochs: int = 10
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    log_std_init: float = 0.0

    _POLICY_FIELDS = ("log_std_init",)


@dataclasses.dataclass(frozen=True)
class RecurrentPPOHyperparams(PPOHyperparams):
    """sb3-contrib's ``RecurrentPPO``: PPO whose actor and critic each read an LSTM's state
    (memory instead of, or beside, the ``imu_window`` frame stack)."""

    policy: str = "MultiInputLstmPolicy"
    lstm_hidden_size: int = 64
    n_lstm_layers: int = 1
    #: one LSTM for actor and critic (``shared_lstm``), or a critic LSTM of its own
    #: (``enable_critic_lstm``), or neither (the critic reads the features alone); not both
    shared_lstm: bool = False
    enable_critic_lstm: bool = True

    _POLICY_FIELDS = ("log_std_init", "lstm_hidden_size", "n_lstm_layers", "shared_lstm", "enable_critic_lstm")

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("lstm_hidden_size", "n_lstm_layers"):
            if getattr(self, name) < 1:
                raise ValueError(f"hyper-parameter {name} must be >= 1, got {getattr(self, name)}")
        if self.shared_lstm and self.enable_critic_lstm:
            raise ValueError("hyper-parameters shared_lstm and enable_critic_lstm are both true; "
                             "the critic either shares the actor's LSTM or has its own: set one false")


@dataclasses.dataclass(frozen=True)
class SACHyperparams(_Common):
    buffer_size: int = 1_000_000
    learning_starts: int = 100
    tau: float = 0.005
    train_freq: int = 1
    gradient_steps: int = 1
    ent_coef: typing.Union[str, float] = "auto"


HYPERPARAMS: dict[str, type[_Common]] = {"ppo": PPOHyperparams, "recurrent_ppo": RecurrentPPOHyperparams,
                                         "sac": SACHyperparams}


def _typed(key: str, value: Any, hint: Any) -> Any:
    """``value`` checked against a field's type hint (ints are accepted as floats)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:
        for option in args:
            try:
                return _typed(key, value, option)
            except ValueError:
                continue
        raise ValueError(f"hyper-parameter {key}: {value!r} is not a {hint}")
    if hint is type(None):
        if value is None:
            return None
    elif origin is tuple:
        if isinstance(value, list):
            return tuple(_typed(f"{key}[{i}]", v, args[0]) for i, v in enumerate(value))
    elif hint is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif hint is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
    elif hint is bool:
        if isinstance(value, bool):
            return value
    elif isinstance(value, hint):
        return value
    raise ValueError(f"hyper-parameter {key}: {value!r} is not a {getattr(hint, '__name__', hint)}")


def parse(algo: str, entries: Any, where: str = "hyper-parameters") -> _Common:
    """Typed hyper-parameters of ``algo`` from one env id's mapping."""
    cls = HYPERPARAMS[algo]
    if not isinstance(entries, dict):
        raise ValueError(f"{where}: expected a mapping of hyper-parameters, got {entries!r}")
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(entries) - set(known))
    if unknown:
        raise ValueError(f"{where}: unknown hyper-parameter(s) {unknown} for {algo}; expected any of {sorted(known)}")
    return cls(**{key: _typed(key, value, hints[key]) for key, value in entries.items()})


def load_hyperparams(algo: str, env_id: str, path: str | pathlib.Path | None = None) -> _Common:
    """The hyper-parameters of ``algo`` for ``env_id`` (default file: ``hyperparams/<algo>.yml``)."""
    import yaml

    if algo not in HYPERPARAMS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {sorted(HYPERPARAMS)}")
    path = pathlib.Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    with open(path) as handle:
        table = yaml.safe_load(handle)
    if not isinstance(table, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to hyper-parameters")
    if env_id not in table:
        raise ValueError(f"{path}: no hyper-parameters for env id {env_id!r}; it has {sorted(table)}")
    return parse(algo, table[env_id], f"{path} [{env_id}]")
