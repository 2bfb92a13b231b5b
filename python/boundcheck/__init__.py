"""boundcheck: the explicit bounds of the paper, the Monte Carlo of Algorithm 1 and the
checks of its claims, from Python (docs/python.md).

Every call takes a plant: a :class:`Plant` from :func:`load_plant`, or anything
:func:`load_plant` reads (a path to a TOML or JSON plant file, TOML text, a dict with the
plant file's tables and keys), and ``set=`` overrides applied to it as the command's
``--set TABLE.KEY=VALUE`` (the same record in the outputs). Results are what the
command's JSON outputs hold, with C-ordered numpy arrays for the simulated quantities,
named as in the HDF5 dump of ``simulate --dump`` (:data:`RESULT_ARRAYS`).

Errors: :class:`InputError` (a ValueError) for input that cannot be used,
:class:`NumericalError` (an ArithmeticError) for a numerical failure, TypeError for an
argument of the wrong type; each names the argument or the plant-file key.

This file is the public layer (signatures, docstrings, ``set=``, ``progress=``); the
extension ``boundcheck._boundcheck`` (python/boundcheck_module.cc) does the work.
"""
# The extension first: its initialisation imports numpy and sets up numpy's C API
# while it alone holds the GIL (the deadlock of issue 30; boundcheck_module.cc).
from . import _boundcheck as _core

import collections as _collections
import collections.abc as _abc
import os as _os
import sys as _sys
try:
    import tomllib as _tomllib
except ImportError:  # Python < 3.11: the tomli package, when installed, is the same reader
    try:
        import tomli as _tomllib
    except ImportError:
        _tomllib = None

import numpy as _np

__version__ = _core.__version__
InputError = _core.InputError
NumericalError = _core.NumericalError

#: The arrays of :func:`simulate`'s result: name (the HDF5 dump's dataset or grid name,
#: app/shard/result_h5.cc) -> what it holds.
RESULT_ARRAYS = dict(_core.RESULT_ARRAYS)

__all__ = ["Plant", "load_plant", "bounds", "simulate", "simulate_trial", "theorem_bound",
           "check", "certify", "ledger", "claims", "Claim", "InputError", "NumericalError",
           "RESULT_ARRAYS", "__version__"]

_CHECK_DEFAULTS = dict(_core.CHECK_DEFAULTS)
_HELP = dict(_core.OPTION_HELP)

# Plant.replace's keywords: the Plant attribute (or plant-file key) -> its TABLE.KEY.
_REPLACE_KEYS = {
    "A": "plant.A", "B": "plant.B", "x0": "plant.x0",
    "law": "disturbance.law", "covariance": "disturbance.covariance",
    "u_max": "controller.u_max", "excitation": "controller.excitation",
    "kappa": "controller.kappa", "A0": "controller.A0", "B0": "controller.B0",
    "delta": "bound.delta", "epsilon": "bound.epsilon",
    "trials": "simulation.trials", "horizon": "simulation.horizon", "seed": "simulation.seed",
}


def _toml():
    """The TOML reader of Plant.to_dict and of TOML text (tomllib, or tomli before 3.11)."""
    if _tomllib is None:
        raise ImportError("boundcheck: reading TOML text (Plant.to_dict, load_plant of TOML text) "
                          "needs Python 3.11's tomllib or, before 3.11, the tomli package")
    return _tomllib


def _type_name(value):
    return type(value).__name__


def _overrides(set_):
    """``set=`` as the list of --set assignments "TABLE.KEY=VALUE" (values as TOML)."""
    if set_ is None:
        return []
    if isinstance(set_, _abc.Mapping):
        out = []
        for key, value in set_.items():
            if not isinstance(key, str):
                raise TypeError(f"set: a key is a Python {_type_name(key)}, but must be a str "
                                "'TABLE.KEY' (e.g. 'controller.u_max')")
            out.append(_core.assignment(key, value))
        return out
    if isinstance(set_, str):
        return [set_]
    if isinstance(set_, _abc.Iterable):
        out = list(set_)
        for a in out:
            if not isinstance(a, str):
                raise TypeError(f"set: an item is a Python {_type_name(a)}, but must be a str "
                                "'TABLE.KEY=VALUE'")
        return out
    raise TypeError(f"set is a Python {_type_name(set_)}, but must be a dict "
                    "{'TABLE.KEY': value}, a list of 'TABLE.KEY=VALUE' or None")


