"""xmrsim: a virtual magnetoresistive position encoder and the Lagging-domain hysteresis
compensator (Domajnko & Krizaj, Sensors 18(7):2281, 2018), on numpy arrays.

The functions call the same C++ code as the ``xmrsim`` command line and give its results bit for
bit. Angles are electrical degrees unless a function takes ``unit=``; other quantities are SI
(seconds, metres, tesla, A/m), as the HDF5 files' ``units`` attributes say.

Arrays are taken as :func:`numpy.asarray` reads them (lists, pandas Series, any real dtype) and
used as 1-D float64; complex, text or object arrays raise :class:`TypeError`, other shapes
:class:`ValueError`, each naming the argument. Bad values raise :class:`ValueError` with the
command line's message (its exit status 2), unreadable files :class:`FileError` (an
:class:`OSError`).

Examples
--------
>>> import numpy as np, xmrsim
>>> sim = xmrsim.simulate(xmrsim.load_scenario())          # the built-in default scenario
>>> cal, val = sim["calibration"], sim["validation"]
>>> params = xmrsim.calibrate(cal["x"], cal["y"])
>>> y_comp, e_hat = xmrsim.compensate(params, val["y"], x=val["x"])
>>> rating = xmrsim.hme(val["x"], val["y"], y_comp)
>>> rating["gain"] > 0
True
"""
from . import _core
from ._core import Encoder, FileError, Params, Scenario, __version__

__all__ = ["Encoder", "FileError", "Params", "Scenario", "__version__", "calibrate",
           "compensate", "hme", "load_scenario", "run", "simulate", "suitability"]


def calibrate(x, y, *, domains="auto", length=None, method="whole_sweep", model="plain",
              input="output", mode="auto", period=None, unit="deg", common_mode_period=0,
              min_self_check_gain=0.15, modulation_order=2, holdout=None, refine=False,
              max_domains=0, filter=0, source="python"):
    """Calibrate a Lagging-domain model on one down-turn-up sweep, as ``xmrsim calibrate``.

    Parameters
    ----------
    x, y : array_like, 1-D, same length
        The reference position and the sensor output of the sweep [unit]: the reference moves
        one way, turns once and comes back (a down-turn-up or up-turn-down sweep).
    domains : int or "auto", default "auto"
        The number of play operators N (1 to 4096), or "auto": chosen from the sweep's fit
        residual, up to 16 (the firmware core's default capacity).
    length : float, optional
        The loop length L [unit]; None detects it from the sweep.
    method : {"whole_sweep", "paper"}
        How the weights are fitted: to the whole sweep (w >= 0), or from the paper's segment
        slopes.
    model : {"plain", "position"}
        "position" adds a position-dependent weight (modulation over the period).
    input : {"output", "reference"}
        What the model's operators follow at run time: the sensor output (real time) or the
        reference.
    mode : {"auto", "feed_output", "inverse"}
        How the model compensates (``--mode``).
    period : float, optional
        The period [unit]; None takes the unit's own (360 deg, 2 pi rad; 0 for lengths).
    unit : {"deg", "rad", "mm", "um", "m"}
        The unit of x and y.
    common_mode_period : int
        Removes a common-mode error of this many periods per revolution before fitting (0: none).
    min_self_check_gain : float
        The smallest gain on the sweep itself for the model to be handed out (0.15 = 15%).
    modulation_order : int or "auto"
        The harmonics of the position model (1 to 16).
    holdout : tuple (x, y) of array_like, optional
        A held-out log: it chooses the model family, scores the search over N and refuses a
        model that makes it worse (the identity is returned, ``compensable`` False).
    refine : bool
        Ceres refinement of the lags and weights after the paper's calibration.
    max_domains : int
        With a holdout: search N = 1 .. max_domains (up to 64; 0: ``domains``).
    filter : int
        A moving-median window over the sweep [samples] (0: none; up to 100000).
    source : str
        The log's name in messages and in the parameters' summary.

    Returns
    -------
    Params
        The model with its calibration summary; ``Params.to_json()`` is the file
        ``xmrsim calibrate -o`` writes for the same inputs.

    Raises
    ------
    TypeError
        x or y is not an array of real numbers.
    ValueError
        A bad option, or a sweep the calibration cannot use (the message says why: no turning
        point, a reference that does not move, ...).

    Examples
    --------
    >>> params = xmrsim.calibrate(cal["x"], cal["y"], domains=4)
    >>> params.domains
    4
    """
    return _core.calibrate(x, y, domains=domains, length=length, method=method, model=model,
                           input=input, mode=mode, period=period, unit=unit,
                           common_mode_period=common_mode_period,
                           min_self_check_gain=min_self_check_gain,
                           modulation_order=modulation_order, holdout=holdout, refine=refine,
                           max_domains=max_domains, filter=filter, source=source)


