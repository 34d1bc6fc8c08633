"""Small-strain von Mises elastic-plastic FEM on quadratic hexahedra (scikit-fem).

The reference solver of the sphsolid verification suite (docs/theory.md §19):

* isotropic linear elasticity (lambda, G) + von Mises yield with isotropic hardening
  ("power": sigma_Y = sy (1 + ep/C)^(1/n), "linear": sigma_Y = sy + H ep, "perfect"),
* radial return at every quadrature point (closed form for linear/perfect, a local Newton for
  the power law), the consistent (algorithmic) tangent of Simo & Hughes,
* global Newton-Raphson with prescribed displacements, to a relative residual tolerance,
* 27-node triquadratic hexahedra (skfem.ElementHex2), 3x3x3 Gauss points (intorder=4 stated
  explicitly), quadrature state arrays shaped (elements, quadrature points),
* element matrices assembled with numpy (batched matmul), not BilinearForm.

Stress/strain vectors use Mandel notation internally: (xx, yy, zz, sqrt2*yz, sqrt2*zx, sqrt2*xy),
so the tangent is a symmetric 6x6 matrix and dot products are tensor contractions.

Parameters are read from the scene TOML files (scenes/*.toml); nothing is duplicated here.
"""
from __future__ import annotations

import json
import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # one core for the FEM (the other builds Rust)
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import skfem
from skfem import Basis, ElementHex1, ElementHex2, MeshHex

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"
REFERENCE = ROOT / "reference"
# Where the scripts write: reference/ by default; the verification report
# (examples/verification_report.rs) points SPHSOLID_FEM_OUT at a scratch folder to time the
# solves without touching reference/.
OUT = Path(os.environ["SPHSOLID_FEM_OUT"]).resolve() if os.environ.get("SPHSOLID_FEM_OUT") else REFERENCE
SQ2 = np.sqrt(2.0)
SQ32 = np.sqrt(1.5)
INTORDER = 4  # 3x3x3 Gauss-Legendre points on the hexahedron (27 points)

# Tolerances (stated in every CSV header)
NEWTON_RTOL = 1e-9       # ||r_free|| <= NEWTON_RTOL * ||f_int on the constrained dofs|| (reaction)
NEWTON_ATOL = 1e-12      # N, absolute floor for the residual norm
LOCAL_TOL = 1e-13        # local Newton (power law): |g| <= LOCAL_TOL * sigma_y
TOLERANCE_TEXT = (f"global Newton ||r_free|| <= {NEWTON_RTOL:g}*||reaction|| (+{NEWTON_ATOL:g} N); "
                  f"local return-map Newton |g| <= {LOCAL_TOL:g}*sigma_y; direct sparse solves")


# ----------------------------------------------------------------------------- scene / material
def load_scene(name_or_path) -> dict:
    p = Path(name_or_path)
    if not p.suffix:
        p = SCENES / f"{name_or_path}.toml"
    with open(p, "rb") as f:
        scene = tomllib.load(f)
    scene["_path"] = str(p.relative_to(ROOT)) if p.is_absolute() and ROOT in p.parents else str(p)
    return scene


def body_of(scene: dict, index: int = 0) -> dict:
    return scene["bodies"][index]


def material_of(scene: dict, body: dict | None = None) -> dict:
    body = body or body_of(scene)
    return scene["materials"][body["material"]]