class Plant:
    """A validated plant, immutable.

    Made by :func:`load_plant`; :meth:`with_set` and :meth:`replace` return a new plant.
    Plants compare equal when they are the same plant as used (:attr:`toml`) from the
    same source with the same overrides. They copy (``copy.copy``, ``copy.deepcopy``)
    and pickle (so that they can be sent to a ``ProcessPoolExecutor``); unpickling reads
    no file.

    Attributes
    ----------
    name : str
        The plant's name (``name`` key, or the file name).
    n, m, kappa : int
        State and input dimensions, the block length of Algorithm 1.
    A, B, x0 : numpy.ndarray
        The true system (C-ordered copies).
    u_max, delta : float
        The input bound and the failure probability of the bounds.
    source : str
        The plant file it came from ("" when not from a file), as ``source`` in the
        JSON outputs.
    overrides : tuple of str
        The ``--set`` assignments applied, in order, as ``overrides`` in the JSON outputs.
    toml : str
        The plant file as used, as TOML (read back, it is the same plant).
    """

    __slots__ = ("_core",)

    def __init__(self, *args, **kwargs):
        raise TypeError("boundcheck.Plant is made by boundcheck.load_plant(path_or_dict, set=...)")

    @classmethod
    def _of(cls, core):
        plant = object.__new__(cls)
        plant._core = core
        return plant

    name = property(lambda self: self._core.name)
    n = property(lambda self: self._core.n)
    m = property(lambda self: self._core.m)
    kappa = property(lambda self: self._core.kappa)
    A = property(lambda self: self._core.A)
    B = property(lambda self: self._core.B)
    x0 = property(lambda self: self._core.x0)
    u_max = property(lambda self: self._core.u_max)
    delta = property(lambda self: self._core.delta)
    source = property(lambda self: self._core.source)
    overrides = property(lambda self: tuple(self._core.overrides))
    toml = property(lambda self: self._core.toml)

    def with_set(self, set):  # noqa: A002 (the command's word)
        """This plant with overrides applied, as ``--set TABLE.KEY=VALUE``.

        Parameters
        ----------
        set : dict or list of str
            ``{"controller.u_max": 3.0}`` or ``["controller.u_max=3.0"]``. A key this plant
            already overrides takes the new value (the record keeps one assignment per key).

        Returns
        -------
        Plant
            A new plant: the plant file (or dict) read again with every override, its
            :attr:`overrides` the assignments as the command records them.

        Raises
        ------
        InputError
            An override that is no TABLE.KEY=VALUE, or a plant the reader refuses.
        """
        return Plant._of(self._core._with_overrides(_overrides(set)))

    def replace(self, **changes):
        """This plant with some keys changed (``dataclasses.replace`` style).

        Parameters
        ----------
        **changes
            Keys by their Plant attribute or plant-file name: ``A``, ``B``, ``x0``, ``law``,
            ``covariance``, ``u_max``, ``excitation``, ``kappa``, ``A0``, ``B0``, ``delta``,
            ``epsilon``, ``trials``, ``horizon``, ``seed``; any other key as
            ``TABLE__KEY`` (``bmsb__p=0.1``).

        Returns
        -------
        Plant
            ``self.with_set({"TABLE.KEY": value, ...})``: the same record.

        Raises
        ------
        TypeError
            A keyword that names no key.
        InputError
            A value the plant reader refuses.
        """
        assignments = {}
        for keyword, value in changes.items():
            if keyword in _REPLACE_KEYS:
                key = _REPLACE_KEYS[keyword]
            elif "__" in keyword:
                key = keyword.replace("__", ".")
            else:
                raise TypeError(f"replace: keyword '{keyword}' names no plant-file key, but must be "
                                f"one of {', '.join(_REPLACE_KEYS)} or TABLE__KEY")
            assignments[key] = value
        return self.with_set(assignments)

    def to_dict(self):
        """The plant as used, as a dict of its tables and keys.

        Returns
        -------
        dict
            What :func:`load_plant` reads back as this plant (matrices as nested lists).
        """
        return _toml().loads(self.toml)

    def __eq__(self, other):
        if not isinstance(other, Plant):
            return NotImplemented
        return self._core == other._core

    def __hash__(self):
        return hash(self._core)

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return Plant._of(self._core.__deepcopy__(memo))

    def __reduce__(self):
        return (Plant._of, (self._core,))

    def __repr__(self):
        return repr(self._core)


