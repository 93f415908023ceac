"""Safe policy files: an SB3 policy that loads without unpickling anything.

An SB3 ``model.zip`` holds pickled objects that run code when loaded, so a leaderboard
cannot accept one from a stranger. ``softgrasp export-policy`` turns a trusted zip into a
directory of two files:

- ``policy.safetensors``: the policy's ``state_dict`` (safetensors: tensors only);
- ``policy.json``: :data:`FORMAT` and :data:`FORMAT_VERSION`, the ``algorithm`` (``ppo``,
  ``recurrent_ppo`` or ``sac``), the ``policy_class`` (an SB3 alias from :data:`POLICY_CLASSES`), the
  ``policy_kwargs`` the policy was built with (JSON; the activation, optimizer and
  features-extractor classes by name, from an allow-list), the ``observation_space`` and ``action_space`` as JSON
  (:func:`space_to_json`), the run's observation wrappers (``observation``), ``env_id``,
  ``name``, ``weights_sha256`` and provenance (``source``: the zip's sha256; ``run``: its
  ``run.json``; ``versions``).

:func:`load_safe_policy` reads the JSON, rebuilds the policy class from the allow-list in
code, checks the weights' sha256, refuses non-finite weights and loads the tensors with
strict key and shape matching. Every problem is a ``ValueError`` naming it.
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib
import warnings
from typing import Any

import gymnasium as gym
import numpy as np

FORMAT = "softgrasp-policy"
FORMAT_VERSION = 1
WEIGHTS = "policy.safetensors"
CONFIG = "policy.json"
#: algorithm -> the SB3 policy aliases a safe policy may name
POLICY_CLASSES = {"ppo": ("MlpPolicy", "MultiInputPolicy"), "recurrent_ppo": ("MlpLstmPolicy", "MultiInputLstmPolicy"),
                  "sac": ("MlpPolicy", "MultiInputPolicy")}
_REQUIRED = ("format", "format_version", "algorithm", "policy_class", "policy_kwargs", "observation_space",
             "action_space", "observation", "env_id", "name", "weights_sha256")  # fmt: skip


def _class_arguments() -> dict[str, dict[str, type]]:
    """Constructor arguments that take a class -> the classes allowed, by name."""
    import torch
    from stable_baselines3.common import torch_layers

    return {
        "activation_fn": {f"torch.nn.{n}": getattr(torch.nn, n) for n in ("Tanh", "ReLU", "ELU", "LeakyReLU", "GELU", "SiLU")},
        "optimizer_class": {f"torch.optim.{n}": getattr(torch.optim, n) for n in ("Adam", "AdamW", "RMSprop", "SGD")},
        "features_extractor_class": {
            f"stable_baselines3.common.torch_layers.{n}": getattr(torch_layers, n)
            for n in ("CombinedExtractor", "FlattenExtractor", "NatureCNN")
        },
    }



# -- spaces as JSON -----------------------------------------------------------------------
def _bound_to_json(values: np.ndarray) -> Any:
    """A Box bound: one number when uniform, else nested lists; infinities as strings."""
    def number(x: float) -> Any:
        if math.isnan(x):
            raise ValueError("a Box bound is NaN")
        return float(x) if math.isfinite(x) else ("inf" if x > 0 else "-inf")

    flat = values.astype(np.float64).ravel()
    if flat.size and np.all(flat == flat[0]):
        return number(flat[0])
    return np.vectorize(number, otypes=[object])(values.astype(np.float64)).tolist()


def _bound_from_json(value: Any, shape: tuple[int, ...], dtype: np.dtype, where: str) -> np.ndarray:
    def number(x: Any) -> float:
        if x in ("inf", "-inf"):
            return float(x)
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            raise ValueError(f"{where}: a Box bound must be a number, 'inf' or '-inf', got {x!r}")
        return float(x)

    try:
        array = np.vectorize(number, otypes=[np.float64])(np.array(value, dtype=object))
        return np.broadcast_to(array, shape).astype(dtype)
    except ValueError as error:
        raise ValueError(f"{where}: Box bound does not fit the shape {shape}: {error}") from error


def space_to_json(space: gym.Space) -> dict[str, Any]:
    """A Box, Discrete, MultiDiscrete, MultiBinary or Dict space as JSON data."""
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        return {"type": "Box", "shape": list(space.shape), "dtype": space.dtype.name,
                "low": _bound_to_json(space.low), "high": _bound_to_json(space.high)}
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist(), "start": space.start.tolist()}
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": np.asarray(space.n).tolist()}
    if isinstance(space, spaces.Dict):
        return {"type": "Dict", "spaces": [[key, space_to_json(sub)] for key, sub in space.spaces.items()]}
    raise ValueError(f"cannot export a {type(space).__name__} space; expected Box, Discrete, MultiDiscrete, MultiBinary or Dict")


def space_from_json(data: Any, where: str = "space") -> gym.Space:
    """The space :func:`space_to_json` wrote."""
    from gymnasium import spaces

    kind = data.get("type") if isinstance(data, dict) else None
    try:
        if kind == "Box":
            shape, dtype = tuple(int(n) for n in data["shape"]), np.dtype(data["dtype"])
            if dtype.kind not in "fiu":
                raise ValueError(f"dtype {dtype} is not numeric")
            return spaces.Box(_bound_from_json(data["low"], shape, dtype, where),
                              _bound_from_json(data["high"], shape, dtype, where), shape, dtype)
        if kind == "Discrete":
            return spaces.Discrete(int(data["n"]), start=int(data["start"]))
        if kind == "MultiDiscrete":
            return spaces.MultiDiscrete(np.array(data["nvec"], dtype=np.int64), start=np.array(data["start"], dtype=np.int64))
        if kind == "MultiBinary":
            return spaces.MultiBinary(data["n"])
        if kind == "Dict":
            return spaces.Dict([(str(key), space_from_json(sub, f"{where}[{key!r}]")) for key, sub in data["spaces"]])
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{where}: bad {kind} space {data!r}: {error}") from error
    raise ValueError(f"{where}: expected a Box, Discrete, MultiDiscrete, MultiBinary or Dict space, got {data!r}")


# -- policy kwargs as JSON ----------------------------------------------------------------
def _check_json(value: Any, where: str) -> Any:
    """``value`` as plain JSON data (tuples -> lists), or a ValueError naming it."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{where} is {value}; expected a finite number")
        return value
    if isinstance(value, (list, tuple)):
        return [_check_json(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {k: _check_json(v, f"{where}[{k!r}]") for k, v in value.items()}
    raise ValueError(f"{where} is a {type(value).__name__} ({value!r}); a safe policy holds JSON data only")


def kwargs_to_json(params: dict[str, Any]) -> dict[str, Any]:
    """The policy's constructor arguments, less the spaces and the schedule, as JSON."""
    allowed = _class_arguments()
    out = {}
    for key, value in params.items():
        if key in ("observation_space", "action_space", "lr_schedule"):
            continue
        if key in allowed:
            names = {cls: name for name, cls in allowed[key].items()}
            if value not in names:
                raise ValueError(f"policy argument {key}={value!r} is not one of the exportable {sorted(allowed[key])}")
            out[key] = names[value]
        else:
            out[key] = _check_json(value, f"policy argument {key!r}")
    return out


def constructor_parameters(policy: Any) -> dict[str, Any]:
    """The arguments that rebuild ``policy``: SB3's ``_get_constructor_parameters``, plus the
    LSTM's for sb3-contrib's recurrent policies, which leave them out (read from the policy)."""
    params = policy._get_constructor_parameters()
    lstm = getattr(policy, "lstm_actor", None)
    if lstm is not None:
        params.update(lstm_hidden_size=lstm.hidden_size, n_lstm_layers=lstm.num_layers, shared_lstm=policy.shared_lstm,
                      enable_critic_lstm=policy.enable_critic_lstm, lstm_kwargs=dict(policy.lstm_kwargs))
    return params


def kwargs_from_json(data: Any) -> dict[str, Any]:
    allowed = _class_arguments()
    if not isinstance(data, dict):
        raise ValueError(f"{CONFIG}: policy_kwargs must be an object, got {data!r}")
    out = {}
    for key, value in data.items():
        if key in allowed:
            if value not in allowed[key]:
                raise ValueError(f"{CONFIG}: policy_kwargs[{key!r}] = {value!r} is not one of {sorted(allowed[key])}")
            out[key] = allowed[key][value]
        else:
            out[key] = _check_json(value, f"{CONFIG}: policy_kwargs[{key!r}]")
    return out


# -- export and load ----------------------------------------------------------------------
def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def policy_classes(algorithm: str) -> dict[str, type]:
    """The allowed SB3 policy classes of ``algorithm``, by alias."""
    from softgrasp_gym.agents.training import algorithms

    if algorithm not in POLICY_CLASSES:
        raise ValueError(f"{CONFIG}: unknown algorithm {algorithm!r}; expected one of {sorted(POLICY_CLASSES)}")
    aliases = algorithms()[algorithm].policy_aliases
    return {name: aliases[name] for name in POLICY_CLASSES[algorithm]}


def unpickle_warning(path: str | pathlib.Path) -> None:
    warnings.warn(
        f"loading {path} unpickles code from it (an SB3 .zip): run only files you trust; "
        "`softgrasp export-policy` writes a format that loads without unpickling",
        UserWarning,
        stacklevel=3,
    )


def export_policy(model: str | pathlib.Path, out: str | pathlib.Path, *, trust_pickle: bool = False) -> pathlib.Path:
    """Write the safe policy directory ``out`` from a ``softgrasp train`` run's ``model.zip``.

    Reading the zip unpickles it, so ``trust_pickle=True`` is required. The export is loaded
    back and compared with the zip's tensors before ``out`` appears (written atomically).

    Raises:
        ValueError: no ``trust_pickle``, a missing zip or ``run.json``, an ``out`` that is
            not an empty or new folder, or a policy with a class or argument outside the
            allow-lists.
    """
    from safetensors.torch import save

    from softgrasp_gym.agents.training import algorithms, versions
    from softgrasp_gym.io import atomic_directory, check_writable
    from softgrasp_gym.predictor.checkpoint import check_finite

    model = pathlib.Path(model)
    if not trust_pickle:
        raise ValueError(f"exporting reads {model}, an SB3 .zip whose pickled objects run code when loaded; "
                         "pass --trust-pickle (trust_pickle=True) if you trust this file")
    run = read_run(model)
    out = check_writable(out, directory=True)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"--out {out} already exists and is not empty")
    unpickle_warning(model)
    sb3 = algorithms()[run["algo"]].load(model, device="cpu")
    policy = sb3.policy
    aliases = {cls: name for name, cls in policy_classes(run["algo"]).items()}
    if type(policy) not in aliases:
        raise ValueError(f"{model}: policy class {type(policy).__name__} is not one of {sorted(aliases.values())}")
    tensors = {k: v.detach().to("cpu").clone().contiguous() for k, v in policy.state_dict().items()}
    check_finite(tensors, f"{model} policy")
    data = save(tensors, metadata={"format": "pt"})
    config = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "algorithm": run["algo"],
        "policy_class": aliases[type(policy)],
        "policy_kwargs": kwargs_to_json(constructor_parameters(policy)),
        "observation_space": space_to_json(policy.observation_space),
        "action_space": space_to_json(policy.action_space),
        "observation": run["observation"],
        "env_id": run["env_id"],
        "name": model.parent.name,
        "weights_sha256": _sha256(data),
        "source": {"file": model.name, "sha256": _sha256(model.read_bytes())},
        "run": run,
        "versions": versions(),
    }
    with atomic_directory(out) as tmp:
        (tmp / WEIGHTS).write_bytes(data)
        (tmp / CONFIG).write_text(json.dumps(config, indent=2, sort_keys=True) + "\n")
        rebuilt, _ = load_safe_policy(tmp)
        state = rebuilt.state_dict()
        if not all(np.array_equal(state[k].numpy(), v.numpy()) for k, v in tensors.items()):
            raise ValueError(f"{model}: the exported policy does not reproduce the zip's tensors")
    return out