@dataclass
class Material:
    density: float
    E: float
    nu: float
    sy: float | None = None        # None: elastic
    law: str | None = None
    C: float | None = None
    n: float | None = None
    H: float | None = None

    @classmethod
    def from_scene(cls, scene: dict, body: dict | None = None) -> "Material":
        m = material_of(scene, body)
        pl = m.get("plasticity")
        if pl is None:
            return cls(m["density"], m["youngs_modulus"], m["poisson_ratio"])
        return cls(m["density"], m["youngs_modulus"], m["poisson_ratio"], pl["yield_stress"],
                   pl["hardening"], pl.get("hardening_c"), pl.get("hardening_n"),
                   pl.get("hardening_modulus"))

    @property
    def G(self):
        return self.E / (2 * (1 + self.nu))

    @property
    def lam(self):
        return self.E * self.nu / ((1 + self.nu) * (1 - 2 * self.nu))

    @property
    def K(self):
        return self.E / (3 * (1 - 2 * self.nu))

    def parameters(self) -> dict:
        """The keys required in every CSV '# parameters:' line."""
        return dict(density=self.density, youngs_modulus=self.E, poisson_ratio=self.nu,
                    yield_stress=self.sy, hardening=self.law, hardening_c=self.C,
                    hardening_n=self.n, hardening_modulus=self.H)

    # hardening law ------------------------------------------------------------------------
    def flow_stress(self, ep):
        ep = np.asarray(ep, dtype=float)
        if self.law == "power":
            return self.sy * (1.0 + ep / self.C) ** (1.0 / self.n)
        if self.law == "linear":
            return self.sy + self.H * ep
        if self.law == "perfect":
            return self.sy + 0.0 * ep
        raise ValueError(f"unknown hardening {self.law!r}")

    def hardening_modulus_at(self, ep):
        ep = np.asarray(ep, dtype=float)
        if self.law == "power":
            return self.sy / (self.n * self.C) * (1.0 + ep / self.C) ** (1.0 / self.n - 1.0)
        if self.law == "linear":
            return self.H + 0.0 * ep
        if self.law == "perfect":
            return 0.0 * ep
        raise ValueError(f"unknown hardening {self.law!r}")

    def plastic_strain_of_flow_stress(self, s):
        """Inverse of the hardening law: ep such that sigma_Y(ep) = s (s >= sy)."""
        if self.law == "power":
            return self.C * ((s / self.sy) ** self.n - 1.0)
        if self.law == "linear":
            return (s - self.sy) / self.H
        raise ValueError("perfect plasticity has no inverse")

    def elastic_matrix(self):
        """6x6 isotropic elasticity in Mandel notation."""
        D = np.zeros((6, 6))
        D[:3, :3] = self.lam
        D[np.arange(6), np.arange(6)] += 2 * self.G
        return D


# ----------------------------------------------------------------------------- constitutive
_IDEV = np.eye(6)
_IDEV[:3, :3] -= 1.0 / 3.0
_ONE = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])


def radial_return(mat: Material, eps, eps_p_old, ep_old):
    """Return map for arrays of points.

    eps, eps_p_old: (..., 6) Mandel total and plastic strain; ep_old: (...) equivalent plastic
    strain. Returns sigma (..., 6), tangent (..., 6, 6), eps_p (..., 6), ep (...), plastic mask.
    """
    G, K = mat.G, mat.K
    ee = eps - eps_p_old
    tr = ee[..., :3].sum(-1)
    dev = ee - (tr / 3.0)[..., None] * _ONE
    s_tr = 2 * G * dev
    norm_s = np.sqrt((s_tr ** 2).sum(-1))
    q_tr = SQ32 * norm_s
    shape = eps.shape[:-1]
    D_el = mat.elastic_matrix()
    Ct = np.broadcast_to(D_el, shape + (6, 6)).copy()
    sigma = K * tr[..., None] * _ONE + s_tr
    eps_p = eps_p_old.copy()
    ep = ep_old.copy()
    if mat.sy is None:
        return sigma, Ct, eps_p, ep, np.zeros(shape, bool)
    f = q_tr - mat.flow_stress(ep_old)
    pl = f > 0.0
    if not np.any(pl):
        return sigma, Ct, eps_p, ep, pl
    qt = q_tr[pl]
    e0 = ep_old[pl]
    if mat.law == "power":
        dg = np.zeros_like(qt)
        for _ in range(100):
            g = qt - 3 * G * dg - mat.flow_stress(e0 + dg)
            if np.max(np.abs(g)) <= LOCAL_TOL * mat.sy:
                break
            dg = dg + g / (3 * G + mat.hardening_modulus_at(e0 + dg))
        else:
            raise RuntimeError("local return-map Newton did not converge")
    else:
        dg = f[pl] / (3 * G + mat.hardening_modulus_at(e0))
    Hp = mat.hardening_modulus_at(e0 + dg)
    nrm = s_tr[pl] / norm_s[pl][:, None]
    sigma[pl] -= (2 * G * SQ32 * dg)[:, None] * nrm
    eps_p[pl] += (SQ32 * dg)[:, None] * nrm
    ep[pl] = e0 + dg
    beta = 1.0 - 3 * G * dg / qt
    gbar = 3 * G / (3 * G + Hp) - 3 * G * dg / qt
    Cp = (K * np.outer(_ONE, _ONE))[None] + (2 * G * beta)[:, None, None] * _IDEV[None] \
        - (2 * G * gbar)[:, None, None] * np.einsum("pi,pj->pij", nrm, nrm)
    Ct[pl] = Cp
    return sigma, Ct, eps_p, ep, pl


