"""Check the FEM and the committed references (one command, a few minutes on one core).

    verification/.venv/bin/python verification/check_references.py [--skip-punch]

1. Tests of the FEM itself: elastic patch test on a distorted 27-node hex mesh, symmetry of the
   consistent tangent and agreement with a finite-difference derivative of the internal force in
   a plastic state, the uniaxial cube against the closed form (all three hardening laws).
2. Reruns the coarsest case of every reference problem and compares with the numbers recorded in
   reference/ (the coarsest row of each convergence table, the cantilever's coarsest mesh,
   the uniaxial curves) within RTOL.

Exits non-zero on any failure.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # before numpy: one core (the other builds Rust)

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vonmises_fem as vf  # noqa: E402

RTOL_REFERENCE = 1e-6   # rerun vs recorded (Newton tolerance 1e-9; same schedule and mesh)
RTOL_CLOSED_FORM = 1e-8  # uniaxial cube FEM vs closed form
FAIL = []


def check(name, ok, detail=""):
    print(f"{'PASS' if ok else 'FAIL'}  {name}  {detail}", flush=True)
    if not ok:
        FAIL.append(name)


def distorted_mesh():
    m = vf.MeshHex.init_tensor(*[np.linspace(0, 1, 4)] * 3)
    p = m.p.copy()
    rng = np.random.default_rng(1)
    inner = np.all((p > 1e-9) & (p < 1 - 1e-9), axis=0)
    p[:, inner] += 0.08 * rng.uniform(-1, 1, (3, inner.sum()))
    return vf.MeshHex(p, m.t)


def test_patch():
    scene = vf.load_scene("uniaxial_cube_power")
    mat = vf.Material.from_scene(scene)
    s = vf.Solid3D(distorted_mesh(), mat)
    A = np.array([[1.0, 2.0, 3.0], [0.5, -1.0, 2.0], [1.0, 1.0, -2.0]]) * 1e-5  # elastic
    X = s.doflocs
    u = np.concatenate([A @ X]).T.ravel()         # u[3s + c] = (A X)_c at dof s
    f, K, trial = s.evaluate(u)
    onb = np.any(np.isclose(X, 0) | np.isclose(X, 1), axis=0)
    inner = np.where(~onb)[0]
    r = np.abs(f.reshape(-1, 3)[inner]).max() / np.abs(f).max()
    check("patch test: interior residual of a linear field, distorted Hex2 mesh", r < 1e-12,
          f"(rel {r:.1e})")
    eps = trial[0]
    e_exact = np.array([A[0, 0], A[1, 1], A[2, 2], (A[1, 2] + A[2, 1]) / vf.SQ2,
                        (A[2, 0] + A[0, 2]) / vf.SQ2, (A[0, 1] + A[1, 0]) / vf.SQ2])
    de = np.abs(eps - e_exact).max() / np.abs(e_exact).max()
    check("patch test: constant strain at every quadrature point", de < 1e-12, f"(rel {de:.1e})")


def test_tangent():
    scene = vf.load_scene("punch_offset")
    mat = vf.Material.from_scene(scene)
    s = vf.Solid3D(vf.MeshHex.init_tensor(*[np.linspace(0, 1e-3, 3)] * 3), mat)
    rng = np.random.default_rng(2)
    X = s.doflocs
    # a smooth deformation that yields most points, plus a committed plastic history
    u0 = np.stack([4e-6 * X[2] / 1e-3 * 1e3 * X[0], -3e-6 * np.sin(3e3 * X[1]), -5e-6 * X[2] / 1e-3 * 1e0],
                  axis=1).ravel()
    f, K, trial = s.evaluate(u0)
    s.commit(trial)
    u = u0 * 1.3 + 2e-7 * rng.standard_normal(u0.size)
    f, K, trial = s.evaluate(u)
    frac = trial[4].mean()
    sym = abs(K - K.T).max() / abs(K).max()
    check("consistent tangent is symmetric", sym < 1e-12, f"(rel {sym:.1e}, plastic fraction {frac:.2f})")
    du = rng.standard_normal(u.size)
    du *= 1e-4 * np.abs(u).max() / np.abs(du).max()
    fp, _, _ = s.evaluate(u + du, tangent=False)
    fm, _, _ = s.evaluate(u - du, tangent=False)
    fd = (fp - fm) / 2
    err = np.linalg.norm(fd - K @ du) / np.linalg.norm(fd)
    check("consistent tangent matches the finite-difference derivative of f_int", err < 1e-5,
          f"(rel {err:.1e}, plastic fraction {frac:.2f})")


def test_uniaxial():
    import uniaxial_cube as uc
    for law in ("power", "linear", "perfect"):
        r = uc.run(law, write=False)
        check(f"uniaxial cube ({law}): FEM = closed form", r["max_rel"] < RTOL_CLOSED_FORM,
              f"(max rel {r['max_rel']:.1e})")
        _, cols, rows = vf.read_csv(vf.REFERENCE / f"uniaxial_cube_{law}.csv")
        ref = np.array(rows, float)
        d = np.abs(ref[:, 1] - r["rows"][:, 1]).max() / np.abs(ref[:, 1]).max()
        check(f"uniaxial cube ({law}): rerun = reference/uniaxial_cube_{law}.csv",
              d < RTOL_REFERENCE, f"(max rel {d:.1e})")


def test_cantilever():
    import cantilever_modal as cm
    scene = vf.load_scene("oscillating_plate")
    _, cols, rows = vf.read_csv(vf.REFERENCE / "cantilever_modal.csv")
    ref = np.array(rows, float)
    i = np.argmax(ref[:, 0])
    h = ref[i, 0]
    H = scene["bodies"][0]["shape"]["max"][1] - scene["bodies"][0]["shape"]["min"][1]
    r = cm.solve(scene, int(round(H / h)))
    d = abs(r["period"] - ref[i, 2]) / ref[i, 2]
    check(f"cantilever coarsest mesh (h = {h:g} m): period = reference", d < RTOL_REFERENCE,
          f"(T = {r['period']:.8f} s, rel {d:.1e})")


def test_punch(name):
    import punch
    _, cols, rows = vf.read_csv(vf.REFERENCE / f"{name}_convergence.csv")
    row = next(r for r in rows if r[0] == "level1")
    zone_cols = [c for c in cols if c.startswith("plastic_volume_fraction_at_")]
    scene = vf.load_scene(name if name != "punch_centred_quarter" else "punch_centred_quarter")
    geo = punch.Geometry(scene, reduce=True)
    r = punch.solve(geo, 1, verbose=False)
    F_ref = float(row[cols.index("force_at_final_depth_N")])
    d = abs(r["force"][-1] - F_ref) / F_ref
    check(f"{name} level 1: force at final depth = reference", d < RTOL_REFERENCE,
          f"(F = {r['force'][-1]:.6e} N, rel {d:.1e}, {r['wall']:.0f} s)")
    for c in zone_cols:
        depth = float(c.split("_at_")[1][:-2]) * 1e-6
        v = float(np.interp(depth, r["depth"], r["pvf"]))
        vr = float(row[cols.index(c)])
        check(f"{name} level 1: {c} = reference", abs(v - vr) <= RTOL_REFERENCE * max(vr, 1e-3),
              f"({v:.6f} vs {vr:.6f})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-punch", action="store_true")
    a = ap.parse_args()
    t = vf.Timer()
    test_patch()
    test_tangent()
    test_uniaxial()
    test_cantilever()
    if not a.skip_punch:
        for name in ("punch_offset", "punch_centred_quarter"):
            test_punch(name)
    n = len(FAIL)
    print(f"{t():.0f} s")
    print(f"checks: {n} failed" if n else "checks: all passed")
    sys.exit(1 if n else 0)


if __name__ == "__main__":
    main()