def read_run(model: pathlib.Path) -> dict[str, Any]:
    """The ``run.json`` beside a ``softgrasp train`` model (JSON only: nothing unpickled)."""
    if model.suffix != ".zip" or not model.is_file():
        raise ValueError(f"policy file {str(model)!r} does not exist (a model.zip written by softgrasp train is expected)")
    run_file = model.parent / "run.json"
    if not run_file.is_file():
        raise ValueError(f"{model}: no run.json beside it (a model written by softgrasp train is expected)")
    run = json.loads(run_file.read_text())
    if run.get("algo") not in POLICY_CLASSES:
        raise ValueError(f"{run_file}: algo {run.get('algo')!r} is not one of {sorted(POLICY_CLASSES)}")
    return run


def is_safe_policy(path: str | pathlib.Path) -> bool:
    return (pathlib.Path(path) / CONFIG).is_file()


def load_safe_policy(directory: str | pathlib.Path) -> tuple[Any, dict[str, Any]]:
    """The SB3 policy (in eval mode, on the CPU) and the ``policy.json`` of a safe policy directory.

    Raises:
        ValueError: a missing or malformed file, a format, algorithm, policy class or
            argument outside the allow-lists, a sha256 mismatch, non-finite weights, or
            tensors whose keys or shapes do not match the rebuilt policy.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load
    from stable_baselines3.common.utils import ConstantSchedule

    from softgrasp_gym.predictor.checkpoint import check_finite

    directory = pathlib.Path(directory)
    for name in (CONFIG, WEIGHTS):
        if not (directory / name).is_file():
            raise ValueError(f"safe policy {directory} is missing {name}; expected {CONFIG} and {WEIGHTS}")
    try:
        config = json.loads((directory / CONFIG).read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{directory / CONFIG} is not valid JSON: {error}") from error
    if not isinstance(config, dict):
        raise ValueError(f"{directory / CONFIG} must hold a JSON object")
    missing = [key for key in _REQUIRED if key not in config]
    if missing:
        raise ValueError(f"{directory / CONFIG} is missing {missing}")
    if (config["format"], config["format_version"]) != (FORMAT, FORMAT_VERSION):
        raise ValueError(f"{directory / CONFIG}: format {config['format']!r} v{config['format_version']!r} "
                         f"is not {FORMAT!r} v{FORMAT_VERSION}")
    classes = policy_classes(config["algorithm"])
    if config["policy_class"] not in classes:
        raise ValueError(f"{directory / CONFIG}: policy_class {config['policy_class']!r} is not one of {sorted(classes)}")
    data = (directory / WEIGHTS).read_bytes()
    if _sha256(data) != config["weights_sha256"]:
        raise ValueError(f"{directory / WEIGHTS} sha256 {_sha256(data)} is not the {config['weights_sha256']!r} "
                         f"of {CONFIG}: the weights file is truncated or was modified")
    try:
        tensors = load(data)
    except (SafetensorError, ValueError, RuntimeError, OSError) as error:
        raise ValueError(f"{directory / WEIGHTS} is not a valid safetensors file: {error}") from error
    check_finite(tensors, str(directory / WEIGHTS))
    policy = classes[config["policy_class"]](
        observation_space=space_from_json(config["observation_space"], "observation_space"),
        action_space=space_from_json(config["action_space"], "action_space"),
        lr_schedule=ConstantSchedule(0.0),  # the optimizer is never used
        **kwargs_from_json(config["policy_kwargs"]),
    )
    expected = policy.state_dict()
    missing, unexpected = sorted(set(expected) - set(tensors)), sorted(set(tensors) - set(expected))
    wrong = [f"{k}: expected {tuple(v.shape)} {v.dtype}, got {tuple(tensors[k].shape)} {tensors[k].dtype}"
             for k, v in expected.items() if k in tensors and (tensors[k].shape != v.shape or tensors[k].dtype != v.dtype)]
    if missing or unexpected or wrong:
        raise ValueError(f"{directory / WEIGHTS} does not match {config['algorithm']} {config['policy_class']}: "
                         f"missing {missing}, unexpected {unexpected}, mismatched {wrong}")
    policy.load_state_dict(tensors, strict=True)
    policy.set_training_mode(False)
    return policy, config
