"""The policy file: frozen TorchScript with a JSON sidecar, checked against this code on load.

`export_policy` writes a frozen TorchScript file with a JSON sidecar; `load_policy` checks the
sidecar against this code and names the file in every error.
"""

import json
from pathlib import Path
from typing import Callable, Dict, Optional, Tuple

import numpy as np
import torch
from torch import nn

from ccpp_planner.dqn.networks import EgocentricQNetwork, make_network, NumpyQNetwork, QEnsemble
from ccpp_planner.dqn.observation import ObservationSpec, SUPPORTED_VERSIONS
from ccpp_planner.game.grid import ACTIONS


class PolicyFileError(RuntimeError):
    """A policy file is missing, corrupt or does not match this code."""


def sidecar_path(model_path: Path) -> Path:
    """Return the JSON sidecar path of a TorchScript policy file."""
    return Path(model_path).with_suffix('.json')


def export_policy(network: nn.Module, spec: ObservationSpec, path: Path,
                  metadata: Optional[Dict] = None) -> Path:
    """Write `network` as frozen TorchScript to `path` and its JSON sidecar beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    network = network.eval()
    scripted = torch.jit.freeze(torch.jit.script(network))
    scripted.save(str(path))
    sidecar = {'format': 'ccpp-dqn-policy', 'observation': spec.to_json(),
               'actions': list(ACTIONS), 'members': policy_members_of(network),
               **(metadata or {})}
    sidecar_path(path).write_text(json.dumps(sidecar, indent=2, default=str))
    return path


def policy_members_of(network: nn.Module) -> int:
    """Return how many networks `network` averages: a `QEnsemble`'s members, else 1."""
    return len(network.members) if isinstance(network, QEnsemble) else 1


def policy_members(path: Path) -> int:
    """Return how many networks the policy file at `path` averages (its sidecar's 'members')."""
    return int(load_policy(path)[2].get('members', 1))


