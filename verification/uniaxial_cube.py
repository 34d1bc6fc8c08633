"""Uniaxial compression of the cube of scenes/uniaxial_cube_<law>.toml (docs/theory.md §19, (19.1)).

Symmetry planes x = min, y = min, z = min (normal displacement zero); the top face z = max gets a
prescribed z displacement only (it slides freely), to 5 % compressive engineering strain in equal
increments. The state is homogeneous, so the FEM must reproduce the closed form of the hardening
law to solver tolerance (radial return is exact for a fixed stress direction).

Writes reference/uniaxial_cube_<law>.csv: strain,stress_fem,stress_closed_form (compression
positive, Pa). Usage: python verification/uniaxial_cube.py [power linear perfect] [--steps N]
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # before numpy: one core (the other builds Rust)

import argparse
import sys

import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
import vonmises_fem as vf  # noqa: E402

FINAL_STRAIN = 0.05
ELEMENTS_PER_AXIS = 2


def closed_form_stress(mat: vf.Material, eps):
    """Uniaxial-stress flow curve: eps = sigma/E + ep(sigma)."""
    if mat.E * eps <= mat.sy:
        return mat.E * eps
    if mat.law == "perfect":
        return mat.sy
    return brentq(lambda s: s / mat.E + mat.plastic_strain_of_flow_stress(s) - eps,
                  mat.sy, mat.E * eps, xtol=1e-14 * mat.sy, rtol=1e-15, maxiter=200)


def run(law: str, steps: int = 100, write: bool = True, verbose: bool = False):
    timer = vf.Timer()
    scene = vf.load_scene(f"uniaxial_cube_{law}")
    mat = vf.Material.from_scene(scene)
    body = vf.body_of(scene)
    lo = np.array(body["shape"]["min"], float)
    hi = np.array(body["shape"]["max"], float)
    L = hi - lo
    axes = [np.linspace(lo[d], hi[d], ELEMENTS_PER_AXIS + 1) for d in range(3)]
    mesh = vf.MeshHex.init_tensor(*axes)
    solid = vf.Solid3D(mesh, mat)
    X = solid.doflocs
    tol = 1e-9 * L.max()
    sym = [3 * np.where(np.abs(X[d] - lo[d]) < tol)[0] + d for d in range(3)]
    top = 3 * np.where(np.abs(X[2] - hi[2]) < tol)[0] + 2
    dofs_D = np.concatenate(sym + [top])
    free = np.setdiff1d(np.arange(solid.ndofs), dofs_D)
    u = np.zeros(solid.ndofs)
    f0, K0, _ = solid.evaluate(u)
    solver = vf.FreeDofSolver(K0, free)
    fK = (f0, K0)
    area = L[0] * L[1]
    rows = [(0.0, 0.0, 0.0)]
    iters = []
    for k in range(1, steps + 1):
        eps = FINAL_STRAIN * k / steps
        uD = np.zeros(dofs_D.size)
        uD[-top.size:] = -eps * L[2]
        u, f, K, it = vf.newton_step(solid, u, dofs_D, uD, solver, fK=fK, verbose=verbose)
        fK = (f, K)
        iters.append(it)
        stress = -f[top].sum() / area          # compression positive
        rows.append((eps, stress, closed_form_stress(mat, eps)))
    rows = np.array(rows)
    rel = np.abs(rows[1:, 1] - rows[1:, 2]) / np.abs(rows[1:, 2])
    max_rel = float(rel.max())
    # the state must be homogeneous: spread of axial stress over the quadrature points
    spread = float(np.ptp(solid.sigma[..., 2]) / np.abs(solid.sigma[..., 2]).mean())
    wall = timer()
    if write:
        params = mat.parameters()
        params.update(body_min=lo.tolist(), body_max=hi.tolist(), final_strain=FINAL_STRAIN)
        meta = dict(
            script="verification/uniaxial_cube.py", scene=scene["_path"],
            mesh=f"{ELEMENTS_PER_AXIS}x{ELEMENTS_PER_AXIS}x{ELEMENTS_PER_AXIS} uniform hexahedra "
                 f"on the scene's body box; {steps} equal strain increments to "
                 f"{FINAL_STRAIN:g} compressive engineering strain",
            element=f"ElementHex2 (27-node triquadratic), intorder={vf.INTORDER} (3x3x3 Gauss)",
            tolerances=vf.TOLERANCE_TEXT, wall_time_s=wall)
        vf.write_csv(
            vf.OUT / f"uniaxial_cube_{law}.csv", meta, params,
            ["strain", "stress_fem", "stress_closed_form"], rows,
            extra_comments=[
                "boundary: u_x=0 on x=min, u_y=0 on y=min, u_z=0 on z=min; top z=max: u_z "
                "prescribed only (free to slide); stress = top reaction / area, compression positive",
                "closed form: sigma = E*eps (elastic), else eps = sigma/E + ep(sigma) with the "
                "scene's hardening law (perfect: sigma = yield_stress)",
                f"max_relative_error_fem_vs_closed_form: {max_rel:.3e}",
                f"homogeneity (ptp/mean of sigma_zz over quadrature points at the end): {spread:.3e}",
                f"newton_iterations_per_increment: min {min(iters)} max {max(iters)}",
            ])
    return dict(law=law, max_rel=max_rel, wall=wall, rows=rows, spread=spread)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("laws", nargs="*", default=["power", "linear", "perfect"])
    ap.add_argument("--steps", type=int, default=100)
    a = ap.parse_args()
    for law in a.laws:
        r = run(law, a.steps)
        print(f"uniaxial_cube_{law}: max rel error {r['max_rel']:.2e}, "
              f"final stress {r['rows'][-1, 1]:.6e} Pa, wall {r['wall']:.1f} s")


if __name__ == "__main__":
    main()
