"""The 1-DOF training fitness (docs/MODEL.md §2-§13) in NumPy and in numba: the baseline impadm's
batched kernel is measured against (issue 15).

Written from docs/MODEL.md alone, not from impadm's code: the nominal 1-DOF plant (§4) with
Coulomb and viscous friction, the inner PD servo (§8) evaluated inside every RK4 stage, the force
sensor's 2 ms delay and noise (§3), the impedance law (§7), the admittance model stepped by its
exact zero-order-hold discretisation (§8), the hybrid schedule and the state transfer (§9), the
neural duty policy (§12), the reference model (§10), the trapezoid cost (§11) and the fitness
`F = max_d sum_i J_{i,d}` over the thesis's 17 stiffnesses x 2 steps (§13).

The noise samples `sigma z_k` are taken as given (impadm's ChaCha8 draws, dumped by
`crates/core/examples/fitness_baseline.rs`): re-implementing the generator is not the point, and
with the same noise both implementations must give the same costs.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is optional: the NumPy version runs without it.
    import numba
except ImportError:  # pragma: no cover
    numba = None

# --- The nominal 1-DOF set-up (MODEL §2-§4, §7, §8). -------------------------------------------
MASS = 1.0  # m (kg)
MODEL_MASS = 0.8  # m̂ (kg), used by every law
VISCOUS = 1.0  # c_v (N s/m)
COULOMB = 3.0  # F_c (N)
KP = 1e6  # servo stiffness (N/m)
KV = 2.0 * 0.7 * math.sqrt(KP * MASS)  # servo damping (N s/m), with the true mass
MD = 0.8  # desired inertia (kg)
KD = 100.0  # desired stiffness (N/m)
DD = 2.0 * 0.7 * math.sqrt(KD * MD)  # desired damping (N s/m)
T = 1e-3  # sample period (s)
SUBSTEPS = 10
H = T / SUBSTEPS  # plant step (s)
PERIOD = 20  # switching period in samples (δ = 20 ms)
DELAY_STEPS = 20  # T_d = 2 ms = 20 plant steps (whole, no interpolation)
SAMPLES = 1000  # N (1 s)
BOUND = 10.0  # divergence bound (m)
PENALTY = 100.0  # cost of a run that did not finish (m² s)
STIFFNESSES = [10.0 + 200.0 * i for i in range(17)]
STEPS = [0.5, -0.5]


def runs():
    """(stiffness, step) of run j = i·S + d."""
    return [(ke, s) for ke in STIFFNESSES for s in STEPS]


def expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (small matrices)."""
    norm = np.abs(a).sum(axis=1).max()
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0 else 0
    b = a / 2.0**s
    out = np.eye(a.shape[0])
    term = np.eye(a.shape[0])
    for k in range(1, 30):
        term = term @ b / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def admittance_zoh():
    """Φ and Γ_0 of M_d ë + D_d ė + K_d e = u with u held over T (the augmented exponential)."""
    aug = np.zeros((3, 3))
    aug[0, 1] = 1.0
    aug[1, 0] = -KD / MD
    aug[1, 1] = -DD / MD
    aug[1, 2] = 1.0 / MD
    e = expm(aug * T)
    return e[:2, :2], e[:2, 2]


def reference(ke: float, step: float) -> np.ndarray:
    """x_r(t_k), k = 0…N: the desired impedance against the wall (§10), RK4 at the plant step.

    A step command has x_0 = step and zero derivatives for t ≥ 0.
    """

    def acc(x, v):
        return (-ke * x - DD * v - KD * (x - step)) / MD

    x, v = 0.0, 0.0
    out = np.empty(SAMPLES + 1)
    for k in range(SAMPLES + 1):
        out[k] = x
        if k == SAMPLES:
            break
        for _ in range(SUBSTEPS):
            k1x, k1v = v, acc(x, v)
            k2x, k2v = v + 0.5 * H * k1v, acc(x + 0.5 * H * k1x, v + 0.5 * H * k1v)
            k3x, k3v = v + 0.5 * H * k2v, acc(x + 0.5 * H * k2x, v + 0.5 * H * k2v)
            k4x, k4v = v + H * k3v, acc(x + H * k3x, v + H * k3v)
            x += H / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v += H / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return out