def compensate(params, y, *, mode=None, wrap=False, threads=1, initial_state="auto", x=None,
               out=None, schedule=None):
    """Compensate a log with a calibrated model, as ``xmrsim compensate``.

    Parameters
    ----------
    params : Params
        The model (from :func:`calibrate` or :meth:`Params.from_json`).
    y : array_like, 1-D
        The sensor output [the model's unit]. Long arrays take the blocked batch path (the same
        bits as sample by sample).
    mode : {"feed_output", "inverse"}, optional
        None: the model's own mode.
    wrap : bool
        Wrap y_comp into [0, period) even when y is unwrapped.
    threads : int, default 1
        Threads for long arrays: 1 to 4 x the hardware threads, or 0 for every core.
    initial_state : {"auto", "neutral", "up", "down"}
        The operators' state before the first sample; "auto" infers it from the first motion
        when x is given, else starts neutral.
    x : array_like, 1-D, optional
        The reference, for initial_state="auto".
    out : tuple (y_comp, e_hat) of numpy.ndarray, optional
        Two float64 arrays of y's length to write the results into (numpy's convention): a
        long log compensated again and again then needs no new memory. They are returned.
    schedule : float or array_like, optional
        For a scheduled model (``Params.schedule``, from ``xmrsim calibrate --schedule``): the
        scheduling variable's value [its unit] of a fixed install, or one per sample (as
        ``--schedule-value`` and ``--schedule-column``). Values outside the calibrated range
        are compensated by the nearest end set, with a RuntimeWarning.

    Returns
    -------
    y_comp : numpy.ndarray
        The compensated output [unit], in y's convention (wrapped if y is).
    e_hat : numpy.ndarray
        The correction applied, y - y_comp within the period [unit].

    Raises
    ------
    ValueError
        A bad option, or a sample whose compensated value is not finite (the message names it).

    Examples
    --------
    >>> y_comp, e_hat = xmrsim.compensate(params, val["y"], x=val["x"])
    >>> y_comp.shape == val["y"].shape
    True
    """
    return _core.compensate(params, y, mode=mode, wrap=wrap, threads=threads,
                            initial_state=initial_state, x=x, out=out, schedule=schedule)


def hme(x, y, y_comp=None, *, period=None, unit="deg", period_length_mm=None, grid_step=0.0):
    """The hysteresis impact (HME) of a log, shaped as ``xmrsim hme --json``.

    The up and down passes are compared at every position both cover; HME is the largest
    difference between them.

    Parameters
    ----------
    x, y : array_like, 1-D, same length
        Reference and sensor output [unit].
    y_comp : array_like, 1-D, optional
        The compensated output, rated too; then ``gain`` is 1 - HME(y_comp) / HME(y).
    period : float, optional
        The period [unit]; None takes the unit's (360 deg, 2 pi rad), 0 does not wrap.
    unit : {"deg", "rad", "mm", "um", "m"}
    period_length_mm : float, optional
        One period's length on the scale [mm], to report micrometres as well.
    grid_step : float
        > 0: compare on a regular grid of this step [unit] instead of at the samples.

    Returns
    -------
    dict
        ``{"y": {...}, "y_comp": {...} (when given), "gain": float or None, "unit": str}``;
        each rating has ``hme`` and ``mean_reversal`` [unit], ``hme_position`` (the reference
        where the largest difference lies, [unit], unwrapped), the pass counts,
        ``compared_points``, ``positions_thinned``, and ``hme_um``/``mean_reversal_um`` [um]
        (None without period_length_mm).

    Raises
    ------
    ValueError
        A log without both directions of motion over a common range, or a bad option.

    Examples
    --------
    >>> r = xmrsim.hme(val["x"], val["y"], y_comp)
    >>> r["y"]["hme"] > r["y_comp"]["hme"]
    True
    """
    return _core.hme(x, y, y_comp, period=period, unit=unit, period_length_mm=period_length_mm,
                     grid_step=grid_step)


