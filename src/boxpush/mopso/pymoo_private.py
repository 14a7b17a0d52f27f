"""MOPSO's fast path: everything that relies on pymoo's PRIVATE Individual layout, fenced here.

``ArrayEvaluator`` (MOPSO's default evaluator) and ``new_population`` build and fill pymoo
Individuals by their attribute dicts instead of through ``Population.new``/``set``/``get``,
which cost more than the box-pushing problem itself at pop_size 100. That layout is not
pymoo's public interface: it is used only on the pymoo versions it was tested on,
``TESTED_FROM <= version < TESTED_BELOW`` (pyproject.toml pins the same range; checked in
``version_tested``, the one version check), and tests/test_pymoo_layout.py fails naming
what moved (``layout_problems``) when a pymoo release changes it. On any other version MOPSO
evaluates through pymoo's public ``Evaluator`` (the same results, slower) and says so once.
"""

from __future__ import annotations

import importlib.metadata
import inspect
import re
import warnings

import numpy as np
from pymoo.core.evaluator import Evaluator
from pymoo.core.individual import Individual, calc_cv
from pymoo.core.population import Population
from pymoo.core.problem import Problem

from .compiled import total_violation as compiled_violation
from .kernels import total_violation

TESTED_FROM = (0, 6, 2)  # pyproject.toml: pymoo>=0.6.2,<0.7
TESTED_BELOW = (0, 7)


def _installed_pymoo() -> str:
    try:
        return importlib.metadata.version("pymoo")
    except importlib.metadata.PackageNotFoundError:  # e.g. a source tree on the path
        import pymoo

        return str(getattr(pymoo, "__version__", "0"))


PYMOO_VERSION = _installed_pymoo()


def version_tested(version: str) -> bool:
    """Whether a pymoo version string is in the tested range [TESTED_FROM, TESTED_BELOW)."""
    match = re.match(r"(\d+)\.(\d+)(?:\.(\d+))?", version)
    if match is None:
        return False
    got = tuple(int(g or 0) for g in match.groups())
    return TESTED_FROM <= got < TESTED_BELOW


FAST = version_tested(PYMOO_VERSION)
if not FAST:
    warnings.warn(f"pymoo {PYMOO_VERSION} is outside the range boxpush's MOPSO fast path was "
                  f"tested on ({'.'.join(map(str, TESTED_FROM))} to below "
                  f"{'.'.join(map(str, TESTED_BELOW))}): MOPSO evaluates through pymoo's "
                  "public Evaluator (the same results, slower)", stacklevel=2)

_TEMPLATE = Individual()
# attributes a fresh Individual holds as empty arrays (so an empty (n, 0) result needs no copy)
_EMPTY_BY_DEFAULT = {k for k in ("F", "G", "H") if np.size(getattr(_TEMPLATE, k, None)) == 0}


def _plain_cv_eps() -> tuple[float, float] | None:
    """(eps_ieq, eps_eq) of pymoo's default CV config if it is the plain sum form that
    ``total_violation`` reproduces, else None."""
    try:
        cfg = _TEMPLATE.config
        plain = all(cfg[k]["scale"] is None and cfg[k]["pow"] is None
                    and cfg[k]["func"] is np.sum for k in ("cv_ieq", "cv_eq"))
        return (cfg["cv_ieq"]["eps"], cfg["cv_eq"]["eps"]) if plain else None
    except (AttributeError, KeyError, TypeError):
        return None


PLAIN_CV_EPS = _plain_cv_eps()
# an Individual is feasible when CV <= this (Individual.FEAS)
CV_EPS = float(_TEMPLATE.config.get("cv_eps", 0.0)) if isinstance(
    getattr(_TEMPLATE, "config", None), dict) else 0.0
# properties whose setter only stores the value in "_" + name (EvaluatedBatch sets those
# attributes directly; layout_problems compares the result with pymoo's public path)
_PLAIN_ATTRS = frozenset(k for k in ("X", "F", "G", "H", "CV")
                         if "_" + k in vars(_TEMPLATE) and isinstance(getattr(Individual, k,
                                                                              None), property))