def inputs():
    """The per-run data that does not depend on the policy: stiffness, step, x_r."""
    rs = runs()
    ke = np.array([r[0] for r in rs])
    step = np.array([r[1] for r in rs])
    xr = np.stack([reference(k, s) for k, s in rs])
    return ke, step, xr


def fitness_from_costs(costs: np.ndarray) -> np.ndarray:
    """F = max_d Σ_i J_{i,d} (§13), a run that did not finish (NaN) at the penalty."""
    c = np.where(np.isnan(costs), PENALTY, costs)
    s = len(STEPS)
    per_step = [c[:, d::s].sum(axis=1) for d in range(s)]
    return np.max(np.stack(per_step), axis=0)


# --- NumPy: every (candidate, run) pair is one lane of a vector, time stepped in Python. -------
def costs_numpy(params: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """J of every candidate on every run, [candidate, run]; NaN where the run diverged."""
    ke, step, xr = inputs()
    nc, nr = params.shape[0], len(ke)
    lanes = nc * nr
    cand = np.repeat(np.arange(nc), nr)
    run = np.tile(np.arange(nr), nc)
    w = params[cand]  # (lanes, 19)
    wh = w[:, :12].reshape(lanes, 4, 3)
    bh, wo, bo, wf = w[:, 12], w[:, 13:17], w[:, 17], w[:, 18]
    nk = -ke[run]
    pos0 = step[run]
    xr_l = xr[run]  # (lanes, N+1)
    nz = noise[run]
    phi, gam = admittance_zoh()
    x = np.zeros(lanes)
    v = np.zeros(lanes)
    ae = np.zeros(lanes)
    aed = np.zeros(lanes)
    last_f = np.zeros(lanes)
    last_adm = np.zeros(lanes, bool)
    alive = np.ones(lanes, bool)
    start = np.zeros(lanes, np.int64)
    total = np.zeros(lanes)
    first = np.zeros(lanes)
    last = np.zeros(lanes)
    ring = np.zeros((DELAY_STEPS + 2, lanes))
    head, filled = 0, 1
    ratio = MODEL_MASS / MD
    for k in range(SAMPLES + 1):
        bad = ~((np.abs(x) <= BOUND) & np.isfinite(v))
        died = bad & alive
        if died.any():
            alive &= ~bad
            for a in (x, v, ae, aed, last_f):
                a[died] = 0.0
        if not alive.any():
            break
        e2 = (x - xr_l[:, k]) ** 2
        if k == 0:
            first = e2.copy()
        last = e2
        total += e2
        idx = (head - DELAY_STEPS) % ring.shape[0]
        meas = (ring[idx] if DELAY_STEPS < filled else np.zeros(lanes)) + nz[:, k]
        if k == SAMPLES:
            break
        slot = k % PERIOD
        if slot == 0:
            u = np.stack([x, v, meas], axis=1)
            hidden = 1.0 / (1.0 + np.exp(-(np.einsum("lki,li->lk", wh, u) + bh[:, None])))
            y = 1.0 / (1.0 + np.exp(-((wo * hidden).sum(axis=1) + bo)))
            n = np.sin(wf * y) ** 2
            na = np.where(np.isfinite(n), np.clip(np.floor(n * PERIOD + 0.5), 0, PERIOD), 0)
            start = PERIOD - na.astype(np.int64)
        adm = slot >= start
        f = (ratio - 1.0) * meas - ratio * (DD * v + KD * (x - pos0))
        if k == 0:
            e, ed = x - pos0, v.copy()
        else:
            transfer = adm & ~last_adm
            xd = x + (f + KV * v) / KP
            vd = v + ((f - last_f) / T + KV / MODEL_MASS * (f + meas)) / KP
            e = np.where(transfer, xd - pos0, ae)
            ed = np.where(transfer, vd, aed)
        spx, spv = pos0 + e, ed
        ae = phi[0, 0] * e + phi[0, 1] * ed + gam[0] * meas
        aed = phi[1, 0] * e + phi[1, 1] * ed + gam[1] * meas
        last_f = np.where(adm, last_f, f)
        last_adm = adm
        c0 = np.where(adm, KP * spx / MASS, f / MASS)
        c1 = np.where(adm, KP * spv / MASS, 0.0)
        cx = np.where(adm, (nk - KP) / MASS, nk / MASS)
        cv = np.where(adm, (-VISCOUS - KV) / MASS, -VISCOUS / MASS)
        phi_c = COULOMB / MASS
        for s in range(SUBSTEPS):
            tau = s * H

            def acc(xx, vv, tt):
                return c0 + c1 * tt + cx * xx + cv * vv - phi_c * np.sign(vv)

            k1x, k1v = v, acc(x, v, tau)
            k2x, k2v = v + 0.5 * H * k1v, acc(x + 0.5 * H * k1x, v + 0.5 * H * k1v, tau + 0.5 * H)
            k3x, k3v = v + 0.5 * H * k2v, acc(x + 0.5 * H * k2x, v + 0.5 * H * k2v, tau + 0.5 * H)
            k4x, k4v = v + H * k3v, acc(x + H * k3x, v + H * k3v, tau + H)
            x = x + H / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v = v + H / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            head = (head + 1) % ring.shape[0]
            ring[head] = nk * x
            filled = min(filled + 1, ring.shape[0])
    cost = np.where(alive, 0.5 * T * (total - 0.5 * (first + last)), np.nan)
    return cost.reshape(nc, nr)


# --- numba: blocks of LANES candidates on one run, the lane loop innermost. --------------------
LANES = 64

if numba is not None:

    @numba.njit(fastmath=True, cache=True)
    def _block(params, c0i, nl, nk, pos0, xr, nz, phi, gam, out, run):
        L = LANES
        x = np.zeros(L)
        v = np.zeros(L)
        ae = np.zeros(L)
        aed = np.zeros(L)
        last_f = np.zeros(L)
        last_adm = np.zeros(L, np.bool_)
        alive = np.zeros(L, np.bool_)
        alive[:nl] = True
        start = np.zeros(L, np.int64)
        total = np.zeros(L)
        first = np.zeros(L)
        last = np.zeros(L)
        meas = np.zeros(L)
        f = np.zeros(L)
        c0 = np.zeros(L)
        c1 = np.zeros(L)
        cx = np.zeros(L)
        cv = np.zeros(L)
        nring = DELAY_STEPS + 2
        ring = np.zeros((nring, L))
        head = 0
        filled = 1
        ratio = MODEL_MASS / MD
        inv_m = 1.0 / MASS
        phic = COULOMB / MASS
        half = 0.5 * H
        h6 = H / 6.0
        for k in range(SAMPLES + 1):
            any_alive = False
            for i in range(L):
                if alive[i] and not (abs(x[i]) <= BOUND and math.isfinite(v[i])):
                    alive[i] = False
                    x[i] = 0.0
                    v[i] = 0.0
                    ae[i] = 0.0
                    aed[i] = 0.0
                    last_f[i] = 0.0
                any_alive |= alive[i]
            if not any_alive:
                break
            xrk = xr[k]
            nzk = nz[k]
            idx = (head - DELAY_STEPS) % nring
            have = DELAY_STEPS < filled
            for i in range(L):
                e = x[i] - xrk
                e2 = e * e
                if k == 0:
                    first[i] = e2
                last[i] = e2
                total[i] += e2
                meas[i] = (ring[idx, i] if have else 0.0) + nzk
            if k == SAMPLES:
                break
            slot = k % PERIOD
            if slot == 0:
                for i in range(nl):
                    w = params[c0i + i]
                    z = w[17]
                    for j in range(4):
                        a = w[12] + w[3 * j] * x[i] + w[3 * j + 1] * v[i] + w[3 * j + 2] * meas[i]
                        z += w[13 + j] / (1.0 + math.exp(-a))
                    s = math.sin(w[18] / (1.0 + math.exp(-z)))
                    n = s * s
                    na = 0
                    if math.isfinite(n):
                        na = int(min(max(math.floor(n * PERIOD + 0.5), 0.0), PERIOD))
                    start[i] = PERIOD - na
            for i in range(L):
                adm = slot >= start[i]
                fi = (ratio - 1.0) * meas[i] - ratio * (DD * v[i] + KD * (x[i] - pos0))
                if k == 0:
                    e = x[i] - pos0
                    ed = v[i]
                elif adm and not last_adm[i]:
                    e = x[i] + (fi + KV * v[i]) / KP - pos0
                    ed = v[i] + ((fi - last_f[i]) / T + KV / MODEL_MASS * (fi + meas[i])) / KP
                else:
                    e = ae[i]
                    ed = aed[i]
                ae[i] = phi[0, 0] * e + phi[0, 1] * ed + gam[0] * meas[i]
                aed[i] = phi[1, 0] * e + phi[1, 1] * ed + gam[1] * meas[i]
                if adm:
                    c0[i] = KP * (pos0 + e) * inv_m
                    c1[i] = KP * ed * inv_m
                    cx[i] = (nk - KP) * inv_m
                    cv[i] = (-VISCOUS - KV) * inv_m
                else:
                    last_f[i] = fi
                    c0[i] = fi * inv_m
                    c1[i] = 0.0
                    cx[i] = nk * inv_m
                    cv[i] = -VISCOUS * inv_m
                last_adm[i] = adm
            for s in range(SUBSTEPS):
                t0 = s * H
                t1 = t0 + half
                t2 = t0 + H
                head = (head + 1) % nring
                for i in range(L):
                    xi = x[i]
                    vi = v[i]
                    a0 = c0[i] + c1[i] * t0
                    a1 = c0[i] + c1[i] * t1
                    a2 = c0[i] + c1[i] * t2
                    k1 = a0 + cx[i] * xi + cv[i] * vi - phic * np.sign(vi)
                    x2 = xi + half * vi
                    v2 = vi + half * k1
                    k2 = a1 + cx[i] * x2 + cv[i] * v2 - phic * np.sign(v2)
                    x3 = xi + half * v2
                    v3 = vi + half * k2
                    k3 = a1 + cx[i] * x3 + cv[i] * v3 - phic * np.sign(v3)
                    x4 = xi + H * v3
                    v4 = vi + H * k3
                    k4 = a2 + cx[i] * x4 + cv[i] * v4 - phic * np.sign(v4)
                    xn = xi + h6 * (vi + 2.0 * (v2 + v3) + v4)
                    v[i] = vi + h6 * (k1 + 2.0 * (k2 + k3) + k4)
                    x[i] = xn
                    ring[head, i] = nk * xn
                if filled < nring:
                    filled += 1
        for i in range(nl):
            if alive[i]:
                out[c0i + i, run] = 0.5 * T * (total[i] - 0.5 * (first[i] + last[i]))
            else:
                out[c0i + i, run] = np.nan

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def _costs(params, nk, pos0, xr, noise, phi, gam):
        nc = params.shape[0]
        nr = nk.shape[0]
        blocks = (nc + LANES - 1) // LANES
        out = np.empty((nc, nr))
        for j in numba.prange(blocks * nr):
            b = j // nr
            r = j % nr
            c0i = b * LANES
            nl = min(LANES, nc - c0i)
            _block(params, c0i, nl, nk[r], pos0[r], xr[r], noise[r], phi, gam, out, r)
        return out


class NumbaFitness:
    """The numba fitness with the per-run data computed once (as a training would keep it)."""

    def __init__(self, noise: np.ndarray):
        if numba is None:
            raise RuntimeError("numba is not installed: pip install -r benches/python/requirements.txt")
        ke, step, xr = inputs()
        self.nk = -ke
        self.pos0 = step
        self.xr = xr
        self.noise = np.ascontiguousarray(noise)
        self.phi, self.gam = admittance_zoh()

    def costs(self, params: np.ndarray) -> np.ndarray:
        return _costs(np.ascontiguousarray(params), self.nk, self.pos0, self.xr, self.noise, self.phi, self.gam)

    def fitness(self, params: np.ndarray) -> np.ndarray:
        return fitness_from_costs(self.costs(params))