def load_plant(plant, set=None):  # noqa: A002
    """A validated plant.

    Parameters
    ----------
    plant : str, os.PathLike, dict or Plant
        A path to a plant file (TOML, or JSON when it ends in ``.json``); TOML text (a
        str with a newline: a whole plant file); a dict with the plant file's tables and
        keys (matrices may be numpy arrays); or a Plant.
    set : dict or list of str, optional
        Overrides, as ``--set``: ``{"controller.u_max": 3.0}`` or
        ``["controller.u_max=3.0"]``.

    Returns
    -------
    Plant

    Raises
    ------
    InputError
        The plant reader's message, naming the key (``plant: key 'controller.u_max' is
        -1, but must be > 0``), or a path that is no file.
    TypeError
        ``plant`` of another type.
    """
    overrides = _overrides(set)
    if isinstance(plant, Plant):
        return plant.with_set(overrides) if overrides else plant
    if isinstance(plant, _abc.Mapping):
        return Plant._of(_core.plant_from_dict(dict(plant), overrides))
    if isinstance(plant, str) and ("\n" in plant or "\r" in plant):
        # A path has no newline: TOML text.
        reader = _toml()
        try:
            table = reader.loads(plant)
        except reader.TOMLDecodeError as e:
            raise InputError(f"plant: the str given is TOML text (it has a newline), but it is "
                             f"not well-formed TOML: {e}") from None
        return Plant._of(_core.plant_from_dict(table, overrides))
    if isinstance(plant, (str, bytes)) or hasattr(plant, "__fspath__"):
        path = _os.fsdecode(_os.fspath(plant))
        if not _os.path.exists(path) and ("=" in path or path.lstrip().startswith("[")):
            raise InputError(f"plant: the str {path[:60]!r} is no file, and it reads as TOML text, "
                             "but must be a path to a plant file or a whole plant file's TOML "
                             "text (with its newlines), or a dict")
        return Plant._of(_core.plant_from_file(path, overrides))
    raise TypeError(f"plant is a Python {_type_name(plant)}, but must be a path (str or "
                    "os.PathLike) to a TOML or JSON plant file, TOML text, a dict or a "
                    "boundcheck.Plant")


def _plant(plant, set_):
    return load_plant(plant, set=set_)._core


class _TextBar:
    """The progress line when tqdm is not installed: "what: 42%" on stderr."""

    def __init__(self, what):
        self.what, self.shown = what, -1

    def __call__(self, fraction):
        percent = int(fraction * 100)
        if percent != self.shown:
            self.shown = percent
            _sys.stderr.write(f"\r{self.what}: {percent:3d}%")
            _sys.stderr.flush()

    def close(self):
        if self.shown >= 0:
            _sys.stderr.write("\n")


