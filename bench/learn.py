"""Learner benchmark: each stage of lab.learn next to the reference libraries doing the same
work, in the same run, threads pinned to 1 for all (threadpoolctl). Prints one JSON line.

Workload (paper sized): 10 twist demonstrations of 75-93 samples x 6 channels at 10 Hz with
tremor and spikes; a 3-D approach demonstration, 50 basis functions, 1000-step rollouts
(dt = 1 ms, tau = 1 s), six candidates (one ellipsoid obstacle). Times are the best of
``REPEAT`` runs, in ms of CPU time (``time.process_time``: on a shared machine the wall
clock measures the load). The GMM/BIC scan is timed with 1 and ``N_INIT`` initialisations per K
against scikit-learn's with as many (``n_init``), and the ratio is taken in the same run.

``--scenarios``: instead, the BIC gap to scikit-learn's multi-start on every shipped
scenario's twist data (what ``learn_twist`` hands to the scan), per K, for 1 and ``N_INIT``
initialisations (negative: our BIC is lower, i.e. better).
"""

from __future__ import annotations

import os

for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_k, "1")  # before numpy: threadpoolctl misses libraries loaded later

import importlib  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from threadpoolctl import threadpool_limits  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from lab.learn import (  # noqa: E402
    DMP,
    Superquadric,
    align_to_reference,
    equidistant_delete,
    gmr,
    learn_twist,
    make_field,
    plan_candidates,
    remove_spikes,
    select_by_bic,
    unwrap_angles,
)
from lab.learn.dtw import dtw_batch, dtw_batch_numpy, standardise  # noqa: E402
from lab.learn.gmm import N_INIT  # noqa: E402
from lab.learn.potentials import FIELD_METHODS  # noqa: E402
from lab.scenario import Potentials  # noqa: E402

REPEAT = 5
GMM_TOL = 1e-4  # select_by_bic's default; scikit-learn's own default is 1e-3


def best_ms(fn, repeat: int = REPEAT, warm: bool = True) -> float:
    if warm:
        fn()
    ts = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        ts.append(time.process_time() - t0)
    return round(1e3 * min(ts), 3)


def twist_demos(rng: np.random.Generator) -> list[np.ndarray]:
    demos = []
    for _ in range(10):
        n = int(rng.integers(75, 94))
        s = np.linspace(0, 1, n)
        p = 3 * s**2 - 2 * s**3
        X = np.column_stack(
            [
                0.4 + 0.003 * np.sin(2 * np.pi * s),
                0.1 + 0.002 * s,
                0.3 - 0.003 * p,
                np.pi - 0.05 + 0.02 * np.sin(np.pi * s),
                0.01 * np.cos(np.pi * s),
                np.pi - 0.3 + np.deg2rad(300) * p,
            ]
        )
        X += rng.normal(0, 1, X.shape) * [3e-4, 3e-4, 3e-4, 4e-3, 4e-3, 4e-3]
        X[rng.integers(5, n - 5), 5] += 0.5
        X[:, 3:] = (X[:, 3:] + np.pi) % (2 * np.pi) - np.pi
        demos.append(X)
    return demos


def approach_demo() -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(0.0, 1.0, 101)
    s = t
    y0, g = np.array([-0.45, 0.30, 0.60]), np.array([-0.68226, 0.07435, 0.36378])
    Y = y0 + np.outer(10 * s**3 - 15 * s**4 + 6 * s**5, g - y0)
    Y[:, 2] += 0.08 * 64 * s**3 * (1 - s) ** 3
    return t, Y


def mp_modules():
    """movement_primitives' DMP and coupling-term modules (the references)."""
    return (
        importlib.import_module("movement_primitives.dmp._dmp"),
        importlib.import_module("movement_primitives.dmp._coupling_terms"),
    )


