"""Probe: can an exact per-sample discretisation replace the 10 RK4 substeps of the 1-DOF plant?

    /tmp/bench-venv/bin/python benches/python/exact_probe.py

Between sign changes of the velocity the 1-DOF plant is linear (MODEL §4), so one sample could be
stepped exactly by the matrix exponential of its phase's system (impedance: the wall alone;
admittance: wall plus servo), falling back to the RK4 substeps where the velocity's sign at the
end of the sample differs from its sign at the start. This script runs that method (numba, one
thread, lane by lane) on the generation of `run.py` and reports how often the fallback is needed
and how far the costs move from impadm's RK4 costs. The result (BENCHMARKS.md, "Python
baseline"): the velocity changes sign in about 39 % of the lane-samples (noise and Coulomb
friction make the mass chatter at rest), and costs move by up to 3e-3 relative, far outside the
1e-6 the issue allows; so impadm keeps RK4.
"""
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fitness import *  # noqa: E402,F403
import math

import numba
import numpy as np

import run as bench  # noqa: E402


def affine_zoh(cx, cv):
    """Φ, Γ0, Γ1 of z' = A z + e2 (b0 + b1 τ) over T: augmented exponential."""
    a = np.zeros((4, 4))
    a[0,1] = 1; a[1,0] = cx; a[1,1] = cv; a[1,2] = 1; a[2,3] = 1
    e = expm(a * T)
    return e[:2,:2].copy(), e[:2,2].copy(), e[:2,3].copy()

@numba.njit(fastmath=True, cache=False)
def block(params, c0i, nl, nk, pos0, xr, nz, phi, gam, out, run, P, G0, G1, stats):
    L = LANES
    x = np.zeros(L); v = np.zeros(L); ae = np.zeros(L); aed = np.zeros(L); last_f = np.zeros(L)
    last_adm = np.zeros(L, np.bool_); alive = np.zeros(L, np.bool_); alive[:nl] = True
    start = np.zeros(L, np.int64); total = np.zeros(L); first = np.zeros(L); last = np.zeros(L)
    meas = np.zeros(L)
    hist = np.zeros((3, L))  # x at the last samples (delay of 2 samples)
    ratio = MODEL_MASS / MD; inv_m = 1.0 / MASS; phic = COULOMB / MASS; half = 0.5 * H; h6 = H / 6.0
    DS = 2
    for k in range(SAMPLES + 1):
        any_alive = False
        for i in range(L):
            if alive[i] and not (abs(x[i]) <= BOUND and math.isfinite(v[i])):
                alive[i] = False; x[i] = 0.0; v[i] = 0.0; ae[i] = 0.0; aed[i] = 0.0; last_f[i] = 0.0
            any_alive |= alive[i]
        if not any_alive: break
        hist[k % 3, :] = x
        for i in range(L):
            e = x[i] - xr[k]; e2 = e*e
            if k == 0: first[i] = e2
            last[i] = e2; total[i] += e2
            meas[i] = (nk * hist[(k - DS) % 3, i] if k >= DS else 0.0) + nz[k]
        if k == SAMPLES: break
        slot = k % PERIOD
        if slot == 0:
            for i in range(nl):
                w = params[c0i + i]; z = w[17]
                for j in range(4):
                    a = w[12] + w[3*j]*x[i] + w[3*j+1]*v[i] + w[3*j+2]*meas[i]
                    z += w[13+j] / (1.0 + math.exp(-a))
                s = math.sin(w[18] / (1.0 + math.exp(-z))); n = s*s; na = 0
                if math.isfinite(n): na = int(min(max(math.floor(n*PERIOD+0.5), 0.0), PERIOD))
                start[i] = PERIOD - na
        for i in range(L):
            adm = slot >= start[i]
            fi = (ratio - 1.0)*meas[i] - ratio*(DD*v[i] + KD*(x[i] - pos0))
            if k == 0: e = x[i] - pos0; ed = v[i]
            elif adm and not last_adm[i]:
                e = x[i] + (fi + KV*v[i])/KP - pos0
                ed = v[i] + ((fi - last_f[i])/T + KV/MODEL_MASS*(fi + meas[i]))/KP
            else: e = ae[i]; ed = aed[i]
            ae[i] = phi[0,0]*e + phi[0,1]*ed + gam[0]*meas[i]
            aed[i] = phi[1,0]*e + phi[1,1]*ed + gam[1]*meas[i]
            ph = 1 if adm else 0
            if adm:
                c0 = KP*(pos0 + e)*inv_m; c1 = KP*ed*inv_m; cx = (nk - KP)*inv_m; cv = (-VISCOUS - KV)*inv_m
            else:
                last_f[i] = fi; c0 = fi*inv_m; c1 = 0.0; cx = nk*inv_m; cv = -VISCOUS*inv_m
            last_adm[i] = adm
            xi = x[i]; vi = v[i]
            sg = np.sign(vi)
            ok = False
            if sg != 0.0:
                b0 = c0 - phic*sg
                xn = P[ph,0,0]*xi + P[ph,0,1]*vi + G0[ph,0]*b0 + G1[ph,0]*c1
                vn = P[ph,1,0]*xi + P[ph,1,1]*vi + G0[ph,1]*b0 + G1[ph,1]*c1
                ok = np.sign(vn) == sg
            if ok:
                x[i] = xn; v[i] = vn
            else:
                stats[0] += 1
                for s in range(SUBSTEPS):
                    t0 = s*H; t1 = t0 + half; t2 = t0 + H
                    a0 = c0 + c1*t0; a1 = c0 + c1*t1; a2 = c0 + c1*t2
                    k1 = a0 + cx*xi + cv*vi - phic*np.sign(vi)
                    x2 = xi + half*vi; v2 = vi + half*k1
                    k2 = a1 + cx*x2 + cv*v2 - phic*np.sign(v2)
                    x3 = xi + half*v2; v3 = vi + half*k2
                    k3 = a1 + cx*x3 + cv*v3 - phic*np.sign(v3)
                    x4 = xi + H*v3; v4 = vi + H*k3
                    k4 = a2 + cx*x4 + cv*v4 - phic*np.sign(v4)
                    xi, vi = xi + h6*(vi + 2.0*(v2+v3) + v4), vi + h6*(k1 + 2.0*(k2+k3) + k4)
                x[i] = xi; v[i] = vi
            stats[1] += 1
    for i in range(nl):
        out[c0i+i, run] = 0.5*T*(total[i] - 0.5*(first[i]+last[i])) if alive[i] else np.nan

