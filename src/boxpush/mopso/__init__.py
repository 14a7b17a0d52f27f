"""Coello, Pulido & Lechuga (2004) grid-based MOPSO as a vectorised, seeded pymoo algorithm.

``boxpush.mopso.MOPSO`` is the name every run config and conf/algorithm/mopso*.yaml give as
``_target_``. The package's parts:

- ``algorithm``: the MOPSO class as the paper describes it;
- ``dynamic``: DynamicMOPSO, the re-evaluating variant that ``MOPSO(reevaluate > 0)`` builds;
- ``kernels``: the pure, seeded array kernels (dominance, grid, leaders, truncation, moves,
  mutations, running means);
- ``compiled``, ``compiled_swarm``: the same arithmetic compiled with numba with the same
  random draws (repository update, pbest; leaders, flight, mutation, crowding archive);
- ``draws``: numpy's Generator draws made inside the compiled calls, on the generator's own
  bit stream;
- ``lazy``: the Populations pymoo reads (``opt``, ``pop``, ``off``, the result) built from
  the arrays when read;
- ``budget``: pymoo terminations read as generation and evaluation limits;
- ``pymoo_private``: the fast path on pymoo's private Individual layout (ArrayEvaluator),
  fenced in one module with the version check.
"""

from .algorithm import MOPSO
from .budget import max_evals_from_termination, max_iter_from_termination, swarm_generations
from .dynamic import DynamicMOPSO  # imported here so that MOPSO(reevaluate > 0) can build it
from .kernels import (
    coello_mutation,
    coello_velocity,
    constrained_dominates,
    dominance_matrix,
    grid_cells,
    hypercube_fitness,
    merge_nondominated,
    mutation_probability,
    nondominated_mask,
    pbest_replace_mask,
    polynomial_mutation,
    reevaluation_choice,
    repair_bounds,
    running_mean,
    select_leaders,
    smpso_velocity,
    total_violation,
    truncate_crowded,
    update_repository,
)
from .pymoo_private import ArrayEvaluator

# the public name, as every config's _target_ gives it (messages naming the class, pickles)
MOPSO.__module__ = DynamicMOPSO.__module__ = __name__

__all__ = [
    "MOPSO",
    "ArrayEvaluator",
    "DynamicMOPSO",
    "coello_mutation",
    "coello_velocity",
    "constrained_dominates",
    "dominance_matrix",
    "grid_cells",
    "hypercube_fitness",
    "max_evals_from_termination",
    "max_iter_from_termination",
    "merge_nondominated",
    "mutation_probability",
    "nondominated_mask",
    "pbest_replace_mask",
    "polynomial_mutation",
    "reevaluation_choice",
    "repair_bounds",
    "running_mean",
    "select_leaders",
    "smpso_velocity",
    "swarm_generations",
    "total_violation",
    "truncate_crowded",
    "update_repository",
]