def scenario_twist_data() -> dict[str, np.ndarray]:
    """The standardised (t, pose) data each shipped scenario's twist scan sees.

    Taken from the real pipeline (``prepare_skill``) by wrapping the scan ``learn_twist`` calls,
    so it is exactly what a run fits.
    """
    import lab.learn.twist as twist_module
    from lab.pipeline import prepare_skill
    from lab.scenario import load_scenario

    seen: list[np.ndarray] = []
    scan = twist_module.select_by_bic

    def spy(Z, **kw):
        seen.append(np.array(Z))
        return scan(Z, **kw)

    twist_module.select_by_bic = spy
    try:
        out = {}
        for f in sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.yaml")):
            prepare_skill(load_scenario(f))
            out[f.stem] = seen[-1]
        return out
    finally:
        twist_module.select_by_bic = scan


def scenario_gaps() -> dict[str, object]:
    """Per scenario and K: our BIC minus scikit-learn's ``n_init = N_INIT`` BIC, and times."""
    from sklearn.mixture import GaussianMixture

    out: dict[str, object] = {"schema": "screwlab.bench.learn_gaps/1", "unit": "BIC, ms"}
    with threadpool_limits(1):
        for name, Z in scenario_twist_data().items():
            t0 = time.process_time()
            sk = {
                k: GaussianMixture(
                    k,
                    covariance_type="full",
                    n_init=N_INIT,
                    tol=GMM_TOL,
                    reg_covar=1e-6,
                    random_state=0,
                )
                .fit(Z)
                .bic(Z)
                for k in range(1, 9)
            }
            t_sk = time.process_time() - t0
            row: dict[str, object] = {"n": len(Z), "sklearn_K": min(sk, key=sk.get)}
            for n_init in (1, N_INIT):
                t0 = time.process_time()
                model, curve = select_by_bic(Z, 8, rng=0, n_init=n_init)
                t_ours = time.process_time() - t0
                row[f"{n_init}init"] = {
                    "K": model.n_components,
                    "bic_minus_sklearn": {k: round(curve[k] - sk[k], 2) for k in curve},
                    "ms": round(1e3 * t_ours, 1),
                    "speedup_vs_sklearn": round(t_sk / t_ours, 1),
                }
            row["sklearn_ms"] = round(1e3 * t_sk, 1)
            out[name] = row
    return out