# containers that must be fresh per Individual; the constraint config is shared read-only
_FRESH = tuple(
    (k, type(v))
    for k, v in vars(_TEMPLATE).items()
    if isinstance(v, dict | set | list) and k != "config"
)


_FRESH_OTHER = tuple((k, kind) for k, kind in _FRESH if k not in ("evaluated", "data"))


def default_evaluator() -> Evaluator:
    """MOPSO's default: the ArrayEvaluator on a tested pymoo, else pymoo's own."""
    return ArrayEvaluator() if FAST else Evaluator()


def pymoo_violation(G: np.ndarray, H: np.ndarray) -> np.ndarray:
    """pymoo's total constraint violation under its default config. G: (n, p), H: (n, q) ->
    CV (n,): vectorised when that config is the plain sum form, else pymoo's per row."""
    if PLAIN_CV_EPS is not None:
        if G.shape[1] <= 2 and H.shape[1] <= 2:  # the compiled loop, the same sums
            return compiled_violation(np.ascontiguousarray(G, dtype=float),
                                      np.ascontiguousarray(H, dtype=float), *PLAIN_CV_EPS)
        return total_violation(G, H, *PLAIN_CV_EPS)
    return np.array([calc_cv(G=g, H=h, config=_TEMPLATE.config)
                     for g, h in zip(G, H, strict=True)])


class ArrayEvaluator(Evaluator):
    """pymoo's Evaluator with the per-individual bookkeeping trimmed (MOPSO's default).

    Same contract (skips evaluated individuals, counts n_eval, calls the problem once on the
    stacked X, stores F/G/H per individual, marks them evaluated, runs the callback), but
    assigns the rows directly instead of through Population.set/get, which dominate
    pymoo's per-generation cost at pop_size 100. Pass ``evaluator=Evaluator()`` to use pymoo's.
    """

    def eval(
        self,
        problem: Problem,
        pop,
        skip_already_evaluated: bool | None = None,
        evaluate_values_of: list | None = None,
        count_evals: bool = True,
        **kwargs,
    ):
        # pymoo's Evaluator.eval with a set-based "already evaluated" test
        values = self.evaluate_values_of if evaluate_values_of is None else evaluate_values_of
        skip = skip_already_evaluated
        if skip is None:
            skip = self.skip_already_evaluated
        single = isinstance(pop, Individual)
        if single:
            pop = Population.create(pop)
        if skip:
            I = [i for i, ind in enumerate(pop) if not ind.evaluated.issuperset(values)]
        else:
            I = list(range(len(pop)))
        if I:
            self._eval(problem, pop if len(I) == len(pop) else pop[I], values, **kwargs)
        if count_evals:
            self.n_eval += len(I)
        if self.callback:
            self.callback(pop)
        return pop[0] if single else pop

    def _eval(self, problem: Problem, pop: Population, evaluate_values_of: list, **kwargs):
        X = np.array([ind.X for ind in pop])
        out = problem.evaluate(
            X, return_values_of=evaluate_values_of, return_as_dictionary=True, **kwargs
        )
        keys = set(out)
        for key, val in out.items():
            if val is None:
                continue
            val = np.array(val)  # own the data: rows below are views into this small array
            if val.ndim == 2 and val.shape[1] == 0 and key in _EMPTY_BY_DEFAULT:
                continue  # e.g. G of an unconstrained problem: a fresh Individual has it already
            for ind, v in zip(pop, val, strict=True):
                setattr(ind, key, v)
        for ind in pop:
            ind.evaluated.update(keys)


    def evaluate_batch(self, problem: Problem, X: np.ndarray, n_gen: int, constrained: bool,
                       **kwargs) -> EvaluatedBatch:
        """Evaluate the stacked positions X (n, d) without building Individuals first.

        The same problem call as ``eval`` on ``new_population(X)`` (one ``problem.evaluate``
        on the stacked X with ``evaluate_values_of``), counts n_eval, and runs the callback
        on the batch's Population (built only then). Returns the batch as arrays; its
        Individuals are built on demand (``EvaluatedBatch.individuals``), laid out as
        ``eval`` and pymoo's ``infill`` would have left them (generation ``n_gen``).
        """
        X = np.array(X, dtype=float)  # own copy: the Individuals' X rows are views into it
        if plain_evaluate(problem) and X.ndim == 2 and X.shape[1] == problem.n_var:
            out = evaluate_plain(problem, X, self.evaluate_values_of, **kwargs)
        else:
            out = problem.evaluate(X, return_values_of=self.evaluate_values_of,
                                   return_as_dictionary=True, **kwargs)
        batch = EvaluatedBatch(X, out, n_gen, constrained)
        self.n_eval += len(X)
        if self.callback:
            self.callback(batch.population())
        return batch


