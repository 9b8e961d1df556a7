"""The policy registry: every policy name the node, the benchmark and training accept.

The table is explicit and complete, so an unknown name's error lists every policy. A factory is
imported only when its policy is built: the classical planners never load torch.
"""

from importlib import import_module
from typing import Dict, Tuple

from ccpp_planner.policies.base import Policy

_CLASSICAL = 'ccpp_planner.policies.classical'
_ROLLOUT = 'ccpp_planner.policies.rollout'
_DQN = 'ccpp_planner.policies.dqn'
_TIE_RULE = 'ccpp_planner.policies.tie_rule'
_TOUR = 'ccpp_planner.policies.tour'

# name -> (module, factory taking seed=... and the policy's options)
POLICIES: Dict[str, Tuple[str, str]] = {
    'random': (_CLASSICAL, 'RandomPolicy'),
    'spiral': (_CLASSICAL, 'OutwardSpiralPolicy'),
    'boustrophedon': (_CLASSICAL, 'naive_boustrophedon'),
    'spiral-bt': (_CLASSICAL, 'backtracking_spiral'),
    'boustrophedon-bt': (_CLASSICAL, 'backtracking_boustrophedon'),
    'greedy': (_CLASSICAL, 'GreedyFrontierPolicy'),
    'warnsdorff-bt': (_CLASSICAL, 'backtracking_warnsdorff'),
    'warnsdorff-rollout': (_ROLLOUT, 'warnsdorff_rollout'),
    'warnsdorff-ties': (_ROLLOUT, 'warnsdorff_ties'),
    'warnsdorff-learned': (_TIE_RULE, 'warnsdorff_learned'),
    'known-tour': (_TOUR, 'KnownTourPlanner'),
    'known-tour-ties': (_TOUR, 'known_tour_ties'),
    'dqn': (_DQN, 'dqn'),
    'dqn-thesis': (_DQN, 'dqn_thesis'),
    'dqn+safety': (_DQN, 'dqn_safety'),
    'dqn-rollout': (_ROLLOUT, 'dqn_rollout'),
}

CLASSICAL_POLICIES: Tuple[str, ...] = ('random', 'spiral', 'boustrophedon', 'spiral-bt',
                                       'boustrophedon-bt', 'greedy', 'warnsdorff-bt',
                                       'warnsdorff-rollout', 'warnsdorff-ties', 'known-tour',
                                       'known-tour-ties')
NETWORK_POLICIES: Tuple[str, ...] = ('dqn', 'dqn-thesis', 'dqn+safety', 'dqn-rollout')
# The planners with learned parameters: the networks, and warnsdorff-learned's tie rule.
LEARNED_POLICIES: Tuple[str, ...] = NETWORK_POLICIES + ('warnsdorff-learned',)


def takes_model(name: str) -> bool:
    """Return whether policy `name` accepts a `model=` option (the network's file)."""
    return name in NETWORK_POLICIES


def takes_rule(name: str) -> bool:
    """Return whether policy `name` accepts a `rule=` option (a tie rule file)."""
    return name == 'warnsdorff-learned'


def make_policy(name: str, seed: int = 0, **options) -> Policy:
    """Build the policy registered as `name`; raise KeyError listing every known name."""
    if name not in POLICIES:
        raise KeyError(f'unknown policy {name!r}; known: {", ".join(sorted(POLICIES))}')
    module, factory = POLICIES[name]
    policy = getattr(import_module(module), factory)(seed=seed, **options)
    policy.name = name
    return policy