def main() -> None:
    if "--scenarios" in sys.argv[1:]:
        print(json.dumps(scenario_gaps()))
        return
    out: dict[str, object] = {"schema": "screwlab.bench.learn/1", "unit": "ms", "threads": 1}
    rng = np.random.default_rng(0)
    demos = twist_demos(rng)
    L = min(len(d) for d in demos)
    t_ap, Y_ap = approach_demo()
    ob = Superquadric(Y_ap[50] + [0.0, 0.0, -0.02], [0.05, 0.05, 0.04])
    with threadpool_limits(1):
        # ---- preprocessing
        def pre():
            return [
                equidistant_delete(remove_spikes(unwrap_angles(d, slice(3, 6))).X, L) for d in demos
            ]

        cut = pre()
        out["preprocess"] = best_ms(pre)
        # ---- DTW: ten warping paths onto the mean
        mu, sd = standardise(cut)
        Z = (np.stack(cut) - mu) / sd
        ref = Z.mean(axis=0)
        out["dtw_10_paths"] = best_ms(lambda: dtw_batch(Z, ref))
        out["dtw_10_paths_numpy_reference"] = best_ms(lambda: dtw_batch_numpy(Z, ref))
        from dtaidistance import dtw_ndim

        out["ref_dtaidistance_10_paths"] = best_ms(
            lambda: [dtw_ndim.warping_path(z, ref, use_c=True) for z in Z]
        )
        aligned = align_to_reference(cut)
        out["dtw_align_2_iter"] = best_ms(lambda: align_to_reference(cut))
        # ---- GMM BIC scan: K = 1..8, the same data, tolerance and regulariser for both
        t = np.arange(L) * 0.1
        data = np.concatenate([np.column_stack([t, a]) for a in aligned])
        data = (data - data.mean(0)) / data.std(0)
        from sklearn.mixture import GaussianMixture

        def sk_scan(n_init):
            return [
                GaussianMixture(
                    k,
                    covariance_type="full",
                    n_init=n_init,
                    tol=GMM_TOL,
                    reg_covar=1e-6,
                    random_state=0,
                )
                .fit(data)
                .bic(data)
                for k in range(1, 9)
            ]

        for n_init in (1, N_INIT):
            ours = best_ms(lambda n_init=n_init: select_by_bic(data, 8, rng=0, n_init=n_init), 3)
            # once, cold: on this machine one scikit-learn scan takes seconds to minutes
            # (mostly scipy's solve_triangular), and it has no first-call cost to warm away
            ref = best_ms(lambda n_init=n_init: sk_scan(n_init), 1, warm=False)
            out[f"gmm_bic_k1_8_{n_init}init"] = ours
            out[f"ref_sklearn_bic_k1_8_{n_init}init"] = ref
            out[f"gmm_bic_speedup_vs_sklearn_{n_init}init"] = round(ref / ours, 2)
        model, _ = select_by_bic(data, 8, rng=0, n_init=N_INIT)
        # ---- GMR at 75 queries with covariance
        xq = data[:L, 0]  # the 75 standardised sample times
        out["gmr_75q"] = best_ms(lambda: gmr(model, xq))
        from gmr import GMM

        ref_gmm = GMM(model.n_components, model.weights_, model.means_, model.covariances_)
        out["ref_gmr_pkg_75q"] = best_ms(lambda: [ref_gmm.condition([0], [x]).to_mvn() for x in xq])
        out["learn_twist_total"] = best_ms(lambda: learn_twist(demos, rng=0), 3)
        # ---- DMP
        out["dmp_fit"] = best_ms(lambda: DMP(n_basis=50, K=1050.0).fit(t_ap, Y_ap))
        dmp = DMP(n_basis=50, K=1050.0).fit(t_ap, Y_ap)
        out["dmp_rollout_1000_none"] = best_ms(lambda: dmp.rollout(dt=0.001, t_end=0.999))
        table2 = Potentials().as_dicts()
        for m in FIELD_METHODS:
            f = make_field(m, [ob], table2[m])
            out[f"dmp_rollout_1000_{m}"] = best_ms(
                lambda f=f: dmp.rollout(dt=0.001, t_end=0.999, coupling=f)
            )
        dt_c = dmp.settle_time() / 999  # six settled candidates of 1000 steps each
        out["plan_6_candidates_1000_steps"] = best_ms(
            lambda: plan_candidates(dmp, Y_ap[0], Y_ap[-1], [ob], table2, dt=dt_c)
        )
        out["learner_stage_total"] = round(
            out["learn_twist_total"] + out["dmp_fit"] + out["plan_6_candidates_1000_steps"], 3
        )
        # ---- reference DMPs
        import pydmps

        d = pydmps.dmp_discrete.DMPs_discrete(n_dmps=3, n_bfs=50, dt=0.001)
        d.imitate_path(Y_ap.T)

        def pyd(field=None):
            d.reset_state()
            if field is None:
                return d.rollout(timesteps=1000)
            for _ in range(1000):
                y = d.step(external_force=field(d.y, d.dy))[0]
            return y

        out["ref_pydmps_rollout_1000"] = best_ms(pyd, 3)
        try:
            mpd, mpc = mp_modules()
            m = mpd.DMP(3, execution_time=1.0, dt=0.001, n_weights_per_dim=50, int_dt=0.001)
            m.imitate(t_ap, Y_ap)
            out["ref_mp_rollout_1000"] = best_ms(lambda: m.open_loop(step_function="rk4"), 3)
            ct = mpc.CouplingTermObstacleAvoidance3D(ob.center)
            out["ref_mp_rollout_1000_steering"] = best_ms(
                lambda: m.open_loop(step_function="rk4", coupling_term=ct), 2
            )
            out["ref_pydmps_rollout_1000_steering"] = best_ms(
                lambda: pyd(lambda y, dy: mpc.obstacle_avoidance_acceleration_3d(y, dy, ob.center)),
                2,
            )
        except ImportError as e:  # pragma: no cover - reference library missing
            out["ref_mp_error"] = str(e)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