_STOCK = ("evaluate", "do", "_evaluate_vectorized", "_format_dict")


def plain_evaluate(problem: Problem) -> bool:
    """Whether ``problem.evaluate`` on a 2-d X is pymoo's bookkeeping around one
    ``problem._evaluate`` call and nothing else: pymoo's own evaluate, do,
    _evaluate_vectorized and _format_dict, vectorised, no callback, no NaN replacement."""
    cls = type(problem)
    return (all(getattr(cls, name, None) is getattr(Problem, name) for name in _STOCK)
            and not problem.elementwise and problem.callback is None
            and problem.replace_nan_values_by is None)


def evaluate_plain(problem: Problem, X: np.ndarray, values: list, **kwargs) -> dict:
    """``problem.evaluate(X, return_values_of=values, return_as_dictionary=True, **kwargs)``
    for a ``plain_evaluate`` problem and X (n, n_var), without its bookkeeping: the same
    ``_evaluate`` call (kwargs only if the problem requires them), pymoo's reshapes and
    defaults (_format_dict: F (n, n_obj), G (n, n_ieq), H (n, n_eq); a value not set is
    inf) and each value as a fresh float64 array (evaluate's ``np.array(v).astype``)."""
    n = len(X)
    out = dict.fromkeys(values)
    problem._evaluate(X, out, **(kwargs if problem.requires_kwargs else {}))
    shape = {"F": (n, problem.n_obj), "G": (n, problem.n_ieq_constr),
             "H": (n, problem.n_eq_constr), "dF": (n, problem.n_obj, problem.n_var),
             "dG": (n, problem.n_ieq_constr, problem.n_var),
             "dH": (n, problem.n_eq_constr, problem.n_var)}
    ret = {}
    for name, v in out.items():
        if v is None:
            continue
        if name in shape:
            if isinstance(v, list):
                v = np.column_stack(v)
            try:
                v = v.reshape(shape[name])
            except Exception as e:  # pymoo's message
                raise Exception(f"Problem Error: {name} can not be set, expected shape "
                                f"{shape[name]} but provided {v.shape}", e) from e
        ret[name] = v
    for name in values:
        if name not in ret:
            ret[name] = np.full(shape.get(name, n), np.inf)
    for name, v in ret.items():
        v = np.asarray(v)
        try:
            ret[name] = v.astype(np.float64)  # a copy: the caller owns it
        except Exception:  # noqa: BLE001 - pymoo keeps what does not convert
            ret[name] = np.array(v)
    return ret