class _Progress:
    """``progress=``: None/False (nothing), True (a tqdm bar, or a text line without
    tqdm) or a callable(fraction) in [0, 1]."""

    def __init__(self, progress, what):
        self.bar = None
        self.callable = None
        if progress is None or progress is False:
            return
        if progress is True:
            self.bar = self._tqdm(what)
            if self.bar is None:
                self.bar = _TextBar(what)
                self.callable = self.bar
                return

            def update(fraction, bar=self.bar):
                bar.n = int(round(fraction * 1000))
                bar.refresh()

            self.callable = update
            return
        if not callable(progress):
            raise TypeError(f"progress is a Python {_type_name(progress)}, but must be a "
                            "callable(fraction), True (a progress bar) or None")
        self.callable = progress

    @staticmethod
    def _tqdm(what):
        """A tqdm bar: tqdm.auto's (a widget in Jupyter), its text bar where the widget
        cannot be made (a Jupyter without ipywidgets), None without tqdm."""
        options = dict(total=1000, desc=what, bar_format="{l_bar}{bar}| {elapsed}<{remaining}")
        try:
            from tqdm.auto import tqdm
            return tqdm(**options)
        except ImportError:
            pass
        try:
            from tqdm.std import tqdm
            return tqdm(**options)
        except ImportError:
            return None

    def __enter__(self):
        return self.callable

    def __exit__(self, kind, value, traceback):
        if kind is None and self.callable is not None:
            self.callable(1.0)
        if self.bar is not None:
            self.bar.close()
        return False


def _integer(value, where):
    """An int argument (None passes through): a Python or numpy integer. A bool is refused:
    it is an int to Python and to pybind11, so trials=True would run one trial."""
    if value is None:
        return None
    if isinstance(value, (bool, _np.bool_)) or not isinstance(value, (int, _np.integer)):
        raise TypeError(f"{where} is a Python {_type_name(value)}, but must be an int")
    return int(value)


def _real(value, where):
    """A float argument (None passes through): an int or a float, numpy's too; not a bool."""
    if value is None:
        return None
    if (isinstance(value, (bool, _np.bool_))
            or not isinstance(value, (int, float, _np.integer, _np.floating))):
        raise TypeError(f"{where} is a Python {_type_name(value)}, but must be a number")
    return float(value)


def _int_list(values, where):
    if values is None:
        return None
    array = _np.asarray(values)
    if array.dtype.kind not in "iu" and array.size > 0:
        raise TypeError(f"{where} holds {array.dtype} values, but must be integers")
    return [int(v) for v in array.ravel()]


def bounds(plant, certified_alternative=False, design=False, *, set=None):  # noqa: A002
    """Every explicit quantity of the paper: what ``boundcheck bounds --json`` prints.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    certified_alternative : bool, default False
        Also the certified alternative (``--certified-alternative``).
    design : bool, default False
        Also the design searches (``--design``).
    set : dict or list of str, optional
        Overrides, as ``--set`` (:func:`load_plant`).

    Returns
    -------
    dict
        ``quantities``, ``theorem_applies``, ``not_computed``, ``source``, ``overrides``, ...
        (docs/schema/bounds.schema.json).

    Raises
    ------
    InputError
        A plant or override that cannot be used.
    NumericalError
        A numerical failure.
    """
    return _core.bounds(_plant(plant, set), certified_alternative, design)


def simulate(plant, trials=None, horizon=None, seed=None, threads=0, times=None,
             uncontrolled=False, *, set=None, progress=None, isa="auto"):  # noqa: A002
    """The Monte Carlo of Algorithm 1: what ``simulate --json`` prints, plus the arrays.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    trials, horizon, seed : int, optional
        None: the plant file's ``[simulation]`` values. ``trials`` and ``horizon`` >= 1.
    threads : int, default 0
        Worker threads in [0, 1024]; 0: every core. Never changes a number.
    times : array_like of int, optional
        Extra points of the t-grid.
    uncontrolled : bool, default False
        U_t = 0 (``--uncontrolled``).
    set : dict or list of str, optional
        Overrides, as ``--set``.
    progress : callable or bool, optional
        A callable(fraction) called about every 0.1 s with the fraction done, or True for
        a tqdm bar (a text line on stderr without tqdm). Ctrl-C stops the run either way.
    isa : {"auto", "v3", "v4"}, default "auto"
        The lane kernels' instruction set, as ``simulate --isa``: "auto" is the
        ``BOUNDCHECK_ISA`` environment variable when set, else the best this CPU runs.
        Every choice gives the same numbers; the result's ``isa`` key says which ran.

    Returns
    -------
    dict
        The keys of ``simulate --json`` (``grid``: median and p90 of |X_t|, ``trials``,
        ``seed``, ...) and the C-ordered arrays of :data:`RESULT_ARRAYS`: ``t``, ``tau``,
        ``state_norm`` and ``estimation_error`` (trials x len(t)),
        ``subsampled_state_norm`` (trials x len(tau)), ``max_abs_u`` (trials).

    Raises
    ------
    InputError
        A bad count, thread count, plant or override; a run that would not fit in memory.
    NumericalError
        A numerical failure.
    KeyboardInterrupt
        Ctrl-C during the run (or raised by ``progress``).
    """
    trials, horizon = _integer(trials, "simulate: trials"), _integer(horizon, "simulate: horizon")
    seed, threads = _integer(seed, "simulate: seed"), _integer(threads, "simulate: threads")
    core = _plant(plant, set)
    with _Progress(progress, "simulate") as callback:
        return _core.simulate(core, trials, horizon, seed, threads, _int_list(times, "times"),
                              uncontrolled, isa, callback)