d = bench.impadm_generation(1)
params = np.array(d['population']); noise = np.array(d['noise'])
ref = np.array([[np.nan if c is None else c for c in r] for r in d['costs']])
ke, step, xr = inputs(); phi, gam = admittance_zoh()
out = np.empty_like(ref); stats = np.zeros(2, np.int64)
def run_all():
    for r in range(34):
        nk = -ke[r]
        mats = [affine_zoh(nk/MASS, -VISCOUS/MASS), affine_zoh((nk-KP)/MASS, (-VISCOUS-KV)/MASS)]
        P = np.stack([m[0] for m in mats]); G0 = np.stack([m[1] for m in mats]); G1 = np.stack([m[2] for m in mats])
        for b in range(0, 200, LANES):
            block(params, b, min(LANES, 200-b), nk, step[r], xr[r], noise[r], phi, gam, out, r, P, G0, G1, stats)
run_all(); stats[:] = 0
t0 = time.perf_counter(); run_all(); t = time.perf_counter() - t0
both = np.isfinite(out) & np.isfinite(ref)
rel = np.abs(out[both]-ref[both])/np.abs(ref[both])
print("1 thread %.1f ms; fallback %.4f of lane-samples; worst rel %.2e median %.2e; mismatched finish %d" % (t*1e3, stats[0]/stats[1], rel.max(), np.median(rel), (np.isfinite(out)!=np.isfinite(ref)).sum()))
fo = fitness_from_costs(out); fr = np.array(d['fitness']); print("fitness worst rel %.2e" % np.max(np.abs(fo-fr)/fr))