def von_mises(sig):
    tr = sig[..., :3].sum(-1)
    dev = sig - (tr / 3.0)[..., None] * _ONE
    return SQ32 * np.sqrt((dev ** 2).sum(-1))


def mandel_to_tensor_components(v):
    """(...,6) Mandel -> dict of engineering components xx,yy,zz,yz,zx,xy (tensor shears)."""
    return dict(xx=v[..., 0], yy=v[..., 1], zz=v[..., 2], yz=v[..., 3] / SQ2,
                zx=v[..., 4] / SQ2, xy=v[..., 5] / SQ2)


# ----------------------------------------------------------------------------- meshes
def graded_axis(breaks, counts, grade_to, q=2.0):
    """1D node coordinates.

    breaks: segment end points [x0, x1, ..., xk]; counts: elements per segment;
    grade_to: per segment "left" | "right" | "both" | None, the end(s) toward which the
    elements shrink with the power map x = a + (b - a) * t^q (t uniform). Meshes built with
    counts multiplied by an integer factor are self-similar (h ~ 1/factor everywhere).
    """
    xs = [np.array([breaks[0]])]
    for a, b, n, g in zip(breaks[:-1], breaks[1:], counts, grade_to):
        t = np.linspace(0.0, 1.0, n + 1)
        if g == "left":
            s = t ** q
        elif g == "right":
            s = 1.0 - (1.0 - t) ** q
        elif g == "both":
            s = np.where(t <= 0.5, 0.5 * (2 * t) ** q, 1.0 - 0.5 * (2 * (1 - t)) ** q)
        else:
            s = t
        xs.append(a + (b - a) * s[1:])
    x = np.concatenate(xs)
    assert np.all(np.diff(x) > 0)
    return x