def simulate_trial(plant, trial, horizon=None, seed=None, uncontrolled=False, *,
                   set=None):  # noqa: A002
    """One trial's trajectory, as ``simulate --replay TRIAL --trajectory`` writes it.

    The trial is replayed alone with the batch's kernel and arithmetic: its values are
    bit for bit those of trial ``trial`` in :func:`simulate` with the same seed.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    trial : int
        The trial index, >= 0.
    horizon, seed : int, optional
        None: the plant file's ``[simulation]`` values.
    uncontrolled : bool, default False
        U_t = 0.
    set : dict or list of str, optional
        Overrides, as ``--set``.

    Returns
    -------
    dict
        ``t`` (0..T), ``X`` ((T+1) x n: X_t), ``U`` (T x m: U_t), ``W`` (T x n: W_t),
        ``V`` (T x m: the excitation V_t; 0 rows when uncontrolled), ``max_abs_u``,
        ``trial``, ``seed``, ``horizon``, ``mode``. C-ordered arrays.

    Raises
    ------
    InputError
        A negative trial, a bad horizon, plant or override; a trajectory beyond memory.
    """
    if isinstance(trial, bool) or not isinstance(trial, (int, _np.integer)):
        raise TypeError(f"simulate_trial: trial is a Python {_type_name(trial)}, but must be an int")
    return _core.simulate_trial(_plant(plant, set), int(trial),
                                _integer(horizon, "simulate_trial: horizon"),
                                _integer(seed, "simulate_trial: seed"), uncontrolled)


def theorem_bound(plant, tau, *, set=None):  # noqa: A002
    """The Theorem 2 bound on |Xbar_tau| (eqn:cor-stability-bound-all-epsilon-main-bound).

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    tau : array_like of float
        Sub-sampled times: a scalar or an array of any shape.
    set : dict or list of str, optional
        Overrides, as ``--set``.

    Returns
    -------
    numpy.float64 or numpy.ndarray
        The bound at each tau, the shape of ``tau`` (a scalar for a scalar); NaN where it
        is undefined for this plant.

    Raises
    ------
    TypeError
        ``tau`` that is not numbers.
    """
    try:
        values = _np.asarray(tau, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"theorem_bound: tau is a Python {_type_name(tau)}, but must be "
                        "array_like of numbers") from None
    out = _core.theorem_bound(_plant(plant, set), _np.ascontiguousarray(values.ravel()))
    out = out.reshape(values.shape)
    return out[()] if values.ndim == 0 else out


