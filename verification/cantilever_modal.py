"""First bending mode of the oscillating plate of scenes/oscillating_plate.toml (docs/theory.md §19).

2D plane strain (scene: dimension = 2, plane = "strain"), free span x in [clamp_x, length]
(from the scene's initial_velocity table), thickness = body box height. The clamp is modelled as
u = 0 (both components) on the edge x = clamp_x; the clamp block x < clamp_x of the SPH scene is
not meshed (it is rigidly held there). Generalised eigenproblem K phi = omega^2 M phi on
biquadratic quadrilaterals, solved by scipy eigsh with shift-invert (sigma = 0), on 5 uniform
meshes with h halving; generalised Richardson extrapolation from the three finest.

Writes reference/cantilever_modal.csv: mesh_h,dofs,period_s,wall_s.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # before numpy: one core (the other builds Rust)

import json
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as sla
from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, MeshQuad, asm
from skfem.helpers import dot
from skfem.models.elasticity import linear_elasticity

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vonmises_fem as vf  # noqa: E402

ELEMENTS_THROUGH_THICKNESS = [2, 4, 8, 16, 32]
INTORDER_2D = 4
KL = 1.875  # docs/theory.md (19.3) (first root of cos kL cosh kL = -1 is 1.8751041)


def geometry(scene):
    body = vf.body_of(scene)
    iv = body["initial_velocity"]
    x0 = float(iv["clamp_x"])
    L = float(iv["length"])
    ylo, yhi = body["shape"]["min"][1], body["shape"]["max"][1]
    assert abs((body["shape"]["max"][0] - x0) - L) < 1e-12, "free span must end at the body end"
    return x0, L, float(ylo), float(yhi)


def thin_plate_period(mat, H, L, kL=KL):
    k = kL / L
    w2 = mat.E * H ** 2 * k ** 4 / (12 * mat.density * (1 - mat.nu ** 2))
    return 2 * np.pi / np.sqrt(w2), np.sqrt(w2)


def solve(scene, ny, n_modes=3):
    t0 = time.perf_counter()
    mat = vf.Material.from_scene(scene)
    assert scene.get("plane", "strain") == "strain"
    x0, L, ylo, yhi = geometry(scene)
    H = yhi - ylo
    h = H / ny
    nx = int(round(L / h))
    mesh = MeshQuad.init_tensor(np.linspace(x0, x0 + L, nx + 1), np.linspace(ylo, yhi, ny + 1))
    ib = Basis(mesh, ElementVector(ElementQuad2()), intorder=INTORDER_2D)
    K = asm(linear_elasticity(mat.lam, mat.G), ib)      # plane strain with the 3D Lame constants
    rho = mat.density

    @BilinearForm
    def mass(u, v, w):
        return rho * dot(u, v)

    M = asm(mass, ib)
    D = ib.get_dofs(lambda x: np.isclose(x[0], x0)).all()
    I = ib.complement_dofs(D)
    Kc, Mc = K[I][:, I], M[I][:, I]
    w2, _ = sla.eigsh(Kc, k=n_modes, M=Mc, sigma=0.0, which="LM")
    w = np.sqrt(np.sort(w2))
    return dict(h=h, nx=nx, ny=ny, dofs=ib.N, free=int(I.size), omega=w,
                period=2 * np.pi / w[0], wall=time.perf_counter() - t0)


def main(levels=ELEMENTS_THROUGH_THICKNESS, write=True):
    timer = vf.Timer()
    scene = vf.load_scene("oscillating_plate")
    mat = vf.Material.from_scene(scene)
    x0, L, ylo, yhi = geometry(scene)
    H = yhi - ylo
    res = [solve(scene, ny) for ny in levels]
    T_rich, p = (vf.richardson([r["h"] for r in res], [r["period"] for r in res]) if len(res) >= 3
                 else (float("nan"), float("nan")))
    T_thin, w_thin = thin_plate_period(mat, H, L)
    fine = res[-1]
    for r in res:
        print(f"h = {r['h'] * 1e3:.3f} mm ({r['nx']}x{r['ny']}), dofs {r['dofs']}: "
              f"T = {r['period']:.8f} s, omega = {r['omega'][0]:.6f} rad/s, {r['wall']:.2f} s")
    print(f"Richardson T = {T_rich:.8f} s (p = {p:.2f}); thin plate T = {T_thin:.6f} s")
    if write:
        params = mat.parameters()
        params.update(clamp_x=x0, length=L, thickness=H, body_min=[x0, ylo], body_max=[x0 + L, yhi],
                      plane="strain")
        meta = dict(
            script="verification/cantilever_modal.py", scene=scene["_path"],
            mesh=f"uniform ElementQuad2 grids of the free span, {[(r['nx'], r['ny']) for r in res]} "
                 f"(nx x ny) elements",
            element=f"ElementVector(ElementQuad2) (9-node biquadratic), intorder={INTORDER_2D}",
            tolerances="scipy.sparse.linalg.eigsh shift-invert sigma=0, default tol (machine "
                       "precision), 3 modes",
            wall_time_s=timer())
        vf.write_csv(
            vf.OUT / "cantilever_modal.csv", meta, params,
            ["mesh_h", "dofs", "period_s", "wall_s"],
            [(r["h"], r["dofs"], r["period"], r["wall"]) for r in res],
            [
                "model: 2D plane strain, free span only; clamp = u_x = u_y = 0 on the edge "
                f"x = {x0:g} m (the SPH clamp block x < {x0:g} is held fixed and not meshed)",
                f"finest_period_s: {fine['period']:.10f} (h = {fine['h']:g} m, "
                f"omega = {fine['omega'][0]:.8f} rad/s)",
                f"richardson_period_s: {T_rich:.10f} (observed order p = {p:.2f}, three finest meshes)",
                f"finest_distance_from_richardson: {abs(fine['period'] - T_rich) / T_rich:.2e}",
                f"thin_plate_period_s: {T_thin:.6f} (omega^2 = E H^2 k^4 / (12 rho (1 - nu^2)), "
                f"kL = {KL}, omega = {w_thin:.4f} rad/s)",
                f"fem_vs_thin_plate: {(T_rich - T_thin) / T_thin * 100:+.2f} % (shear deformation "
                f"and the clamp make the 2D plate softer than Euler-Bernoulli with L/H = "
                f"{L / H:g})",
                "higher modes at the finest mesh (rad/s): " + json.dumps(
                    [round(float(v), 6) for v in fine["omega"]]),
            ])
    return res, T_rich


if __name__ == "__main__":
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", type=int, nargs="*", default=ELEMENTS_THROUGH_THICKNESS,
                    help="elements through the thickness per mesh (default 2 4 8 16 32)")
    main(levels=ap.parse_args().meshes)