# ----------------------------------------------------------------------------- the 3D solid
class Solid3D:
    """Quadratic-hex small-strain von Mises solid with quadrature-point state."""

    def __init__(self, mesh: MeshHex, mat: Material, intorder: int = INTORDER):
        self.mesh = mesh
        self.mat = mat
        self.sb = Basis(mesh, ElementHex2(), intorder=intorder)       # scalar Q2
        self.ne = mesh.t.shape[1]
        self.nq = self.sb.dx.shape[1]
        self.nloc = 81
        sed = self.sb.element_dofs                                         # (27, ne)
        self.edofs = (3 * sed[np.arange(81) // 3] + (np.arange(81) % 3)[:, None]).T  # (ne, 81)
        self.ndofs = 3 * self.sb.N
        # dof coordinates (vector dof 3s + c sits at scalar dof s)
        self.doflocs = self.sb.doflocs                                     # (3, N)
        # gradients of the 27 scalar basis functions: (ne, nq, 27, 3)
        self.grad = np.stack([self.sb.basis[a][0].grad for a in range(27)], 0)  # (27,3,ne,nq)
        self.grad = np.ascontiguousarray(self.grad.transpose(2, 3, 0, 1))
        self.dx = self.sb.dx                                               # (ne, nq)
        # sparse pattern (COO -> CSR via index map)
        rows = np.repeat(self.edofs, 81, axis=1).ravel()
        cols = np.tile(self.edofs, (1, 81)).ravel()
        self._rows, self._cols = rows, cols
        shape = (self.ndofs, self.ndofs)
        # map each COO entry to a CSR data slot
        coo = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=shape).tocsr()
        coo.sum_duplicates()
        coo.sort_indices()
        self._csr_indptr, self._csr_indices = coo.indptr, coo.indices
        # slot of each coo entry
        keys = rows.astype(np.int64) * self.ndofs + cols
        csr_rows = np.repeat(np.arange(self.ndofs), np.diff(coo.indptr))
        csr_keys = csr_rows.astype(np.int64) * self.ndofs + coo.indices
        self._slot = np.searchsorted(csr_keys, keys)
        # state
        shp = (self.ne, self.nq)
        self.eps_p = np.zeros(shp + (6,))
        self.ep = np.zeros(shp)
        self.sigma = np.zeros(shp + (6,))
        self.eps = np.zeros(shp + (6,))
        self.chunk = max(1, int(2_000_000 // (self.nq * 81 * 6)))

    # strain at quadrature points from a displacement vector
    def strain(self, u):
        ue = u[self.edofs].reshape(self.ne, 27, 3)                         # (ne, 27, 3)
        H = np.einsum("eac,eqaj->eqcj", ue, self.grad)                     # du_c/dx_j
        e = np.empty((self.ne, self.nq, 6))
        e[..., 0] = H[..., 0, 0]
        e[..., 1] = H[..., 1, 1]
        e[..., 2] = H[..., 2, 2]
        e[..., 3] = (H[..., 1, 2] + H[..., 2, 1]) / SQ2
        e[..., 4] = (H[..., 2, 0] + H[..., 0, 2]) / SQ2
        e[..., 5] = (H[..., 0, 1] + H[..., 1, 0]) / SQ2
        return e

    def _B(self, sl):
        """Mandel B matrices (n, nq, 6, 81) for elements sl."""
        g = self.grad[sl]                                                  # (n,nq,27,3)
        n = g.shape[0]
        B = np.zeros((n, self.nq, 6, 27, 3))
        gx, gy, gz = g[..., 0], g[..., 1], g[..., 2]
        B[:, :, 0, :, 0] = gx
        B[:, :, 1, :, 1] = gy
        B[:, :, 2, :, 2] = gz
        B[:, :, 3, :, 1] = gz / SQ2
        B[:, :, 3, :, 2] = gy / SQ2
        B[:, :, 4, :, 2] = gx / SQ2
        B[:, :, 4, :, 0] = gz / SQ2
        B[:, :, 5, :, 0] = gy / SQ2
        B[:, :, 5, :, 1] = gx / SQ2
        return B.reshape(n, self.nq, 6, 81)

    def evaluate(self, u, tangent=True):
        """Trial return map at u (state not committed). Returns f_int, K (csr or None), trial."""
        eps = self.strain(u)
        sig, Ct, eps_p, ep, pl = radial_return(self.mat, eps, self.eps_p, self.ep)
        fe = np.empty((self.ne, 81))
        Ke = np.empty((self.ne, 81, 81)) if tangent else None
        for s in range(0, self.ne, self.chunk):
            sl = slice(s, min(s + self.chunk, self.ne))
            B = self._B(sl)                                                # (n,nq,6,81)
            w = self.dx[sl]                                                # (n,nq)
            fe[sl] = np.einsum("eqi,eqia,eq->ea", sig[sl], B, w)
            if tangent:
                DB = np.matmul(Ct[sl], B) * w[..., None, None]             # (n,nq,6,81)
                n = B.shape[0]
                Bt = B.reshape(n, self.nq * 6, 81)
                Ke[sl] = np.matmul(Bt.transpose(0, 2, 1), DB.reshape(n, self.nq * 6, 81))
        f = np.bincount(self.edofs.ravel(), weights=fe.ravel(), minlength=self.ndofs)
        K = None
        if tangent:
            data = np.bincount(self._slot, weights=Ke.ravel(), minlength=self._csr_indices.size)
            K = sp.csr_matrix((data, self._csr_indices, self._csr_indptr),
                              shape=(self.ndofs, self.ndofs))
        return f, K, (eps, sig, eps_p, ep, pl)

    def commit(self, trial):
        self.eps, self.sigma, self.eps_p, self.ep, _ = trial

    # post-processing ----------------------------------------------------------------------
    def volume(self):
        return float(self.dx.sum())

    def plastic_volume_fraction(self, region_mask_qp=None):
        w = self.dx if region_mask_qp is None else self.dx * region_mask_qp
        return float((w * (self.ep > 0.0)).sum() / w.sum())


# ----------------------------------------------------------------------------- linear solver
class FreeDofSolver:
    """Solves K[free, free] x = b for a fixed sparsity pattern and a fixed free-dof set.

    MKL Pardiso (pypardiso), symmetric positive definite mode (mtype 2) on the upper triangle,
    with the symbolic analysis done once; SciPy SuperLU if pypardiso is missing. The tangent of
    the return map is symmetric; with the Dirichlet dofs removed it is positive definite.
    """

    def __init__(self, K_template: sp.csr_matrix, free):
        self.free = np.asarray(free)
        T = K_template.copy().tocsr()
        T.data = np.arange(T.nnz, dtype=float)
        Tf = T[self.free][:, self.free]
        U = sp.triu(Tf, format="csr")
        U.sort_indices()
        self._idx_full = Tf.data.astype(np.int64)
        self._Tf = Tf
        self._idx_upper = U.data.astype(np.int64)
        self._U = U
        self._analysed = False
        try:
            import pypardiso
            self._ps = pypardiso.PyPardisoSolver(mtype=2)
            self.name = "MKL Pardiso (pypardiso 0.4.7), SPD mode"
        except ImportError:
            self._ps = None
            self.name = "SciPy SuperLU"

    def reduced(self, K):
        A = self._Tf.copy()
        A.data = K.data[self._idx_full]
        return A

    def solve(self, K, b):
        b = np.ascontiguousarray(b, dtype=float)
        if self._ps is None:
            import scipy.sparse.linalg as sla
            return sla.spsolve(sp.csc_matrix(self.reduced(K)), b)
        U = self._U
        U.data = K.data[self._idx_upper].copy()
        ps = self._ps
        ps._check_A(U)
        if not self._analysed:
            ps.set_phase(11)
            ps._call_pardiso(U, b)
            self._analysed = True
        ps.set_phase(23)
        return ps._call_pardiso(U, b)


def solver_name():
    try:
        import pypardiso  # noqa: F401
        return "MKL Pardiso (pypardiso), SPD"
    except ImportError:
        return "SciPy SuperLU"


def newton_step(solid: Solid3D, u, dofs_D, uD_new, solver: FreeDofSolver, fK=None,
                max_iter=30, verbose=False):
    """One load increment: move the Dirichlet dofs to uD_new, equilibrate the free dofs with
    full Newton (consistent tangent). fK: (f_int, K) of the last converged state, if known.
    Returns (u, f_int, K, iterations); commits the state."""
    free = solver.free
    u = u.copy()
    du_D = uD_new - u[dofs_D]
    # predictor: tangent of the last converged state, Dirichlet increment as a load
    if fK is None:
        f, K, _ = solid.evaluate(u, tangent=True)
    else:
        f, K = fK
    KfD = K[free][:, dofs_D]
    rhs = -(f[free] + KfD @ du_D)
    u[dofs_D] = uD_new
    u[free] += solver.solve(K, rhs)
    rn = np.inf
    for it in range(1, max_iter + 1):
        f, K, trial = solid.evaluate(u, tangent=True)
        r = f[free]
        reac = np.linalg.norm(f[dofs_D])
        rn = np.linalg.norm(r)
        if verbose:
            print(f"    it {it}: |r| = {rn:.3e}, |reaction| = {reac:.3e}", flush=True)
        if rn <= NEWTON_RTOL * reac + NEWTON_ATOL:
            solid.commit(trial)
            return u, f, K, it
        u[free] -= solver.solve(K, r)
    raise RuntimeError(f"Newton did not converge: |r| = {rn:.3e}, reaction {reac:.3e}")


# ----------------------------------------------------------------------------- projections
class Projector:
    """Quadrature data -> nodal fields -> values at arbitrary points (basis.probes)."""

    def __init__(self, solid: Solid3D):
        self.solid = solid
        mesh = solid.mesh
        # lumped (row-sum) L2 projection onto trilinear Q1: positivity preserving (eqps >= 0)
        self.b1 = Basis(mesh, ElementHex1(), intorder=INTORDER)
        phi1 = np.stack([self.b1.basis[a][0].value for a in range(8)], 0)      # (8, ne, nq)
        self._phi1 = phi1
        self._ed1 = self.b1.element_dofs                                       # (8, ne)
        self._lump1 = np.bincount(self._ed1.ravel(),
                                  weights=np.einsum("aeq,eq->ae", phi1, solid.dx).ravel(),
                                  minlength=self.b1.N)
        # consistent L2 projection onto Q2 (accurate in smooth regions)
        self.b2 = solid.sb
        phi2 = np.stack([self.b2.basis[a][0].value for a in range(27)], 0)     # (27, ne, nq)
        self._phi2 = phi2
        ed2 = self.b2.element_dofs
        Me = np.einsum("aeq,beq,eq->eab", phi2, phi2, solid.dx)
        rows = np.repeat(ed2.T, 27, axis=1).ravel()
        cols = np.tile(ed2.T, (1, 27)).ravel()
        self.M2 = sp.csr_matrix((Me.ravel(), (rows, cols)), shape=(self.b2.N, self.b2.N))
        self._ed2 = ed2
        import scipy.sparse.linalg as sla
        self._M2lu = sla.splu(sp.csc_matrix(self.M2))

    def lumped_q1(self, qdata):
        """(ne, nq) -> Q1 nodal values (lumped projection)."""
        rhs = np.bincount(self._ed1.ravel(),
                          weights=np.einsum("aeq,eq->ae", self._phi1, qdata * self.solid.dx).ravel(),
                          minlength=self.b1.N)
        return rhs / self._lump1

    def consistent_q2(self, qdata):
        rhs = np.bincount(self._ed2.ravel(),
                          weights=np.einsum("aeq,eq->ae", self._phi2, qdata * self.solid.dx).ravel(),
                          minlength=self.b2.N)
        return self._M2lu.solve(rhs)

    def probes_q1(self, pts):
        return probes(self.b1, pts)

    def probes_q2(self, pts):
        return probes(self.b2, pts)


def tensor_element_finder(mesh: MeshHex):
    """Element index of points in a tensor-product hex mesh (MeshHex.init_tensor).

    Replaces MeshHex.element_finder, which goes through a tetrahedral mesh and inverts the
    mapping of every point on the union of all candidate elements (tens of GB for 3e4 points
    on 3e3 hexahedra)."""
    axes = [np.unique(mesh.p[d]) for d in range(3)]
    lo = mesh.p[:, mesh.t].min(axis=1)                                     # (3, ne)
    idx = [np.searchsorted(axes[d], lo[d]) for d in range(3)]
    table = -np.ones([len(a) - 1 for a in axes], dtype=np.int64)
    table[idx[0], idx[1], idx[2]] = np.arange(mesh.t.shape[1])
    assert (table >= 0).all(), "not a tensor-product mesh"

    def finder(x, y, z):
        ii = [np.clip(np.searchsorted(axes[d], c, side="right") - 1, 0, len(axes[d]) - 2)
              for d, c in enumerate((x, y, z))]
        for d, c in enumerate((x, y, z)):
            if np.any((c < axes[d][0] - 1e-12) | (c > axes[d][-1] + 1e-12)):
                raise ValueError("point outside the mesh")
        return table[ii[0], ii[1], ii[2]]
    return finder


def probes(basis, pts):
    """basis.probes(x) with the tensor-product element finder (same construction as
    skfem's CellBasis.probes): sparse matrix mapping dofs to values at pts (n, 3)."""
    x = np.asarray(pts, float).T
    cells = tensor_element_finder(basis.mesh)(*x)
    ref = basis.mapping.invF(x[:, :, np.newaxis], tind=cells)
    phis = np.array([basis.elem.gbasis(basis.mapping, ref, k, tind=cells)[0]
                     for k in range(basis.Nbfun)]).flatten()
    rows = np.tile(np.arange(x.shape[1], dtype=np.int64), basis.Nbfun)
    cols = basis.element_dofs[:, cells].flatten()
    return sp.coo_matrix((phis, (rows, cols)), shape=(x.shape[1], basis.N)).tocsr()


# ----------------------------------------------------------------------------- CSV output
def write_csv(path, meta: dict, parameters: dict, columns, rows, extra_comments=(), digits=None):
    """CSV with '#' provenance lines, then a header row and data rows."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as f:
        for key in ("script", "scene", "mesh", "element", "tolerances"):
            f.write(f"# {key}: {meta.get(key, 'n/a')}\n")
        f.write(f"# scikit-fem: {skfem.__version__}\n")
        f.write(f"# wall_time_s: {meta.get('wall_time_s', float('nan')):.2f}\n")
        for line in extra_comments:
            for sub in str(line).splitlines():
                f.write(f"# {sub}\n")
        f.write(f"# parameters: {json.dumps(parameters)}\n")
        f.write(",".join(columns) + "\n")
        for r in rows:
            f.write(",".join(_fmt(v, digits) for v in r) + "\n")


def _fmt(v, digits=None):
    """Integers as such, floats round-trip exact (repr) unless digits (significant) is given."""
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, str):
        return v
    if not np.isfinite(v):
        return "nan"
    return repr(float(v)) if digits is None else f"{float(v):.{digits}g}"


def read_csv(path):
    """Returns (comments dict, columns, float array or list rows)."""
    comments, header, rows = {}, None, []
    for line in open(path):
        line = line.rstrip("\n")
        if line.startswith("#"):
            body = line[1:].strip()
            if ":" in body:
                k, v = body.split(":", 1)
                comments.setdefault(k.strip(), v.strip())
            continue
        if header is None:
            header = line.split(",")
        else:
            rows.append(line.split(","))
    return comments, header, rows


def richardson(h, f):
    """Generalised Richardson from three (h, f) pairs, f = f_inf + A h^p (h need not halve).

    Returns (f_inf, p). Falls back to nan when the differences are not monotone.
    """
    h = np.asarray(h, float)
    f = np.asarray(f, float)
    i = np.argsort(-h)
    h, f = h[i][-3:], f[i][-3:]
    d1, d2 = f[0] - f[1], f[1] - f[2]
    if d1 == 0 or d2 == 0 or np.sign(d1) != np.sign(d2):
        return float("nan"), float("nan")
    from scipy.optimize import brentq

    def g(p):
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - d1 / d2
    try:
        p = brentq(g, 0.05, 8.0)
    except ValueError:
        return float("nan"), float("nan")
    A = d2 / (h[1] ** p - h[2] ** p)
    return float(f[2] - A * h[2] ** p), float(p)


def set_single_thread():
    for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(v, "1")


class Timer:
    def __init__(self):
        self.t0 = time.perf_counter()

    def __call__(self):
        return time.perf_counter() - self.t0