def check(plant, claims=None, alpha=_CHECK_DEFAULTS["alpha"], scale=_CHECK_DEFAULTS["scale"],
          seed=None, threads=_CHECK_DEFAULTS["threads"], perturb=None,
          stopping=_CHECK_DEFAULTS["stopping"], batch_size=_CHECK_DEFAULTS["batch_size"], *,
          set=None, progress=None):  # noqa: A002
    if isinstance(claims, str):
        claims = [claims]
    elif isinstance(claims, tuple):
        claims = list(claims)
    alpha, scale = _real(alpha, "check: alpha"), _real(scale, "check: scale")
    seed, threads = _integer(seed, "check: seed"), _integer(threads, "check: threads")
    batch_size = _integer(batch_size, "check: batch_size")
    core = _plant(plant, set)
    with _Progress(progress, "check") as callback:
        return _core.check(core, claims, alpha, scale, seed, threads, perturb, stopping,
                           batch_size, callback)


check.__doc__ = f"""The checks of the paper's claims: the ``checks`` of ``check --json``.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    claims : list of str or str, optional
        {_HELP["claims"]} (None: every claim; :func:`claims` lists them).
    alpha : float, default {_CHECK_DEFAULTS["alpha"]}
        {_HELP["alpha"]}.
    scale : float, default {_CHECK_DEFAULTS["scale"]}
        {_HELP["scale"]}.
    seed : int, optional
        {_HELP["seed"]}.
    threads : int, default {_CHECK_DEFAULTS["threads"]}
        {_HELP["threads"]}.
    perturb : dict or list of str, optional
        A dict {{label: factor}} or a list of 'LABEL=FACTOR': {_HELP["perturb"]}.
    stopping : str, default {_CHECK_DEFAULTS["stopping"]!r}
        {_HELP["stopping"]}.
    batch_size : int, default {_CHECK_DEFAULTS["batch_size"]}
        {_HELP["batch_size"]}.
    set : dict or list of str, optional
        Overrides, as ``--set``.
    progress : callable or bool, optional
        A callable(fraction) (check i of N has the share [i/N, (i+1)/N)), or True for a
        tqdm bar. Ctrl-C is seen between checks and inside long ones.

    Returns
    -------
    list of dict
        One dict per claim: ``claim``, ``title``, ``verdict``, ``p_pass``, ``p_fail``,
        ``notes``, ... (docs/schema/check.schema.json); ``pandas.DataFrame(result)`` is a
        table of them.

    Raises
    ------
    InputError
        An unknown claim, a bad option, plant or override.
    NumericalError
        A numerical failure inside a check; its ``results`` hold every result.
    """


def certify(plant, out, *, trials=None, horizon=None, seed=None,
            threads=_CHECK_DEFAULTS["threads"], scale=_CHECK_DEFAULTS["scale"],
            alpha=_CHECK_DEFAULTS["alpha"], claims=None, perturb=None,
            stopping=_CHECK_DEFAULTS["stopping"], batch_size=_CHECK_DEFAULTS["batch_size"],
            no_checks=False, uncontrolled=False, deterministic=False, ledger=False, set=None,
            progress=None):  # noqa: A002
    """The certify run: writes the report folder ``out``, returns its results.json.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    out : str or os.PathLike
        The report folder: a new or empty one, or one boundcheck wrote; never the one
        that holds the plant file.
    trials, horizon, seed : int, optional
        The simulation's (None: the plant file's ``[simulation]`` values).
    threads, scale, alpha, claims, perturb, stopping, batch_size
        As for :func:`check`.
    no_checks : bool, default False
        Simulate and bound only.
    uncontrolled : bool, default False
        Simulate with U_t = 0 (no checks).
    deterministic : bool, default False
        Leave out the run-specific section (the committed reports' form).
    ledger : bool, default False
        Also the slack ledger of theorem:stability-bound-all-epsilon (``certify --ledger``:
        a report section, ledger.md, two figures and ``results["ledger"]``; docs/ledger.md).
    set : dict or list of str, optional
        Overrides, as ``--set``.
    progress : callable or bool, optional
        A callable(fraction) of the whole call (the simulation, then each check in turn, then
        the ledger's measurements; never going back), or True for a tqdm bar. Ctrl-C stops
        it, in the checks too.

    Returns
    -------
    dict
        What ``out/results.json`` holds (docs/schema/results.schema.json).

    Raises
    ------
    InputError
        A bad option, plant or override, or an ``out`` that cannot be used (nothing is
        written).
    NumericalError
        A numerical failure in a check; the report is written (NOT CERTIFIED, exit code 3
        in its results.json) and the exception's ``results`` hold it.
    """
    options = {"threads": _integer(threads, "certify: threads"),
               "scale": _real(scale, "certify: scale"), "alpha": _real(alpha, "certify: alpha"),
               "stopping": stopping, "batch_size": _integer(batch_size, "certify: batch_size"),
               "no_checks": no_checks, "uncontrolled": uncontrolled,
               "deterministic": deterministic, "ledger": ledger}
    for name, value in (("trials", _integer(trials, "certify: trials")),
                        ("horizon", _integer(horizon, "certify: horizon")),
                        ("seed", _integer(seed, "certify: seed")), ("perturb", perturb)):
        if value is not None:
            options[name] = value
    if claims is not None:
        options["claims"] = [claims] if isinstance(claims, str) else claims
    if not isinstance(out, (str, bytes)) and not hasattr(out, "__fspath__"):
        raise TypeError(f"certify: out is a Python {_type_name(out)}, but must be a path")
    core = _plant(plant, set)
    with _Progress(progress, "certify") as callback:
        return _core.certify(core, out, options, callback)


