"""Public DSMC entry points: :func:`run` (stationary temperatures, error bars, histograms)
and :func:`relax` (ensemble relaxation from given temperatures).

Units: reduced, M = L = k_B = 1; velocities in L/time, omega in 1/time with time in the
absolute reduced unit; times given to and reported by this module are in units of
L sqrt(M/T) (identical when T = 1). The collision rate density is n |g| dlambda.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time as _time
from concurrent.futures import ThreadPoolExecutor, wait, FIRST_EXCEPTION
from numbers import Integral, Real

import numpy as np

from dsmc import kernel as K
from dsmc.analysis import blocking_from_levels, blocking_plateau, replica_estimate
from dsmc.rng import PyXoshiro, seed_states
from theory.result import Cost, Estimate, Histogram, Provenance, Relaxation, record
from theory.scene import InputError, Scene, check_number

__all__ = ["run", "relax", "DSMCResult", "AutocorrelationTime", "RATES", "MAX_COLLISIONS"]

#: Rate methods: the exact thinning, and the paper's frozen-rate approximation.
RATES = ("exact", "frozen")
#: Largest total collision count accepted (beyond it a run would take days).
MAX_COLLISIONS = 10**12
MAX_REPLICAS = 100_000
MAX_WORKERS = 1024
#: Collisions per kernel call: bounds the time between progress reports.
CHUNK = 1 << 20
#: Histogram bins and half-widths (in units of sqrt(T/M) for velocities, sqrt(T/I) for omega).
HIST_BINS = 120
HIST_SPAN = 6.0
#: Burn-in in units of the slowest relaxation time.
BURN_IN_RELAXATION_TIMES = 10.0
#: Base time bin of the blocking grid, in mean free times (finer when histograms are
#: sampled at the grid times; coarser bins cost less: a bin boundary is a branch and a push).
BIN_FREE_TIMES = 8.0
BIN_FREE_TIMES_HISTOGRAMS = 2.0

_compiled = set()
_compile_lock = threading.Lock()


@dataclasses.dataclass(frozen=True)
class AutocorrelationTime:
    """Integrated autocorrelation time of one time-averaged quantity."""

    time: float
    """tau = int_0^inf rho(t) dt, in units of L sqrt(M/T) (Var(mean) = 2 tau Var(x) / T_run)."""
    collisions: float
    """The same in mean numbers of collisions."""
    independent_samples: float
    """Total simulated time over 2 tau: how many independent samples the run held."""
    error_blocking: float
    """Standard error of the time average from blocking (all replicas pooled)."""
    converged: bool
    """False when a replica was too short for its blocking plateau (tau underestimated)."""


@dataclasses.dataclass(frozen=True)
class DSMCResult:
    """Stationary temperature ratios of the needle from the DSMC.

    gamma_T = <M v^2>/(2T) and gamma_R = <I omega^2>/T are time averages (sum E dt / sum dt
    over free flights), pooled over independent replicas; their error bars are the standard
    errors of the replica means (weighted by each replica's simulated time).
    """

    scene: Scene
    gamma_T: Estimate
    gamma_R: Estimate
    cost: Cost
    provenance: Provenance
    autocorrelation_time: dict
    """``{"gamma_T": AutocorrelationTime, "gamma_R": AutocorrelationTime}``."""
    burn_in: dict
    """Burn-in per replica: ``time`` (L sqrt(M/T)), ``collisions`` (mean per replica),
    ``relaxation_time`` and how it was chosen."""
    histograms: dict | None
    """``{"v_normal", "v_axial", "omega"}`` -> Histogram, or None."""
    replicas: int
    rate: str
    workers: int
    replica_gamma_T: np.ndarray
    """Per-replica time averages of gamma_T, shape (replicas,)."""
    replica_gamma_R: np.ndarray
    collision_frequency: Estimate
    """Collisions per unit time (L sqrt(M/T)) per needle: compare ``theory.collision_frequency``."""

    @property
    def slowest_autocorrelation_time(self) -> AutocorrelationTime:
        return max(self.autocorrelation_time.values(), key=lambda a: a.time)

    def to_dict(self) -> dict:
        extra = {
            "autocorrelation_time": {k: dataclasses.asdict(v) for k, v in self.autocorrelation_time.items()},
            "burn_in": self.burn_in,
            "replicas": self.replicas,
            "rate": self.rate,
            "workers": self.workers,
            "collision_frequency": self.collision_frequency,
        }
        if self.histograms is not None:
            extra["histograms"] = self.histograms
        return record(self.scene, self.provenance, self.gamma_T, self.gamma_R, self.cost, **extra)


# --- input checks --------------------------------------------------------------------

def _count(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (Integral, Real)):
        raise InputError(f"{name} must be a whole number, got {value!r}")
    if isinstance(value, Real) and not isinstance(value, Integral):
        if not math.isfinite(value) or value != int(value):
            raise InputError(f"{name} must be a whole number, got {value!r}")
    x = int(value)
    if not low <= x <= high:
        raise InputError(f"{name} must be in [{low}, {high:.3g}], got {x}")
    return x


def _check_common(scene, replicas, seed, workers, rate, progress):
    if not isinstance(scene, Scene):
        raise InputError(f"scene must be a theory.scene.Scene, got {type(scene).__name__}")
    replicas = _count("replicas", replicas, 1, MAX_REPLICAS)
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise InputError(f"seed must be a non-negative integer, got {seed!r}")
    if workers is None:
        workers = os.cpu_count() or 1
    workers = _count("workers", workers, 1, MAX_WORKERS)
    if rate not in RATES:
        raise InputError(f"rate must be one of {', '.join(RATES)}, got {rate!r}")
    if progress is not None and not callable(progress):
        raise InputError("progress must be a callable taking the fraction done, or None")
    return replicas, int(seed), workers


# --- rates of the energy balance (for burn-in and the time grid) ---------------------

def _gauss_legendre_01(f, n=48):
    x, w = np.polynomial.legendre.leggauss(n)
    x = 0.5 * (x + 1.0)
    return float(np.sum(0.5 * w * f(x)))


def time_scales(scene: Scene, gamma_T: float = 1.0, gamma_R: float = 1.0) -> dict:
    """Mean collision frequency and energy relaxation rates of the Gaussian energy balance.

    With s0^2 = T (M + m gamma_T)/(m M), D0 = 1/m + 1/M, k = L^2/(4 I D0) and a from eq (16):
    nu = n L sqrt(2/pi) s0 J1, J1 = int_0^1 sqrt(1 + a k x^2) dx (collisions per unit time);
    nu_T = n L 2 sqrt(2/pi) (1+alpha) s0 I1 / (M D0) and
    nu_R = 2 n L (L^2/4) 2 sqrt(2/pi) (1+alpha) s0 I3 / (I D0) (the loss rates of the energy
    balance, theory.relaxation); rotation_time = sqrt(I / (gamma_R T)) (the axial velocity
    only relaxes by rotation). Rates per absolute reduced time unit (M = L = 1); they are
    per L sqrt(M/T) when T = 1.
    """
    n, m, inertia, alpha, temp = scene.density, scene.mass_ratio, scene.inertia, scene.alpha, scene.temperature
    mM = 1.0
    d0 = 1.0 / m + 1.0 / mM
    k = scene.k
    a = gamma_R * (mM + m) / (mM + m * gamma_T)
    s0 = math.sqrt(temp * (mM + m * gamma_T) / (m * mM))
    c = 2.0 * math.sqrt(2.0 / math.pi) * (1.0 + alpha) * s0 / d0
    i1 = _gauss_legendre_01(lambda x: np.sqrt(1 + a * k * x * x) / (1 + k * x * x))
    i3 = _gauss_legendre_01(lambda x: x * x * np.sqrt(1 + a * k * x * x) / (1 + k * x * x))
    j1 = _gauss_legendre_01(lambda x: np.sqrt(1 + a * k * x * x))
    return {
        "collision_frequency": n * K.L * math.sqrt(2.0 / math.pi) * s0 * j1,
        "nu_T": n * K.L * c * i1 / mM,
        "nu_R": 2.0 * n * K.L * (K.L ** 2 / 4.0) * c * i3 / inertia,
        "rotation_time": math.sqrt(inertia / (gamma_R * temp)),
    }


# --- replicas ------------------------------------------------------------------------

def _params(scene, rate, h, histograms):
    p = np.zeros(K.PARAM_SIZE)
    p[K.P_N] = scene.density
    p[K.P_M] = scene.mass_ratio
    p[K.P_I] = scene.inertia
    p[K.P_ALPHA] = scene.alpha
    p[K.P_T] = scene.temperature
    p[K.P_H] = h
    p[K.P_FROZEN] = 1.0 if rate == "frozen" else 0.0
    p[K.P_HIST] = 1.0 if histograms else 0.0
    p[K.P_VMAX] = HIST_SPAN * math.sqrt(scene.temperature / K.M)
    p[K.P_WMAX] = HIST_SPAN * math.sqrt(scene.temperature / scene.inertia)
    return p


def _initial_state(rng_state, scene, gamma_T, gamma_R):
    """Maxwellian needle at (gamma_T, gamma_R), uniform orientation, drawn from the
    replica's own stream (advances ``rng_state`` in place)."""
    py = PyXoshiro(rng_state)
    st = np.zeros(K.STATE_SIZE)
    sv = math.sqrt(gamma_T * scene.temperature / K.M)
    st[K.S_VX] = sv * py.normal()
    st[K.S_VY] = sv * py.normal()
    st[K.S_OMEGA] = math.sqrt(gamma_R * scene.temperature / scene.inertia) * py.normal()
    st[K.S_THETA] = 2.0 * math.pi * py.uniform()
    st[K.S_THETA0] = st[K.S_THETA]
    rng_state[:4] = np.array(py.s, dtype=np.uint64)
    return st


def _frozen_arg(rate):
    return None if rate == "exact" else 1


def _warm(rate, relax=False) -> float:
    """Compile (or load from the cache) the kernel for ``rate``; seconds it took."""
    key = (rate, relax)
    with _compile_lock:
        if key in _compiled:
            return 0.0
        t0 = _time.perf_counter()
        scene = Scene(0.5)
        rng = seed_states(0, 1)[0].copy()
        st = _initial_state(rng, scene, 1.0, 1.0)
        p = _params(scene, rate, 1.0, True)
        if relax:
            out = np.zeros(1)
            K.relax_replica(st, rng, p, np.zeros(1), out, out.copy(), _frozen_arg(rate))
        else:
            K.run_chunk(st, rng, p, *K.new_arrays(4), 1, math.inf, _frozen_arg(rate))
        _compiled.add(key)
        return _time.perf_counter() - t0


class _Stopped(Exception):
    """Raised inside a worker when the run was interrupted (Ctrl-C, an error elsewhere)."""


def _run_replica(rng_state, scene, params, frozen, collisions, burn_time, start, done, index, stop):
    """Burn-in by time, then ``collisions`` collisions in chunks. Returns the accumulators.

    Chunks bound the time between progress reports and between checks of ``stop``."""
    t_cpu = _time.thread_time()
    st = _initial_state(rng_state, scene, *start)
    arrays = K.new_arrays(HIST_BINS)
    # burn-in: run until the simulated time passes burn_time (stops at a collision)
    while st[K.S_TIME] < burn_time:
        if stop.is_set():
            raise _Stopped
        K.run_chunk(st, rng_state, params, *arrays, CHUNK, burn_time, frozen)
    burn_collisions = int(arrays[1][K.C_COLL])
    st[K.S_TIME] = 0.0
    st[K.S_BINFILL] = st[K.S_BINT] = st[K.S_BINR] = 0.0
    st[K.S_THETA0] = st[K.S_THETA]
    arrays = K.new_arrays(HIST_BINS)
    left = collisions
    while left > 0:
        if stop.is_set():
            raise _Stopped
        chunk = min(CHUNK, left)
        K.run_chunk(st, rng_state, params, *arrays, chunk, math.inf, frozen)
        left -= chunk
        done[index] = collisions - left
    return arrays, burn_collisions, _time.thread_time() - t_cpu


def _map_threads(func, items, workers, progress, total, done, stop):
    """Run func(item) over items on ``workers`` threads (nogil kernels); results in order.

    An exception in the caller (KeyboardInterrupt) or in a worker sets ``stop``, so the
    other workers end at their next chunk instead of running to completion."""
    if workers == 1 or len(items) == 1:
        out = []
        for it in items:
            out.append(func(it))
            if progress is not None:
                progress(sum(done) / total)
        return out
    pool = ThreadPoolExecutor(max_workers=min(workers, len(items)))
    try:
        futures = [pool.submit(func, it) for it in items]
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, timeout=0.2, return_when=FIRST_EXCEPTION)
            for f in finished:
                if f.exception() is not None:
                    raise f.exception()
            if progress is not None:
                progress(sum(done) / total)
        return [f.result() for f in futures]
    except BaseException:
        stop.set()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run(scene: Scene, collisions: int, *, replicas: int = 4, seed: int = 0, workers: int | None = 1,
        rate: str = "exact", histograms: bool = False, progress=None,
        start: tuple[float, float] = (1.0, 1.0), burn_in: float | None = None) -> DSMCResult:
    """Stationary gamma_T, gamma_R of the needle by DSMC of the homogeneous Boltzmann equation.

    Parameters
    ----------
    scene : Scene
        Restitution, mass ratio m/M, inertia I/(M L^2), bath density n L^2, temperature T.
    collisions : int
        Total accepted collisions over all replicas after burn-in (split evenly).
    replicas : int
        Independent replicas; replica i draws from ``SeedSequence(seed).spawn(replicas)[i]``.
    seed : int
        Root seed (non-negative).
    workers : int or None
        Threads running replicas in parallel (None: all cores). Results do not depend on it.
    rate : {"exact", "frozen"}
        "exact": Lewis-Shedler thinning of the time-dependent collision rate (default).
        "frozen": the paper's approximation (waiting time from the rate at the start of
        the flight); its error depends on the density.
    histograms : bool
        Also sample v.u_perp, v.u and omega at uniform grid times (costs ~10 %).
    progress : callable or None
        Called with the fraction done (0..1) from the calling thread.
    start : (gamma_T0, gamma_R0)
        Temperatures of the initial Maxwellian (default: the bath temperature).
    burn_in : float or None
        Simulated time discarded at the start of each replica, in units of L sqrt(M/T).
        None (default): 10 times the slowest relaxation time, max(1/nu_T, 1/nu_R,
        sqrt(I/T)), of the Gaussian energy balance (:func:`time_scales`); the axial
        velocity only relaxes by rotation, hence sqrt(I/T).

    Returns
    -------
    DSMCResult
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, progress)
    collisions = _count("collisions", collisions, replicas, MAX_COLLISIONS)
    g0 = tuple(check_gamma(f"start gamma_{w}", x) for w, x in zip("TR", start))
    if not isinstance(histograms, (bool, np.bool_)):
        raise InputError(f"histograms must be True or False, got {histograms!r}")

    time_unit = math.sqrt(K.M / scene.temperature) * K.L  # L sqrt(M/T) in absolute units
    scales = time_scales(scene)
    tau_relax = max(1.0 / scales["nu_T"], 1.0 / scales["nu_R"], scales["rotation_time"])
    if burn_in is None:
        burn_time = BURN_IN_RELAXATION_TIMES * tau_relax
        rule = (f"{BURN_IN_RELAXATION_TIMES:g} x max(1/nu_T, 1/nu_R, sqrt(I/T)) of the Gaussian "
                "energy balance at the bath temperature, per replica")
    else:
        burn_time = time_unit * check_number("burn_in", burn_in, low=0.0, low_open=False, unit="L sqrt(M/T)")
        rule = "given"
    compile_seconds = _warm(rate)
    h = (BIN_FREE_TIMES_HISTOGRAMS if histograms else BIN_FREE_TIMES) / scales["collision_frequency"]
    params = _params(scene, rate, h, histograms)
    frozen = _frozen_arg(rate)
    states = seed_states(seed, replicas)
    per = [collisions // replicas + (1 if i < collisions % replicas else 0) for i in range(replicas)]
    if histograms and per[-1] < 100:
        raise InputError(f"histograms need at least 100 collisions per replica, got {per[-1]} "
                         f"({collisions} collisions over {replicas} replicas)")
    done = [0] * replicas
    stop = threading.Event()

    def task(i):
        return _run_replica(states[i], scene, params, frozen, per[i], burn_time, g0, done, i, stop)

    t0 = _time.perf_counter()
    outs = _map_threads(task, list(range(replicas)), workers, progress, collisions, done, stop)
    wall = _time.perf_counter() - t0
    if progress is not None:
        progress(1.0)

    acc = np.array([o[0][0] for o in outs])          # (R, ACC_SIZE)
    counts = np.array([o[0][1] for o in outs])       # (R, COUNT_SIZE)
    temp = scene.temperature
    t_run = acc[:, K.A_TIME]
    g_t = acc[:, K.A_ET] / t_run / temp
    g_r = 2.0 * acc[:, K.A_ER] / t_run / temp
    gamma_T = replica_estimate(g_t, t_run)
    gamma_R = replica_estimate(g_r, t_run)

    total_time = float(t_run.sum())
    rate_coll = collisions / total_time
    auto = {}
    for q, (name, col, col2, scale) in enumerate((("gamma_T", K.A_ET, K.A_ET2, 1.0 / temp),
                                                 ("gamma_R", K.A_ER, K.A_ER2, 2.0 / temp))):
        taus, vars_, weights, conv = [], [], [], True
        for r, o in enumerate(outs):
            vom, _, ok = blocking_plateau(blocking_from_levels(o[0][2][q]))
            conv &= ok
            mean = acc[r, col] / t_run[r]
            point_var = acc[r, col2] / t_run[r] - mean ** 2  # time-weighted <E^2> - <E>^2
            if math.isfinite(vom) and point_var > 0:
                # Var(time average) = 2 tau Var(E) / T_run  ->  tau
                taus.append(t_run[r] * vom / (2.0 * point_var))
                vars_.append(vom * scale * scale)
                weights.append(t_run[r])
        if taus:
            w = np.array(weights) / np.sum(weights)
            tau = float(np.sum(w * np.array(taus)))
            # blocking error of the time-weighted mean over the replicas
            err_b = math.sqrt(float(np.sum(w * w * np.array(vars_))))
        else:
            tau = err_b = math.nan
        auto[name] = AutocorrelationTime(time=tau / time_unit, collisions=tau * rate_coll,
                                         independent_samples=total_time / (2.0 * tau) if tau > 0 else math.nan,
                                         error_blocking=err_b, converged=bool(conv))
    if replicas == 1:  # no replica spread: the blocking error is the only one available
        gamma_T = Estimate(gamma_T.value, auto["gamma_T"].error_blocking)
        gamma_R = Estimate(gamma_R.value, auto["gamma_R"].error_blocking)

    nu = replica_estimate(counts[:, K.C_COLL] / t_run * time_unit, t_run)
    burn_collisions = [o[1] for o in outs]
    burn_in = {"time": burn_time / time_unit, "collisions": float(np.mean(burn_collisions)),
               "relaxation_time": tau_relax / time_unit,
               "rule": rule}
    hist = _histograms(scene, outs, counts) if histograms else None
    candidates = int(counts[:, K.C_CAND].sum())
    cost = Cost(collisions=int(counts[:, K.C_COLL].sum()), candidates=candidates, wall_seconds=wall,
                compile_seconds=compile_seconds, cpu_seconds=float(sum(o[2] for o in outs)))
    prov = Provenance.of("dsmc", seed, rate=rate, replicas=replicas, collisions=collisions,
                         burn_in=burn_in["time"], start=list(g0))
    return DSMCResult(scene=scene, gamma_T=gamma_T, gamma_R=gamma_R, cost=cost, provenance=prov,
                      autocorrelation_time=auto, burn_in=burn_in, histograms=hist,
                      replicas=replicas, rate=rate, workers=workers,
                      replica_gamma_T=g_t, replica_gamma_R=g_r, collision_frequency=nu)


def check_gamma(name, x):
    return check_number(name, x, low=0.0, high=1e6)


def _histograms(scene, outs, counts):
    """Normalised histograms of the state sampled at the uniform grid times.

    ``density`` is counts / (all samples x bin width), so it integrates to the fraction of
    samples inside the edges (+-6 sqrt(T/M) for velocities, +-6 sqrt(T/I) for omega; 1 to
    within ~1e-8 unless the distribution has fat tails). Moments are from all samples, not
    from the bins, about zero (each component has mean zero by symmetry): variance <x^2>,
    excess kurtosis <x^4>/<x^2>^2 - 3. Error bars from the spread of the replicas.
    """
    names = ("v_normal", "v_axial", "omega")
    spans = (HIST_SPAN * math.sqrt(scene.temperature / K.M),) * 2 + \
            (HIST_SPAN * math.sqrt(scene.temperature / scene.inertia),)
    nsamp = np.maximum(counts[:, K.C_SAMPLES].astype(float), 1.0)  # >= 1 (checked by run)
    out = {}
    for q, (name, span) in enumerate(zip(names, spans)):
        edges = np.linspace(-span, span, HIST_BINS + 1)
        width = edges[1] - edges[0]
        c = np.array([o[0][3][q] for o in outs], dtype=float)      # (R, nbins)
        mom = np.array([o[0][4][q] for o in outs])                   # (R, 2): sum x^2, x^4
        dens_r = c / (nsamp[:, None] * width)
        dens = c.sum(0) / (nsamp.sum() * width)
        m2_r = mom[:, K.H_X2] / nsamp
        m4_r = mom[:, K.H_X4] / nsamp
        kurt_r = m4_r / m2_r ** 2 - 3.0
        if len(outs) > 1:
            err = dens_r.std(0, ddof=1) / math.sqrt(len(outs))
            var = replica_estimate(m2_r, nsamp)
            kurt_err = replica_estimate(kurt_r, nsamp).error
        else:  # Poisson counting error (ignores correlation between grid samples)
            err = np.sqrt(c[0]) / (nsamp[0] * width)
            var = Estimate(float(m2_r[0]), math.nan)
            kurt_err = math.nan
        m2 = mom[:, K.H_X2].sum() / nsamp.sum()
        m4 = mom[:, K.H_X4].sum() / nsamp.sum()
        out[name] = Histogram(edges=edges, density=dens, error=err,
                              variance=Estimate(float(m2), var.error),
                              excess_kurtosis=Estimate(float(m4 / m2 ** 2 - 3.0), float(kurt_err)))
    return out


# --- relaxation ----------------------------------------------------------------------

def relax(scene: Scene, gamma_T0: float, gamma_R0: float, times, *, replicas: int = 1000,
          seed: int = 0, workers: int | None = 1, rate: str = "exact") -> Relaxation:
    """Ensemble relaxation gamma_T(t), gamma_R(t) from Maxwellians at (gamma_T0, gamma_R0).

    Parameters
    ----------
    scene : Scene
    gamma_T0, gamma_R0 : float
        Initial temperature ratios (the needle starts from the Maxwellian at them).
    times : array_like
        Non-decreasing times >= 0 in units of L sqrt(M/T) (as ``theory.relax``).
    replicas : int
        Ensemble size; replica i draws from ``SeedSequence(seed).spawn(replicas)[i]``.
    seed, workers, rate
        As in :func:`run`.

    Returns
    -------
    theory.result.Relaxation
        Ensemble means of M v^2/(2T) and I omega^2/T at ``times`` with standard errors
        (std over replicas / sqrt(replicas)).
    """
    replicas, seed, workers = _check_common(scene, replicas, seed, workers, rate, None)
    g0 = (check_gamma("gamma_T0", gamma_T0), check_gamma("gamma_R0", gamma_R0))
    try:
        t = np.asarray(times, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError("times must be an array of numbers") from None
    if t.size == 0 or t.size > 1_000_000:
        raise InputError(f"times must hold 1 to 1e6 values, got {t.size}")
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(np.diff(t) < 0):
        raise InputError("times must be finite, >= 0 and non-decreasing")
    time_unit = math.sqrt(K.M / scene.temperature) * K.L
    t_abs = t * time_unit
    expected = replicas * t_abs[-1] * time_scales(scene, max(g0[0], 1.0), max(g0[1], 1.0))["collision_frequency"]
    if expected > MAX_COLLISIONS:
        raise InputError(f"relax would need about {expected:.2g} collisions (replicas x collision "
                         f"frequency x last time), more than {MAX_COLLISIONS:.0e}")
    _warm(rate, relax=True)
    params = _params(scene, rate, 1.0, False)
    frozen = _frozen_arg(rate)
    states = seed_states(seed, replicas)
    e_t = np.zeros((replicas, t.size))
    e_r = np.zeros((replicas, t.size))
    batches = [range(a, min(a + 64, replicas)) for a in range(0, replicas, 64)]
    done = [0] * len(batches)

    stop = threading.Event()

    def task(b):
        for i in batches[b]:
            if stop.is_set():
                raise _Stopped
            st = _initial_state(states[i], scene, *g0)
            K.relax_replica(st, states[i], params, t_abs, e_t[i], e_r[i], frozen)
        done[b] = len(batches[b])

    _map_threads(task, list(range(len(batches))), workers, None, replicas, done, stop)
    temp = scene.temperature
    gt = e_t / temp
    gr = 2.0 * e_r / temp
    sq = math.sqrt(replicas)
    if replicas > 1:
        et, er = gt.std(0, ddof=1) / sq, gr.std(0, ddof=1) / sq
    else:
        et = er = np.full(t.size, np.nan)
    return Relaxation(times=t, gamma_T=gt.mean(0), gamma_R=gr.mean(0), gamma_T_err=et, gamma_R_err=er)