def suitability(x, y, *, period=None, settle_length=0.0, max_relative_spread=0.25, unit="deg"):
    """The paper's suitability test of a sweep, as ``xmrsim suitability --json``: is the
    difference between the up and the down pass's errors constant along the sweep?

    Parameters
    ----------
    x, y : array_like, 1-D, same length
        A down-turn-up sweep [unit].
    period : float, optional
        [unit]; None takes the unit's own.
    settle_length : float
        The travel after the turn left out of the test [unit] (0: detected).
    max_relative_spread : float
        The largest std / |mean| of that difference still suitable (0.25 = 25%).
    unit : {"deg", "rad", "mm", "um", "m"}

    Returns
    -------
    dict
        The test's verdict and measures, and ``model_family_limit``.

    Raises
    ------
    ValueError
        A sweep without a turning point, or a bad option.

    Examples
    --------
    >>> xmrsim.suitability(cal["x"], cal["y"])["suitable"] in (True, False)
    True
    """
    return _core.suitability(x, y, period=period, settle_length=settle_length,
                             max_relative_spread=max_relative_spread, unit=unit)


def load_scenario(path_or_text="", set=None):
    """A scenario: a YAML file, YAML text, or the built-in default, then ``--set`` values.

    Parameters
    ----------
    path_or_text : str or os.PathLike
        A scenario file's path, YAML text (it holds a newline or ": "), or "" for the built-in
        default.
    set : dict
        ``{"key": value}`` as ``--set key=value`` (keys carry their unit: ``scale.distance_mm``).

    Returns
    -------
    Scenario

    Raises
    ------
    FileError
        The file cannot be read.
    ValueError
        An unknown key or a value out of its range (the message names the key and the range).

    Examples
    --------
    >>> s = xmrsim.load_scenario("", {"scale.distance_mm": 1.3})
    >>> s.name
    'amr_default'
    """
    import os
    return _core.load_scenario(os.fspath(path_or_text), dict(set or {}))


def simulate(scenario, *, threads=1):
    """Run a scenario's virtual encoder: the datasets of ``xmrsim simulate``.

    Parameters
    ----------
    scenario : Scenario
    threads : int, default 1
        1 to 4 x the hardware threads, or 0 for every core; the result does not depend on it.

    Returns
    -------
    dict
        ``{"calibration": {...}, "validation": {...}, "films": [...]}``; each segment maps the
        HDF5 file's dataset names (time [s], position [m or rad], x and y [deg], field [A/m],
        signals [V], magnetization_angle [deg], amplitude_ratio, film_saturation,
        field_channel [T], distance [m]) to arrays, and ``units`` to their units.

    Examples
    --------
    >>> sim = xmrsim.simulate(xmrsim.load_scenario())
    >>> sim["validation"]["units"]["field"]
    'A/m'
    """
    return _core.simulate(scenario, threads=threads)


def run(scenario):
    """Simulate, calibrate, compensate and rate a scenario: ``xmrsim run``'s report.json.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    dict
        The report (status, HME before and after [deg], gain, the model, the working range).

    Examples
    --------
    >>> xmrsim.run(xmrsim.load_scenario())["status"]
    'ok'
    """
    return _core.run(scenario)