def load_policy(path: Path) -> Tuple[torch.jit.ScriptModule, ObservationSpec, Dict]:
    """Load a TorchScript policy and check its sidecar; raise PolicyFileError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise PolicyFileError(f'policy file {path} does not exist')
    sidecar_file = sidecar_path(path)
    try:
        sidecar = json.loads(sidecar_file.read_text())
    except (OSError, ValueError) as error:
        raise PolicyFileError(f'policy sidecar {sidecar_file} is missing or not JSON: {error}')
    if sidecar.get('format') != 'ccpp-dqn-policy':
        raise PolicyFileError(f'{sidecar_file} is not a ccpp DQN policy sidecar')
    if sidecar.get('actions') != list(ACTIONS):
        raise PolicyFileError(f'{sidecar_file}: action order {sidecar.get("actions")} != '
                              f'{list(ACTIONS)} of this code')
    try:
        spec = ObservationSpec(**sidecar['observation'])
    except (KeyError, TypeError) as error:
        raise PolicyFileError(f'{sidecar_file}: bad observation spec ({error})')
    readable = SUPPORTED_VERSIONS.get(spec.preset, ())
    if spec.version not in readable:
        raise PolicyFileError(f'{sidecar_file}: observation {spec.preset} v{spec.version} is not '
                              f'one this code builds (v{", v".join(map(str, readable))})')
    try:
        module = torch.jit.load(str(path), map_location='cpu').eval()
    except Exception as error:  # torch raises RuntimeError or its own internal errors
        raise PolicyFileError(f'policy file {path} is not a readable TorchScript file: {error}')
    planes = torch.zeros(1, spec.planes, spec.height, spec.width)
    features = torch.zeros(1, spec.features)
    try:
        with torch.no_grad():
            q = module(planes, features)
    except Exception as error:
        raise PolicyFileError(f'policy file {path} does not accept its observation: {error}')
    if tuple(q.shape) != (1, len(ACTIONS)):
        raise PolicyFileError(f'policy file {path} returns shape {tuple(q.shape)}, not (1, 4)')
    return module, spec, sidecar


def policy_weights(path: Path, network: nn.Module) -> Dict[str, torch.Tensor]:
    """Return the state dict of `network` that the frozen policy at `path` was exported from.

    Freezing folds the parameters into the graph as constants, so a shipped model can be trained
    further only by reading them back: each linear layer of the graph gives its weight and bias
    to the layer of `network` with that weight's shape (of an ensemble, member by member, in
    the order the graph runs them; `make_network(spec, policy_members(path))` builds the network
    to read into). Where two layers of a member share a shape, a parameter is left over, or the
    network rebuilt from them does not give the file's Q-values, PolicyFileError says so
    instead of guessing.
    """
    module, spec, _ = load_policy(path)
    members = list(network.members) if isinstance(network, QEnsemble) else [network]
    prefixes = [f'members.{i}.' for i in range(len(members))] if len(members) > 1 else ['']
    nodes = [node for node in module.graph.nodes() if node.kind() == 'aten::linear']
    per_member = len(nodes) // len(members)
    weights: Dict[str, torch.Tensor] = {}
    # An ensemble's graph runs its members in turn: each member's layers form one chunk.
    for index, (member, prefix) in enumerate(zip(members, prefixes)):
        layers: Dict[tuple, str] = {}
        for name, layer in member.named_modules():
            if isinstance(layer, nn.Linear):
                shape = tuple(layer.weight.shape)
                if shape in layers:
                    raise PolicyFileError(f'policy file {path}: layers {layers[shape]} and '
                                          f'{name} have the same shape {shape}')
                layers[shape] = name
        for node in nodes[index * per_member:(index + 1) * per_member]:
            weight, bias = (node.inputsAt(i).node() for i in (1, 2))
            if weight.kind() != 'prim::Constant' or bias.kind() != 'prim::Constant':
                raise PolicyFileError(f'policy file {path} is not frozen: no constant weights')
            weight_value: torch.Tensor = weight.output().toIValue()  # type: ignore[assignment]
            bias_value: torch.Tensor = bias.output().toIValue()  # type: ignore[assignment]
            shape = tuple(weight_value.shape)
            name = layers.get(shape)
            if name is None:
                raise PolicyFileError(f'policy file {path}: a layer of shape {shape} is not in '
                                      'the network')
            weights[f'{prefix}{name}.weight'] = weight_value.detach().clone()
            weights[f'{prefix}{name}.bias'] = bias_value.detach().clone()
    missing = set(network.state_dict()) - set(weights)
    if missing:
        raise PolicyFileError(f'policy file {path}: no weights for {sorted(missing)}')
    network.load_state_dict(weights)
    generator = torch.Generator().manual_seed(0)
    planes = torch.rand(8, spec.planes, spec.height, spec.width, generator=generator) * 255
    features = torch.rand(8, spec.features, generator=generator)
    with torch.no_grad():
        if not torch.allclose(network.eval()(planes, features), module(planes, features),
                              atol=1e-5):
            raise PolicyFileError(f'policy file {path}: the recovered weights do not give its '
                                  'Q-values')
    return weights


def decision_forward(path: Path) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Return the forward pass (planes, features) -> Q-values (n, 4) to decide with.

    A single ccpp perceptron runs in numpy (`NumpyQNetwork`: faster on a cold core); an ensemble,
    the thesis network or a file whose weights do not read back run as TorchScript. The numpy
    forward is checked against the file's own Q-values on random observations first.
    """
    module, spec, sidecar = load_policy(path)

    def scripted(planes: np.ndarray, features: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return module(torch.from_numpy(planes).float(), torch.from_numpy(features)).numpy()

    if spec.preset != 'ccpp' or int(sidecar.get('members', 1)) != 1:
        return scripted
    network = make_network(spec)
    try:
        policy_weights(path, network)
    except PolicyFileError:
        return scripted  # not the perceptron this code builds: TorchScript decides
    assert isinstance(network, EgocentricQNetwork)
    fast = NumpyQNetwork.from_network(network, spec)
    generator = np.random.default_rng(0)
    planes = generator.integers(0, 256, (8, spec.planes, spec.height, spec.width), dtype=np.uint8)
    features = generator.random((8, spec.features), dtype=np.float32)
    if not np.allclose(fast(planes, features), scripted(planes, features), atol=1e-4):
        raise PolicyFileError(f'policy file {path}: its numpy forward does not give its Q-values')
    return fast
