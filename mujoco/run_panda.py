"""The 2-link arm's wall experiments on the 7-DOF arm in MuJoCo (issue 19): one command, one page.

    .venv/bin/python mujoco/run_panda.py --out panda-report [--quick] [--workers 2]

(`.venv` is the environment `./test.sh` builds: impadm's Python package, numpy, mujoco.) Runs
`impadm_mujoco/panda_experiments.py` — the fixed-n interpolation and the optimal-n map, the
adaptive policies on fresh noise seeds, the time-varying surface, the transfer and posture
checks — and writes `OUT/index.md` (tables, each claim's verdict), `OUT/results.json` (every
number), `OUT/map.csv` (the 7-DOF arm's optimal-n map) and `OUT/*.svg` (plots). About 4 min on
2 cores; `--quick` (a 5 × 6 map, 3 stiffnesses and 2 seeds for the policies, no time-varying
run) about 1 min.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from impadm_mujoco import panda_cosim as pc  # noqa: E402
from impadm_mujoco import panda_experiments as px  # noqa: E402
from impadm_mujoco.svg import line_chart  # noqa: E402


def progress(label):
    start = time.perf_counter()

    def show(done, total):
        width = 30
        fill = int(width * done / total)
        el = time.perf_counter() - start
        sys.stderr.write(f"\r{label:<16} [{'#' * fill}{'.' * (width - fill)}] {done}/{total} runs  {el:5.1f} s")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def fmt(j):
    return "diverged" if j is None else f"{j:.3e}"


def verdict(b):
    return "holds" if b else "does not hold"


def claims_table(lines, claims):
    lines.extend(["| claim | verdict | measured |", "|---|---|---|"])
    for c in claims:
        cells = [str(x).replace("|", "\\|") for x in (c["claim"], verdict(c["holds"]), c["measured"])]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")


def plots(out: Path, m: dict, two_link: dict, traces: dict | None) -> list[str]:
    files = []
    series = []
    for ke in px.FIXED_STIFFNESSES:
        if ke in m["cost"]:
            series.append((f"k_e = {ke:g} N/m", m["duties"], [m["cost"][ke][n] for n in m["duties"]]))
    (out / "fixed_n.svg").write_text(line_chart(series, title="7-DOF arm: J against the fixed duty n", xlabel="n", ylabel="J (m² s)", logy=True))
    files.append("fixed_n.svg")
    ks = m["stiffnesses"]
    two = sorted(two_link)
    (out / "optimal_n.svg").write_text(
        line_chart(
            [
                ("7-DOF arm (MuJoCo)", ks, [m["best"][k] for k in ks]),
                ("2-link arm (impadm, maps/arm_optimal.csv)", two, [two_link[k] for k in two]),
            ],
            title="The best fixed n against the stiffness",
            xlabel="k_e (N/m)",
            ylabel="best n",
            markers=True,
        )
    )
    files.append("optimal_n.svg")
    if traces:
        t = traces["t"][:-1]  # the last sample issues no command (its duty is not one)
        (out / "time_varying_n.svg").write_text(
            line_chart(
                [(name, t, list(tr["duty"][:-1])) for name, tr in traces["runs"].items()] + [("k_e(t) / 5000", t, [px.profile_stiffness(x) / 5000 for x in t])],
                title="Softening surface (4500 → 300 N/m at 0.5 s): the duty n(t)",
                xlabel="t (s)",
                ylabel="n",
                markers=False,
            )
        )
        (out / "time_varying_error.svg").write_text(
            line_chart(
                [(name, t, list(1e3 * (tr["position"] - tr["reference"])[:-1])) for name, tr in traces["runs"].items()],
                title="Softening surface: the error x − x_r along n̂",
                xlabel="t (s)",
                ylabel="mm",
                markers=False,
            )
        )
        files += ["time_varying_n.svg", "time_varying_error.svg"]
    return files


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="output folder (created)")
    ap.add_argument("--quick", action="store_true", help="a reduced set (about 1 min)")
    ap.add_argument("--workers", type=int, default=None, help="processes (default: every core)")
    args = ap.parse_args()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    if args.quick:
        map_k = [10.0, 300.0, 1500.0, 2600.0, 3200.0]
        duties = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
        px.FIXED_STIFFNESSES[:] = [10.0, 1500.0, 3200.0]
        px.DUTIES[:] = duties
        adapt_k, seeds = [10.0, 1500.0, 3200.0], px.FRESH_SEEDS[:2]
    else:
        map_k, duties = px.MAP_STIFFNESSES, px.DUTIES
        adapt_k, seeds = px.ADAPTIVE_STIFFNESSES, px.FRESH_SEEDS
    m = px.optimal_map(map_k, duties, workers=args.workers, progress=progress("optimal-n map"))
    (out / "map.csv").write_text(px.map_csv(m))
    map_path = str((out / "map.csv").resolve())
    fixed_claims = px.fixed_duty_claims(m)
    a = px.adaptive(m["best"], map_path, adapt_k, seeds, workers=args.workers, progress=progress("adaptive"))
    adapt_claims = px.adaptive_claims(a)
    tv = None
    traces = None
    if not args.quick:
        tv = px.time_varying(map_path, workers=args.workers, progress=progress("time-varying"))
        traces = {"runs": {}}
        for name, c in {
            "impedance": px.duty_controller(0.0),
            "admittance": px.duty_controller(1.0),
            "map (knows k_e)": {"kind": "hybrid", "policy": "map", "map": map_path},
            "network (transferred)": px.network_controller(),
            "network (tuned)": px.tuned_controller(),
            "estimated map": px.estimated_controller(map_path),
        }.items():
            sc = pc.scenario(px.TIME_VARYING, c, step=px.STEP, duration=3.0, seed=px.FRESH_SEEDS[0])
            r = pc.run(sc, 0, noise_seed=px.FRESH_SEEDS[0], stiffness=pc.profile(px.TIME_VARYING))
            traces["runs"][name] = {"duty": r.duty, "position": r.position, "reference": r.reference}
            traces["t"] = list(r.t)
    sys.stderr.write("checks (transfer, posture) ...\n")
    chk = px.checks(duration=4.0 if args.quick else 10.0)
    chk_claims = px.check_claims(chk)
    two_link = px.two_link_map()
    seconds = time.perf_counter() - start
    files = ["fixed_n.svg", "optimal_n.svg"] + (["time_varying_n.svg", "time_varying_error.svg"] if traces else [])

    lines = [
        "# The 7-DOF arm in MuJoCo: impadm's task-space hybrid controller",
        "",
        "impadm's `TaskController` (docs/MODEL.md §18) on a Franka-Panda-like arm written from",
        "published parameters (`mujoco/impadm_mujoco/panda.py`, docs/MUJOCO.md), pressing with a",
        "tool on a compliant surface inclined at 45° (a MuJoCo tendon spring along its normal).",
        "Each 1 ms sample the controller gets what a real arm's interface gives (q, q̇, the tool",
        "pose and Jacobian, J̇q̇, the mass matrix, Coriolis and gravity torques) with the 2-link",
        "experiments' model error (M̂ = 0.8 M, ĝ = 0.9 g), and the measured wrench (2 ms late,",
        "σ = 1 N); the drive's joint servo has k_p = 1e6 N m/rad. The command is a 0.2 m step",
        "along the surface normal; J = ½∫(x − x_r)² dt along it. The policies: the 2-link arm's",
        "network (`weights/arm`) unchanged; the same network fine-tuned on this arm's MuJoCo runs",
        "(`mujoco/weights/panda`: CMA-ES through `impadm.TrainSession`, 4 stiffnesses, noise seed 1); the",
        "estimated map reading this arm's own optimal-n map (noise seed 1); all evaluated on seeds",
        f"{', '.join(map(str, seeds))}.",
        "",
        f"{'Quick run (reduced set). ' if args.quick else ''}Wall time {seconds:.0f} s.",
        "",
        "## 1. Fixed duty cycles and the optimal n",
        "",
        "![J against n](fixed_n.svg)",
        "",
        "![best n against k_e](optimal_n.svg)",
        "",
        "| k_e (N/m) | " + " | ".join(f"n = {n:g}" for n in m["duties"]) + " | best n | 2-link best n |",
        "|---|" + "---|" * (len(m["duties"]) + 2),
    ]
    for ke in m["stiffnesses"]:
        near = min(two_link, key=lambda k: abs(k - ke))
        lines.append(f"| {ke:g} | " + " | ".join(fmt(m["cost"][ke][n]) for n in m["duties"]) + f" | {m['best'][ke]:g} | {two_link[near]:g} |")
    lines.append("")
    claims_table(lines, fixed_claims)
    lines += [
        "## 2. Adaptive policies on fresh seeds",
        "",
        "Median J over the seeds (min – max); n̄ the mean duty; counts of seeds where the policy",
        "beats both pure controllers / the best fixed n (the 7-DOF map's, at the nearest mapped",
        "stiffness, on the same seeds). 5000 N/m is beyond every map and training set.",
        "",
        "| k_e (N/m) | " + " | ".join(a["controllers"]) + " |",
        "|---|" + "---|" * len(a["controllers"]),
    ]
    for row in a["rows"]:
        cells = []
        for name in a["controllers"]:
            c = row["controllers"][name]
            cell = f"{fmt(c['median'])} ({fmt(c['min'])} – {fmt(c['max'])}), n̄ {c['mean_duty']:.2f}"
            if "beats_both_pure" in c:
                cell += f"; {c['beats_both_pure']}/{len(a['seeds'])} both, {c['beats_best_fixed']}/{len(a['seeds'])} best n"
            if name == "best fixed n":
                cell += f" (n = {row['best_n']:g})"
            cells.append(cell)
        lines.append(f"| {row['stiffness']:g} | " + " | ".join(cells) + " |")
    lines.append("")
    claims_table(lines, adapt_claims)
    if tv:
        lines += [
            "## 3. A surface that softens (4500 → 300 N/m, figs 6.14–6.15's profile)",
            "",
            "![n(t)](time_varying_n.svg)",
            "",
            "![error](time_varying_error.svg)",
            "",
            "| controller | median J | J per seed | n̄ |",
            "|---|---|---|---|",
        ]
        for name, r in tv["table"].items():
            lines.append(f"| {name} | {fmt(r['median'])} | {', '.join(fmt(c) for c in r['costs'])} | {r['mean_duty']:.2f} |")
        lines.append("")
    lines += [
        "## 4. Checks: the transfer and the posture",
        "",
        f"Hybrid n = {chk['duty']} at {chk['stiffness']:g} N/m; the posture over {chk['duration']:g} s (seed {chk['seed']}).",
        "",
    ]
    claims_table(lines, chk_claims)
    (out / "index.md").write_text("\n".join(lines) + "\n")
    results = {
        "quick": args.quick,
        "seconds": seconds,
        "map": {"stiffnesses": m["stiffnesses"], "duties": m["duties"], "best": {str(k): v for k, v in m["best"].items()}, "cost": {str(k): {str(n): v for n, v in d.items()} for k, d in m["cost"].items()}},
        "fixed_claims": fixed_claims,
        "adaptive": a,
        "adaptive_claims": adapt_claims,
        "time_varying": tv,
        "checks": chk,
        "check_claims": chk_claims,
        "plots": files,
    }
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float))
    plots(out, m, two_link, traces)
    held = sum(c["holds"] for c in fixed_claims + adapt_claims + chk_claims)
    total = len(fixed_claims + adapt_claims + chk_claims)
    print(f"{out / 'index.md'}: {held} of {total} claims hold ({seconds:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