class EvaluatedBatch:
    """One evaluated batch held as arrays; its pymoo Individuals are built once, on demand.

    ``X`` (n, d), ``F`` (n, m), ``G`` (n, p), ``H`` (n, q) and the total violation ``CV``
    (n,) (zeros when unconstrained; pymoo's default violation on the stacked G, H, or the
    problem's own CV). An Individual built by ``individuals`` has the attributes an
    Individual of ``new_population(X)`` has after ``ArrayEvaluator.eval`` and pymoo's
    ``infill`` (``data`` n_gen and n_iter) and, when constrained, its CV set: what MOPSO's
    population path leaves on its infills.
    """

    def __init__(self, X: np.ndarray, out: dict, n_gen: int, constrained: bool) -> None:
        n = len(X)
        self.X, self.n_gen, self.constrained = X, int(n_gen), constrained
        self._keys = set(out)
        # the values ArrayEvaluator.eval would assign; problem.evaluate returns fresh
        # arrays (astype), which the batch owns
        self._values = values = {k: v for k, v in out.items() if v is not None}
        self.F = np.asarray(values["F"], dtype=float)
        self._inds = None  # the Individuals, an object array once one is asked for
        if not constrained:
            self.G = self.H = np.zeros((n, 0))
            self.CV = np.zeros(n)
            self._cv_rows = None  # pymoo computes an unconstrained CV lazily, as before
            return
        G, H = values.get("G"), values.get("H")
        self.G = np.zeros((n, 0)) if G is None else np.asarray(G, dtype=float).reshape(n, -1)
        self.H = np.zeros((n, 0)) if H is None else np.asarray(H, dtype=float).reshape(n, -1)
        if "CV" in values:  # the problem gave its own violation: pymoo reads it
            self._cv_rows = np.asarray(values["CV"]).reshape(n, -1)
            self.CV = np.asarray(self._cv_rows[:, 0], dtype=float)
        else:
            self.CV = pymoo_violation(self.G, self.H)
            self._cv_rows = self.CV[:, None]

    def __len__(self) -> int:
        return len(self.X)

    def individuals(self, rows: np.ndarray) -> np.ndarray:
        """The Individuals of the given rows (int array), built on first request -> object
        array (len(rows),)."""
        if self._inds is None:
            self._inds = np.empty(len(self.X), dtype=object)
        inds = self._inds
        todo = [i for i in rows.tolist() if inds[i] is None]
        if todo:
            base = _TEMPLATE.__dict__
            new = Individual.__new__
            keys = self._keys
            values = [("_" + k if k in _PLAIN_ATTRS else k, v)
                      for k, v in ((k, np.asarray(v)) for k, v in self._values.items())
                      if not (v.ndim == 2 and v.shape[1] == 0 and k in _EMPTY_BY_DEFAULT)]
            cv = self._cv_rows
            data = {"n_gen": self.n_gen, "n_iter": self.n_gen}
            X = self.X
            for i in todo:
                ind = new(Individual)
                d = base.copy()  # the template's attributes; its containers are fresh below
                for k, kind in _FRESH_OTHER:
                    d[k] = kind()
                d["evaluated"] = set(keys)
                d["data"] = dict(data)
                d["_X"] = X[i]
                ind.__dict__ = d
                for key, val in values:
                    if key[0] == "_":  # a plain property (X, F, G, H, CV): its attribute
                        d[key] = val[i]
                    else:
                        setattr(ind, key, val[i])
                if cv is not None:
                    d["_CV"] = cv[i]
                inds[i] = ind
        return inds[rows]

    def stack(self, key: str, rows: np.ndarray) -> np.ndarray:
        """np.array([ind.<key> for the Individuals of rows]) for key G or H, read from the
        arrays (what Population.get gives on them), without building the Individuals."""
        val = self._values.get(key)
        if val is not None:
            val = np.asarray(val)
        if val is None or (val.ndim == 2 and val.shape[1] == 0 and key in _EMPTY_BY_DEFAULT):
            return np.array([getattr(_TEMPLATE, key)] * len(rows))
        return np.array(val[rows])

    def population(self, rows: np.ndarray | None = None) -> Population:
        """The batch (or its given rows) as a pymoo Population of its Individuals."""
        rows = np.arange(len(self)) if rows is None else rows
        return self.individuals(rows).view(Population)


def new_population(X: np.ndarray) -> Population:
    """Same as Population.new("X", X) (fresh Individuals, own copy of each row), ~3x faster.

    Copies the attribute dict of a default Individual instead of running its constructor;
    containers (data, evaluated) are fresh per individual and the read-only constraint
    config is shared.
    """
    base = _TEMPLATE.__dict__
    inds = []
    for x in X:  # building pymoo's per-individual objects is inherently one per row
        ind = Individual.__new__(Individual)
        d = ind.__dict__
        d.update(base)
        for k, kind in _FRESH:
            d[k] = kind()
        d["_X"] = x.copy()
        inds.append(ind)
    return Population(inds)