def ledger(plant, tau=None, trials=None, horizon=None, max_horizon=None, alpha=0.05, seed=None,
           threads=0, *, set=None, progress=None):  # noqa: A002
    """The slack ledger of theorem:stability-bound-all-epsilon: ``boundcheck ledger --json``.

    Where the Theorem 2 bound loses its slack, link by link of its proof (docs/ledger.md),
    with the command's chains, orders, links and eps policy.

    Parameters
    ----------
    plant : Plant, path or dict
        See :func:`load_plant`.
    tau : float, optional
        The block time tau* of B(tau*) (None: the plant's horizon / kappa).
    trials : int, optional
        The calibration's pilot trials (None: the command's default).
    horizon, max_horizon : int, optional
        The first and the longest calibration horizon in steps (None: the command's).
    alpha : float, default 0.05
        The ledger's confidence budget, split evenly over its calibrated links.
    seed : int, optional
        None: the plant file's ``[simulation]`` seed.
    threads : int, default 0
        Worker threads in [0, 1024]; 0: every core. Never changes a number.
    set : dict or list of str, optional
        Overrides, as ``--set``.
    progress : callable or bool, optional
        A callable(fraction) of the measurements, or True for a tqdm bar.

    Returns
    -------
    dict
        What ``ledger --json`` prints (docs/schema/ledger.schema.json): ``baseline``,
        ``links``, ``chains``, ``confidence``, ``source``, ``overrides``, ...

    Raises
    ------
    InputError
        A plant whose theorem quantities are undefined, a bad option, plant or override.
    NumericalError
        A numerical failure.
    """
    tau, alpha = _real(tau, "ledger: tau"), _real(alpha, "ledger: alpha")
    trials, horizon = _integer(trials, "ledger: trials"), _integer(horizon, "ledger: horizon")
    max_horizon = _integer(max_horizon, "ledger: max_horizon")
    seed, threads = _integer(seed, "ledger: seed"), _integer(threads, "ledger: threads")
    core = _plant(plant, set)
    with _Progress(progress, "ledger") as callback:
        return _core.ledger(core, tau, trials, horizon, max_horizon, alpha, seed, threads, callback)


#: One registered claim: its LaTeX label, its title, its kind ("deterministic",
#: "probability" or "expectation") and whether its check needs a plant.
Claim = _collections.namedtuple("Claim", ["label", "title", "kind", "needs_plant"])


def claims():
    """The claims boundcheck checks, in the order the checks run.

    Returns
    -------
    list of Claim
        ``Claim(label, title, kind, needs_plant)`` named tuples; the labels are what
        ``check(claims=...)`` takes. ``pandas.DataFrame(claims())`` is a table.
    """
    return [Claim(*row) for row in _core.claim_table()]
