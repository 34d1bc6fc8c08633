"""Flat sticking punch on the aluminium block (docs/theory.md §19): quasi-static FEM references.

Scenes: punch_offset, punch_centred, punch_centred_quarter (scenes/*.toml). From each scene:
body box (min/max), footprint = the velocity boundary's region intersected with the top face,
punch velocity v, final depth |v|*end_time, material, symmetry planes.

Model: bottom face z = min fixed (u = 0); footprint on the top face with the whole displacement
prescribed, (0, 0, -d) (sticking contact); symmetry planes u_n = 0. Where the body and the
footprint are mirror symmetric about a plane (punch_offset: y = 5 mm; punch_centred: x = 5 mm and
y = 5 mm), the solve uses the half / quarter model, which is exact for this linear-geometry,
rate-independent problem; fields are mapped back to full-body positions by mirroring and forces
multiplied by the number of copies. punch_centred is also solved as a full model on the
coarser meshes to show that it reproduces the quarter (see its convergence table).

Meshes: tensor-product 27-node hexahedra, graded toward the footprint edges with the power map
x = a + (b-a) t^2 on each segment; level m multiplies every segment's element count by m, so the
meshes are self-similar (h ~ 1/m) and a generalised Richardson extrapolation applies.

Usage: python verification/punch.py [punch_offset] [punch_centred] [--levels 1 2 3]
       (punch_centred also writes punch_centred_quarter; PUNCH_CACHE=dir reuses coarse levels)
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # before numpy: one core (the other builds Rust)

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import vonmises_fem as vf  # noqa: E402

SCENES = ["punch_offset", "punch_centred", "punch_centred_quarter"]
# per-scene mesh levels (finest within ~10 min on one core) and full-model check levels
LEVELS = {"punch_offset": [1, 2, 3, 4], "punch_centred_quarter": [1, 2, 3, 4]}
FULL_CHECK_LEVELS = [1]             # punch_centred solved without symmetry reduction (agrees to 4e-15)
SEG_LEN = 1.5e-3                    # base element count of a segment: ceil(length / SEG_LEN)
Z_COUNT = 3                         # base element count through the thickness
GRADE_Q = 2.0
# depth schedule as fractions of the final depth: 1 % steps to 10 %, then coarser
DEPTH_FRACTIONS = [0.01 * k for k in range(1, 11)] + [0.12, 0.15, 0.20, 0.25, 0.30, 0.35, 0.40,
                                                       0.50, 0.60, 0.70, 0.80, 0.90, 1.00]
ZONE_CANDIDATE_FRACTIONS = [0.05, 0.08, 0.10, 0.15, 0.20, 0.25, 0.30]
LATTICE_SPACINGS = [1.0e-3, 0.5e-3, 0.25e-3]
ZONE_PVF_RANGE = (0.10, 0.60)
AXES = "xyz"


# ----------------------------------------------------------------------------- geometry
class Geometry:
    def __init__(self, scene: dict, reduce: bool = True):
        self.scene = scene
        body = vf.body_of(scene)
        self.lo = np.array(body["shape"]["min"], float)
        self.hi = np.array(body["shape"]["max"], float)
        vel = [b for b in scene["boundaries"] if b["type"] == "velocity"]
        assert len(vel) == 1, "one velocity boundary (the punch footprint) expected"
        reg = vel[0]["region"]
        self.v = np.array(vel[0]["velocity"], float)
        self.depth = float(np.linalg.norm(self.v) * scene["run"]["end_time"])
        self.fp_lo = np.maximum(np.array(reg["min"], float)[:2], self.lo[:2])
        self.fp_hi = np.minimum(np.array(reg["max"], float)[:2], self.hi[:2])
        assert reg["min"][2] <= self.hi[2] <= reg["max"][2], "footprint must touch the top face"
        self.sym = [(AXES.index(s["axis"]), float(s["position"])) for s in scene.get("symmetry", [])]
        # full footprint (mirrored across the scene's symmetry planes) for probe placement
        self.fp_full_lo, self.fp_full_hi = self.fp_lo.copy(), self.fp_hi.copy()
        for a, p in self.sym:
            if a < 2 and abs(self.fp_lo[a] - p) < 1e-12:
                self.fp_full_lo[a] = 2 * p - self.fp_hi[a]
        # symmetry reduction of the model
        self.reduction = []
        self.dlo, self.dhi = self.lo.copy(), self.hi.copy()
        if reduce:
            for a in range(2):
                c = 0.5 * (self.fp_lo[a] + self.fp_hi[a])
                if (abs(self.lo[a] + self.hi[a] - 2 * c) < 1e-12
                        and not any(s[0] == a for s in self.sym)):
                    self.reduction.append((a, c))
                    self.dlo[a] = c
        self.copies = 2 ** len(self.reduction)
        self.planes = self.sym + self.reduction

    def axis_nodes(self, a: int, m: int):
        lo, hi = self.dlo[a], self.dhi[a]
        if a == 2:
            return vf.graded_axis([lo, hi], [Z_COUNT * m], ["right"], GRADE_Q)
        edges = [e for e in (self.fp_lo[a], self.fp_hi[a]) if lo + 1e-12 < e < hi - 1e-12]
        pts = sorted(set([lo, hi] + edges))
        if len(edges) == 2:
            pts = sorted(pts + [0.5 * (edges[0] + edges[1])])
        counts, grade = [], []
        for x0, x1 in zip(pts[:-1], pts[1:]):
            counts.append(m * max(1, math.ceil((x1 - x0) / SEG_LEN - 1e-9)))
            l_edge = any(abs(x0 - e) < 1e-12 for e in edges)
            r_edge = any(abs(x1 - e) < 1e-12 for e in edges)
            grade.append("both" if l_edge and r_edge else "left" if l_edge
                         else "right" if r_edge else None)
        return vf.graded_axis(pts, counts, grade, GRADE_Q)

    def mesh(self, m: int):
        return vf.MeshHex.init_tensor(*[self.axis_nodes(a, m) for a in range(3)])

    def to_model(self, pts):
        """Map full-body points (n,3) into the modelled domain by mirroring."""
        p = np.array(pts, float, copy=True)
        for a, c in self.reduction:
            p[:, a] = c + np.abs(p[:, a] - c)
        return p

    def lattice(self, dx):
        ax = [self.lo[a] + (np.arange(int(round((self.hi[a] - self.lo[a]) / dx))) + 0.5) * dx
              for a in range(3)]
        X, Y, Z = np.meshgrid(*ax, indexing="ij")
        return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])

    def probe_points(self):
        top = self.hi[2]
        xe = self.fp_full_hi[0]
        ym = 0.5 * (self.fp_full_lo[1] + self.fp_full_hi[1])
        r = lambda v: np.round(np.array(v), 12)  # noqa: E731  (0.005 - 0.0005 -> 0.0045)
        return {
            "P1": r([xe, ym, top - 0.5e-3]),          # 0.5 mm below the edge midpoint
            "P2": r([xe, ym, top - 1.0e-3]),          # 1.0 mm below the edge midpoint
            "P3": r([xe - 0.5e-3, ym, top - 0.5e-3]),  # 0.5 mm inside, 0.5 mm deep
        }

    def params(self, mat):
        p = mat.parameters()
        p.update(body_min=self.lo.tolist(), body_max=self.hi.tolist(),
                 footprint_min=self.fp_lo.tolist(), footprint_max=self.fp_hi.tolist(),
                 punch_velocity=self.v.tolist(), end_time=self.scene["run"]["end_time"],
                 final_depth=self.depth,
                 symmetry=[[AXES[a], p_] for a, p_ in self.sym])
        return p


# ----------------------------------------------------------------------------- one solve
def solve(geo: Geometry, m: int, zone_points=None, probe_pts=None, verbose=True, vtu=None):
    timer = vf.Timer()
    mat = vf.Material.from_scene(geo.scene)
    mesh = geo.mesh(m)
    solid = vf.Solid3D(mesh, mat)
    X = solid.doflocs
    tol = 1e-9
    bottom = np.where(np.abs(X[2] - geo.dlo[2]) < tol)[0]
    fp = np.where((np.abs(X[2] - geo.hi[2]) < tol)
                  & (X[0] >= geo.fp_lo[0] - tol) & (X[0] <= geo.fp_hi[0] + tol)
                  & (X[1] >= geo.fp_lo[1] - tol) & (X[1] <= geo.fp_hi[1] + tol))[0]
    fixed = {}
    for s in bottom:
        for c in range(3):
            fixed[3 * s + c] = 0.0
    for a, p in geo.planes:
        for s in np.where(np.abs(X[a] - p) < tol)[0]:
            fixed[3 * s + a] = 0.0
    fp_z = 3 * fp + 2
    for s in fp:
        fixed[3 * s] = 0.0
        fixed[3 * s + 1] = 0.0
        fixed[3 * s + 2] = None          # prescribed -d
    dofs_D = np.array(sorted(fixed))
    is_fpz = np.isin(dofs_D, fp_z)
    free = np.setdiff1d(np.arange(solid.ndofs), dofs_D)
    u = np.zeros(solid.ndofs)
    f0, K0, _ = solid.evaluate(u)
    solver = vf.FreeDofSolver(K0, free)
    fK = (f0, K0)
    proj = vf.Projector(solid)
    t_setup = timer()
    # zone / probe evaluation operators
    zone_P = {k: proj.probes_q1(geo.to_model(p)).tocsr() for k, p in (zone_points or {}).items()}
    zone_qp = {k: nearest_qp(solid, geo.to_model(p)) for k, p in (zone_points or {}).items()}
    probe_names = list((probe_pts or {}).keys())
    if probe_pts:
        P2 = proj.probes_q2(geo.to_model(np.array([probe_pts[k] for k in probe_names])))
        Z = proj._M2lu.solve(np.asarray(P2.toarray().T))       # M2^{-1} P2^T, (N2, nprobe)
    depths = [geo.depth * fr for fr in DEPTH_FRACTIONS]
    zone_depths = [geo.depth * fr for fr in ZONE_CANDIDATE_FRACTIONS]
    V = solid.volume()
    out = dict(level=m, elements=solid.ne, dofs=solid.ndofs, depth=[0.0], force=[0.0],
               pvf=[0.0], iters=[], zone={}, probes=[], max_eqps=[0.0])
    for d in depths:
        uD = np.array([0.0 if not z else -d for z in is_fpz])
        u, f, K, it = vf.newton_step(solid, u, dofs_D, uD, solver, fK=fK)
        fK = (f, K)
        force = -f[fp_z].sum() * geo.copies
        pvf = solid.plastic_volume_fraction()
        out["depth"].append(d)
        out["force"].append(force)
        out["pvf"].append(pvf)
        out["max_eqps"].append(float(solid.ep.max()))
        out["iters"].append(it)
        if verbose:
            print(f"  m={m} d={d * 1e6:7.2f} um  F={force:12.5e} N  plastic={pvf:6.3f}  "
                  f"it={it}  t={timer():7.1f}s", flush=True)
        vm_q = vf.von_mises(solid.sigma)
        if any(abs(d - zd) < 1e-15 for zd in zone_depths) and zone_P:
            ep1 = proj.lumped_q1(solid.ep)
            vm1 = proj.lumped_q1(vm_q)
            out["zone"][d] = {k: (P @ ep1, P @ vm1, solid.ep[zone_qp[k]] > 0.0)
                              for k, P in zone_P.items()}
        if probe_pts:
            comps = {}
            for name, q in (("eqps", solid.ep), ("von_mises", vm_q)):
                comps[name] = Z.T @ proj_rhs(proj, q)
            for i, lab in enumerate(["xx", "yy", "zz", "yz", "zx", "xy"]):
                sc = 1.0 if i < 3 else 1.0 / vf.SQ2
                comps["stress_" + lab] = Z.T @ proj_rhs(proj, solid.sigma[..., i] * sc)
                comps["strain_" + lab] = Z.T @ proj_rhs(proj, solid.eps[..., i] * sc)
            out["probes"].append((d, comps))
    out["wall"] = timer()
    out["setup"] = t_setup
    out["volume"] = V
    if vtu:
        nv = mesh.p.shape[1]
        un = u[: 3 * nv].reshape(nv, 3)       # vertex dofs come first (3s + c, s < nv)
        mesh.save(str(vtu), point_data={"displacement": un,
                                        "eqps": proj.lumped_q1(solid.ep),
                                        "von_mises": proj.lumped_q1(vf.von_mises(solid.sigma))})
    return out


def nearest_qp(solid, pts):
    """(element, quadrature point) index of the quadrature point nearest to each point."""
    el = vf.tensor_element_finder(solid.mesh)(*np.asarray(pts, float).T)
    xq = solid.sb.global_coordinates().value                       # (3, ne, nq)
    d2 = ((xq[:, el, :] - np.asarray(pts, float).T[:, :, None]) ** 2).sum(0)
    return el, np.argmin(d2, axis=1)


def proj_rhs(proj, q):
    return np.bincount(proj._ed2.ravel(),
                       weights=np.einsum("aeq,eq->ae", proj._phi2, q * proj.solid.dx).ravel(),
                       minlength=proj.b2.N)


# ----------------------------------------------------------------------------- outputs
def mesh_text(geo, m):
    n = [len(geo.axis_nodes(a, m)) - 1 for a in range(3)]
    hmin = [np.diff(geo.axis_nodes(a, m)).min() for a in range(3)]
    red = ("the scene's body box, no further reduction" if not geo.reduction else
           "symmetry-reduced model " + " and ".join(f"{AXES[a]}>={c:g}" for a, c in geo.reduction)
           + f" (x{geo.copies} for full-body forces)")
    return (f"level {m}: {n[0]}x{n[1]}x{n[2]} hexahedra on [{geo.dlo[0]:g},{geo.dhi[0]:g}]x"
            f"[{geo.dlo[1]:g},{geo.dhi[1]:g}]x[{geo.dlo[2]:g},{geo.dhi[2]:g}] m, {red}; graded "
            f"toward the footprint edges (x = a+(b-a)t^{GRADE_Q:g}), smallest h = "
            f"{min(hmin) * 1e6:.1f} um")


def choose_zone_depths(res):
    zd = [d for d in res["zone"]]
    pv = {d: np.interp(d, res["depth"], res["pvf"]) for d in zd}
    ok = [d for d in zd if ZONE_PVF_RANGE[0] <= pv[d] <= ZONE_PVF_RANGE[1]]
    if len(ok) < 3:
        ok = sorted(zd, key=lambda d: abs(pv[d] - 0.3))[:3]
    ok = sorted(ok)
    return [ok[0], ok[len(ok) // 2], ok[-1]], pv


ELEMENT_TEXT = f"ElementHex2 (27-node triquadratic), intorder={vf.INTORDER} (3x3x3 Gauss)"


def write_scene_outputs(name, geo, results, force_scale, full_check=None, zone_depths=None,
                        zone_tag="self", solved_as=None):
    """results: list of solve() outputs (levels ascending); the last is the finest."""
    scene = geo.scene
    mat = vf.Material.from_scene(scene)
    params = geo.params(mat)
    fine = results[-1]
    hs = [1.0 / r["level"] for r in results]
    F_final = [r["force"][-1] * force_scale for r in results]
    F_inf, p = vf.richardson(hs, F_final) if len(results) >= 3 else (float("nan"),) * 2
    dist = abs(F_final[-1] - F_inf) / abs(F_inf) if np.isfinite(F_inf) else float("nan")
    if zone_depths is None:
        zone_depths, _ = choose_zone_depths(fine)
    pvf_fine = [float(np.interp(d, fine["depth"], fine["pvf"])) for d in zone_depths]
    # Richardson on the plastic volume fractions
    pvf_rich = []
    for d in zone_depths:
        vals = [float(np.interp(d, r["depth"], r["pvf"])) for r in results]
        pvf_rich.append(vf.richardson(hs, vals) if len(results) >= 3 else (float("nan"),) * 2)
    wall_total = sum(r["wall"] for r in results) + sum(r["wall"] for r in (full_check or []))
    conv_lines = [
        f"final depth {geo.depth:g} m; force = total z reaction on this scene's footprint, "
        f"positive pushing down" + (f"; {solved_as}" if solved_as else ""),
        f"levels: " + "; ".join(mesh_text(geo, r["level"]) for r in results),
        f"richardson_force_at_final_depth_N: {F_inf:.6e} (observed order p = {p:.2f} in h ~ 1/level, "
        f"from levels {[r['level'] for r in results[-3:]]})",
        f"finest_distance_from_richardson: {100 * dist:.2f} %",
        "zone_depths_m: " + json.dumps([float(f"{d:.6e}") for d in zone_depths]),
        "plastic_volume_fraction_finest: " + json.dumps([round(v, 5) for v in pvf_fine]),
        "plastic_volume_fraction_richardson: " + json.dumps(
            [None if not np.isfinite(v[0]) else round(v[0], 5) for v in pvf_rich]),
        "plastic volume fraction = volume of quadrature points with eqps > 0 / body volume "
        "(no projection)",
        f"depth schedule (fractions of the final depth): {DEPTH_FRACTIONS}",
        f"linear solver: {vf.solver_name()}",
    ]
    cols = ["mesh", "elements", "dofs", "wall_s", "force_at_final_depth_N"] + \
        [f"plastic_volume_fraction_at_{d * 1e6:.1f}um" for d in zone_depths] + \
        ["max_eqps_at_final_depth", "model"]
    rows = []
    for r, F in zip(results, F_final):
        rows.append([f"level{r['level']}", r["elements"], r["dofs"], r["wall"], F]
                    + [float(np.interp(d, r["depth"], r["pvf"])) for d in zone_depths]
                    + [r["max_eqps"][-1], "reduced" if geo.reduction else "as-scene"])
    for r in (full_check or []):
        rows.append([f"level{r['level']}_full", r["elements"], r["dofs"], r["wall"],
                     r["force"][-1] * force_scale]
                    + [float(np.interp(d, r["depth"], r["pvf"])) for d in zone_depths]
                    + [r["max_eqps"][-1], "full"])
    if full_check:
        diffs = []
        for r in full_check:
            q = next(x for x in results if x["level"] == r["level"])
            diffs.append(max(abs(a - b) for a, b in zip(r["force"], q["force"]))
                         / abs(q["force"][-1]))
            conv_lines.append(f"level {r['level']}: full-model force at final depth "
                              f"{r['force'][-1] * force_scale:.9e} N, reduced "
                              f"{q['force'][-1] * force_scale:.9e} N")
        conv_lines.append("full model vs symmetry-reduced model on identical (mirrored) meshes: "
                          f"max |dF|/F_final over the curve = {max(diffs):.2e} at levels "
                          f"{[r['level'] for r in full_check]}")
    meta = dict(script="verification/punch.py", scene=scene["_path"],
                mesh="see 'levels' below; data rows are the meshes", element=ELEMENT_TEXT,
                tolerances=vf.TOLERANCE_TEXT, wall_time_s=wall_total)
    vf.write_csv(vf.OUT / f"{name}_convergence.csv", meta, params, cols, rows, conv_lines)

    # force-depth of the finest mesh
    meta_f = dict(meta, mesh=mesh_text(geo, fine["level"]), wall_time_s=fine["wall"])
    rows = [(d, F * force_scale) for d, F in zip(fine["depth"], fine["force"])]
    vf.write_csv(vf.OUT / f"{name}_force_depth.csv", meta_f, params,
                 ["depth_m", "force_N"], rows,
                 [conv_lines[0], conv_lines[2], conv_lines[3],
                  "finest mesh; the other meshes: " + f"{name}_convergence.csv"])
    # force-depth of every level and its Richardson estimate per depth (for SPH convergence
    # studies, whose errors at fine spacings reach the finest mesh's own ~2 % error)
    if len(results) >= 3:
        lv = [r["level"] for r in results]
        for r in results:
            assert np.allclose(r["depth"], fine["depth"], rtol=0, atol=1e-15), "depth schedules differ"
        rows = []
        for k, d in enumerate(fine["depth"]):
            Fk = [r["force"][k] * force_scale for r in results]
            if k == 0:
                rich, pk, rich_fixed = 0.0, float("nan"), 0.0
            else:
                rich, pk = vf.richardson(hs, Fk)
                # the same three levels extrapolated with the final depth's observed order p
                h3, F3 = hs[-3:], Fk[-3:]
                rich_fixed = F3[2] - (F3[1] - F3[2]) / ((h3[1] / h3[2]) ** p - 1.0)
            rows.append([d, *Fk, rich, pk, rich_fixed])
        vf.write_csv(vf.OUT / f"{name}_force_depth_levels.csv",
                     dict(meta, mesh="levels " + json.dumps(lv) + " (see levels below)"), params,
                     ["depth_m"] + [f"force_level{m}_N" for m in lv]
                     + ["force_richardson_N", "richardson_order", "force_richardson_fixed_order_N"],
                     rows,
                     [conv_lines[0], conv_lines[1], conv_lines[2], conv_lines[3],
                      f"force_richardson_N: generalised Richardson per depth from levels {lv[-3:]} "
                      "with the order fitted at that depth (richardson_order; nan where the "
                      "differences are not monotone)",
                      f"force_richardson_fixed_order_N: levels {lv[-2:]} extrapolated with the "
                      f"order observed at the final depth, p = {p:.4f}"])
    # plastic zone at lattice points
    rows = []
    for d in zone_depths:
        for dx in LATTICE_SPACINGS:
            pts = geo.lattice(dx)
            ep, vm, plq = fine["zone"][d][(zone_tag, dx)]
            for (x, y, z), e, s, pq in zip(pts, ep, vm, plq):
                rows.append((d, dx, x, y, z, max(float(e), 0.0), s, int(pq)))
    vf.write_csv(vf.OUT / f"{name}_plastic_zone.csv", meta_f, params,
                 ["depth_m", "spacing_m", "x", "y", "z", "eqps", "von_mises_Pa", "plastic_qp"],
                 rows,
                 ["zone_depths_m: " + json.dumps([float(f"{d:.6e}") for d in zone_depths]),
                  "plastic_volume_fraction_finest: " + json.dumps([round(v, 5) for v in pvf_fine]),
                  "points: cell-centred lattice of the scene's body box, min + (i+1/2)*spacing "
                  "per axis, spacings " + json.dumps(LATTICE_SPACINGS) + " m",
                  "fields: quadrature-point eqps and von Mises stress projected onto the "
                  "trilinear nodal basis by lumped (row-sum) L2 projection (positivity "
                  "preserving: eqps >= 0, but smeared over one element), then basis.probes",
                  "plastic_qp: 1 if the FEM quadrature point nearest to the particle (in the "
                  "element containing it) has eqps > 0 - the FEM plastic set without smearing; "
                  "use it for intersection-over-union (projected eqps > 0 also marks points "
                  "up to one element outside the plastic front)",
                  "floats written with 8 significant digits"], digits=8)
    # probes
    pts = geo.probe_points()
    rows = []
    for d, comps in fine["probes"]:
        for i, k in enumerate(pts):
            rows.append([d, k, *pts[k], comps["strain_zz"][i], comps["stress_zz"][i],
                         comps["eqps"][i], comps["von_mises"][i]]
                        + [comps["stress_" + c][i] for c in ("xx", "yy", "yz", "zx", "xy")]
                        + [comps["strain_" + c][i] for c in ("xx", "yy", "yz", "zx", "xy")])
    vf.write_csv(vf.OUT / f"{name}_probes.csv", meta_f, params,
                 ["depth_m", "probe", "x", "y", "z", "strain_zz", "stress_zz_Pa", "eqps",
                  "von_mises_Pa", "stress_xx_Pa", "stress_yy_Pa", "stress_yz_Pa", "stress_zx_Pa",
                  "stress_xy_Pa", "strain_xx", "strain_yy", "strain_yz", "strain_zx",
                  "strain_xy"], rows,
                 ["probe points (m): " + json.dumps({k: v.tolist() for k, v in pts.items()}),
                  "P1, P2: 0.5 and 1.0 mm below the midpoint of the footprint edge x = max; "
                  "P3: 0.5 mm inside that edge, 0.5 mm deep",
                  "fields: consistent L2 projection of quadrature data onto the Q2 nodal basis, "
                  "then basis.probes; tensor (not engineering) shear strains; compression "
                  "negative (stress_zz < 0 under the punch)",
                  conv_lines[2]])
    return dict(F=F_final, F_inf=F_inf, p=p, dist=dist, zone_depths=zone_depths,
                pvf=pvf_fine, pvf_rich=pvf_rich)


def zone_points_for(geo, tag="self"):
    return {(tag, dx): geo.lattice(dx) for dx in LATTICE_SPACINGS}


def run_levels(geo, levels, zone_points, vtu_name=None, verbose=True):
    """Solve every level; the finest also evaluates the zone lattices and the probes.

    If the environment variable PUNCH_CACHE names a folder, each level's result is pickled
    there and reused when the same scene, reduction, level, schedule and outputs are asked
    for again (to add a finer level without recomputing the coarser ones)."""
    import hashlib
    import os
    import pickle
    cache = os.environ.get("PUNCH_CACHE")
    res = []
    for i, m in enumerate(levels):
        last = i == len(levels) - 1
        key = json.dumps([geo.scene["name"], geo.reduction, m, DEPTH_FRACTIONS,
                          ZONE_CANDIDATE_FRACTIONS, sorted(map(str, zone_points)) if last else None,
                          vf.NEWTON_RTOL, SEG_LEN, Z_COUNT, GRADE_Q])
        path = (Path(cache) / (hashlib.sha1(key.encode()).hexdigest() + ".pkl")) if cache else None
        if path is not None and path.exists():
            res.append(pickle.load(open(path, "rb")))
            print(f"  level {m}: reused {path}", flush=True)
            continue
        r = solve(geo, m, zone_points=zone_points if last else None,
                  probe_pts=geo.probe_points() if last else None, verbose=verbose,
                  vtu=(vf.OUT / f"{vtu_name}_field.vtu") if (last and vtu_name) else None)
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            pickle.dump(r, open(path, "wb"))
        res.append(r)
    return res


def mirror_vtu(src, dst, planes):
    """Write the full-body field by mirroring a symmetry-reduced VTU across planes [(axis, c)].
    Nodes on the planes are duplicated (harmless for viewing)."""
    import meshio
    m = meshio.read(src)
    pts, cells, data = m.points, m.cells_dict["hexahedron"], dict(m.point_data)
    for a, c in planes:
        p2 = pts.copy()
        p2[:, a] = 2 * c - p2[:, a]
        d2 = {k: v.copy() for k, v in data.items()}
        d2["displacement"][:, a] *= -1.0
        c2 = cells + len(pts)
        # mirroring flips the orientation of the hexahedra: swap the two faces' order
        c2 = c2[:, [0, 3, 2, 1, 4, 7, 6, 5]]
        pts = np.vstack([pts, p2])
        cells = np.vstack([cells, c2])
        data = {k: np.concatenate([data[k], d2[k]]) for k in data}
    meshio.write(dst, meshio.Mesh(pts, [("hexahedron", cells)], point_data=data))


def report(name, s):
    print(f"  {name}: force at final depth per level: {[f'{x:.5e}' for x in s['F']]}; Richardson "
          f"{s['F_inf']:.5e} (p={s['p']:.2f}), finest off by {100 * s['dist']:.2f} %")
    print(f"  zone depths {[f'{d * 1e6:.1f} um' for d in s['zone_depths']]}: plastic fraction "
          f"{[round(v, 4) for v in s['pvf']]}", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="*", default=["punch_offset", "punch_centred"],
                    help="punch_offset and/or punch_centred (which also writes "
                         "punch_centred_quarter)")
    ap.add_argument("--levels", type=int, nargs="*", default=None)
    ap.add_argument("--full-levels", type=int, nargs="*", default=FULL_CHECK_LEVELS)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    for name in a.scenes:
        print(f"== {name}", flush=True)
        if name == "punch_offset":
            geo = Geometry(vf.load_scene(name), reduce=True)
            res = run_levels(geo, a.levels or LEVELS[name], zone_points_for(geo), name, not a.quiet)
            report(name, write_scene_outputs(name, geo, res, 1.0,
                                             solved_as="solved as the half model y >= 5 mm (x2)"))
            mirror_vtu(vf.OUT / f"{name}_field.vtu", vf.OUT / f"{name}_field.vtu",
                       geo.reduction)
        elif name in ("punch_centred", "punch_centred_quarter"):
            # one quarter-model solve serves both scenes: punch_centred (reduced by symmetry,
            # forces x4, fields mirrored) and punch_centred_quarter (the same mesh as the scene)
            geo = Geometry(vf.load_scene("punch_centred"), reduce=True)
            geo_q = Geometry(vf.load_scene("punch_centred_quarter"), reduce=True)
            assert geo_q.reduction == [] and geo.copies == 4
            for m in (1, 2):
                assert np.array_equal(geo.mesh(m).p, geo_q.mesh(m).p), "quarter meshes differ"
            vf_q = vf.Material.from_scene(geo_q.scene).parameters()
            assert vf_q == vf.Material.from_scene(geo.scene).parameters()
            zp = zone_points_for(geo, "full")
            zp.update(zone_points_for(geo_q, "quarter"))
            levels = a.levels or LEVELS["punch_centred_quarter"]
            res = run_levels(geo, levels, zp, "punch_centred_quarter", not a.quiet)
            fl = [m for m in a.full_levels if m in levels]
            full = [solve(Geometry(geo.scene, reduce=False), m, verbose=not a.quiet) for m in fl]
            s = write_scene_outputs("punch_centred", geo, res, 1.0, full_check=full,
                                    zone_tag="full",
                                    solved_as="solved on the quarter model x,y >= 5 mm (x4); "
                                              "full-model solves at coarse levels below")
            report("punch_centred", s)
            # the VTU of the quarter (the mesh actually solved)
            s = write_scene_outputs("punch_centred_quarter", geo_q, res, 0.25, full_check=full,
                                    zone_tag="quarter", zone_depths=s["zone_depths"],
                                    solved_as="quarter model with symmetry planes x = 5 mm, "
                                              "y = 5 mm (forces are of the quarter footprint: "
                                              "1/4 of punch_centred)")
            report("punch_centred_quarter", s)
            if levels == LEVELS["punch_centred_quarter"] or a.levels is None:
                mirror_vtu(vf.OUT / "punch_centred_quarter_field.vtu",
                           vf.OUT / "punch_centred_field.vtu", geo.reduction)


if __name__ == "__main__":
    main()