# ----------------------------------------------------------------------- the layout's guard


class _Probe(Problem):
    """Two variables, two objectives, one inequality constraint: a fixed, tiny evaluation."""

    def __init__(self) -> None:
        super().__init__(n_var=2, n_obj=2, n_ieq_constr=1, xl=0.0, xu=1.0)

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = np.column_stack([X[:, 0], 1.0 - X[:, 0] * X[:, 1]])
        out["G"] = X[:, :1] - 0.5


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype
                and np.array_equal(a, b))
    return type(a) is type(b) and a == b


def _differences(what: str, fast: Population, public: Population) -> list[str]:
    """The attributes of the first individuals of two populations that differ."""
    a, b = vars(fast[0]), vars(public[0])
    out = []
    if set(b) - set(a):
        out.append(f"{what}: pymoo's Individual has attribute(s) {sorted(set(b) - set(a))} "
                   "that the fast path does not set")
    if set(a) - set(b):
        out.append(f"{what}: the fast path sets attribute(s) {sorted(set(a) - set(b))} that "
                   "pymoo's Individual no longer has")
    out += [f"{what}: Individual.{k} is {a[k]!r} on the fast path, {b[k]!r} through pymoo"
            for k in sorted(set(a) & set(b)) if not _same(a[k], b[k])]
    return out


def layout_problems() -> list[str]:
    """What of pymoo's private layout the fast path relies on has moved; empty if nothing.

    Compares new Individuals, and Individuals after one evaluation, built by the fast path
    and by pymoo's public ``Population.new`` and ``Evaluator``, attribute by attribute, and
    checks the parts of pymoo's classes that ArrayEvaluator and MOPSO read.
    """
    problems = []
    X = np.array([[0.25, 0.5], [0.75, 1.0]])
    try:
        fast, public = new_population(X), Population.new("X", X)
        problems += _differences("a new individual", fast, public)
        if np.shares_memory(fast[0].X, X) or fast[0].evaluated is fast[1].evaluated \
                or fast[0].data is fast[1].data:
            problems.append("new_population: Individuals share X, evaluated or data")
        ArrayEvaluator().eval(_Probe(), fast)
        Evaluator().eval(_Probe(), public)
        problems += _differences("after an evaluation", fast, public)
        probe = _Probe()
        if not plain_evaluate(probe):
            problems.append("Problem.evaluate's bookkeeping (evaluate, do, elementwise, "
                            "callback, replace_nan_values_by) is not where evaluate_plain "
                            "expects it")
        values = ["F", "G", "H"]
        mine = evaluate_plain(probe, X, values)
        theirs = probe.evaluate(X, return_values_of=values, return_as_dictionary=True)
        if list(mine) != list(theirs) or not all(_same(mine[k], theirs[k]) for k in theirs):
            problems.append(f"evaluate_plain gives {mine!r}, Problem.evaluate {theirs!r}")
    except Exception as exc:  # any failure is a moved layout: name it, do not hide it
        problems.append(f"comparing the fast path with pymoo's public interface failed on "
                        f"pymoo {PYMOO_VERSION}: {exc!r}")
    ours = list(inspect.signature(ArrayEvaluator.eval).parameters)
    theirs = list(inspect.signature(Evaluator.eval).parameters)
    if ours != theirs:
        problems.append(f"pymoo.core.evaluator.Evaluator.eval's parameters are {theirs}, "
                        f"ArrayEvaluator.eval overrides it with {ours}")
    missing = [a for a in ("evaluate_values_of", "skip_already_evaluated", "callback", "n_eval")
               if not hasattr(Evaluator(), a)]
    if missing:
        problems.append(f"pymoo.core.evaluator.Evaluator has no attribute(s) {missing}")
    if not issubclass(Population, np.ndarray):
        problems.append("pymoo.core.population.Population is no longer a numpy object array")
    if PLAIN_CV_EPS is None:
        problems.append("pymoo's default constraint-violation config is not the plain sum "
                        "form (Individual().config's cv_ieq, cv_eq: scale, eps, pow, func)")
    return problems
