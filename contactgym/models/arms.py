"""Parameter tables and models of every robot in contactgym (numpy only).

Each robot has one parameter table (a :class:`~contactgym.models.chain.ChainSpec` built by a
function below). The URDF in ``assets/`` is generated from that table, and :class:`ArmModel`
computes its kinematics and dynamics from it; the planar A465 additionally has the thesis's
closed form (:class:`PlanarA465Model`, thesis App. B with the corrections of
docs/papers.md T1-T3), which the tests check against both the table model and PyBullet.

| robot | source | status |
|---|---|---|
| planar A465 (joints 2, 3, 5) | thesis Table B.1-B.3 | paper values (p2, p5, C corrected) |
| spatial A465 (joints 1-3) | docs/papers.md A11 | placeholder, reflected motor inertia in links |
| spatial A255 (joints 1-3) | docs/papers.md A11 | placeholder, reflected motor inertia in links |
| haptic master (Phantom-like) | none | placeholder |
| DRILL-BOT (PPP) | docs/papers.md A15 | placeholder |
| impact slider (1-DOF) | docs/papers.md AN13 | placeholder |
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .chain import ChainModel, ChainSpec, LinkSpec
from .small import floats3, solve3

G0 = 9.81

#: Radius (m) of the rounded gripper pad of the spatial A465/A255 ``tip="pad"`` variants.
PAD_RADIUS = 0.02

# ------------------------------------------------------------------ parameter tables

#: Thesis Table B.2 (link) and B.1 (DH) values of the planar A465.
A465_PLANAR = {
    "a": (0.33, 0.35, 0.07),  # DH link lengths a1..a3 (m); a3 = 0.07 for FK/IK (docs/papers.md T4)
    "m": (28.5, 16.6, 1.0),  # link masses (kg)
    "lc": (0.14, 0.14, 0.07),  # COM distances along each link (m)
    "J": (0.85, 0.70, 0.18),  # link inertias about the COM, normal to the plane (kg m^2)
    "d": (2.6, 2.5, 1.5),  # joint viscous damping (N m s/rad)
    "tip_radius": 0.01,  # ball tip (m), as on the JR3 sensor of the experiment
    "torque_limit": (250.0, 150.0, 40.0),  # N m, documented normalisation of actions (ours)
}

#: Thesis Table B.3 DC motors of joints 1..3 (SI assumed), used by the optional motor model.
A465_MOTORS = {
    "Jm": (9.03e-5, 9.03e-5, 4.9e-6),
    "Ra": (0.84, 0.84, 2.7),
    "Ka": (0.188, 0.188, 0.053),
    "Kb": (0.143, 0.143, 0.053),
    "fm": (9.7e-5, 9.7e-5, 0.0223),
    "r": (100.0, 100.0, 100.0),
}


def _rod_inertia(mass, length, normal=None):
    """Principal moments of a slender rod along x: (small, mL^2/12, mL^2/12) unless given."""
    i = mass * length**2 / 12.0 if normal is None else normal
    return (max(1e-4, 0.1 * i), i, i)


def planar_a465_spec() -> ChainSpec:
    """The thesis's planar RRR arm in the vertical x-y plane, gravity along -y, joint axes +z."""
    a, m, lc, J, d = (A465_PLANAR[k] for k in ("a", "m", "lc", "J", "d"))
    links = []
    offsets = (0.0, a[0], a[1])
    for i in range(3):
        links.append(
            LinkSpec(
                name=f"link{i + 1}",
                joint="revolute",
                origin_xyz=(offsets[i], 0.0, 0.0),
                axis=(0.0, 0.0, 1.0),
                mass=m[i],
                com=(lc[i], 0.0, 0.0),
                inertia=(0.1 * J[i], J[i], J[i]),
                damping=d[i],
                visual=("box", (a[i], 0.04, 0.04), (a[i] / 2, 0.0, 0.0)),
            )
        )
    r = A465_PLANAR["tip_radius"]
    links.append(
        LinkSpec(
            name="tip",
            joint="fixed",
            origin_xyz=(a[2], 0.0, 0.0),
            visual=("sphere", (r,), (0.0, 0.0, 0.0)),
            collision=("sphere", (r,), (0.0, 0.0, 0.0)),
        )
    )
    return ChainSpec(
        name="a465_planar",
        links=tuple(links),
        gravity=(0.0, -G0, 0.0),
        notes="CRS A465 joints 2, 3, 5 (thesis App. B); x horizontal, y up; task (x, y, phi)",
        extra={"torque_limit": A465_PLANAR["torque_limit"], "tip_radius": r},
    )


def _anthropomorphic_spec(
    name, d1, a2, a3, masses, inertias, damping, torque_limit, tip, notes
) -> ChainSpec:
    """RRR arm: waist about +z, shoulder and elbow about -y (positive angle lifts the arm).

    q = 0 points the arm horizontally along the base x axis at height d1.
    """
    m1, m2, m3 = masses
    tip_r = 0.012
    if tip == "pad":
        # A rounded rubber fingertip pad (spherical cap), not a flat plate: with 3 joints the pad
        # orientation follows the forearm pitch, so a flat plate would touch the object with an
        # edge whose contact points flicker as the pitch changes. A sphere gives one contact point
        # with its normal along the object's face whatever the pitch (our choice for paper 000).
        tip_r = PAD_RADIUS
        tip_collision = ("sphere", (tip_r,), (0.0, 0.0, 0.0))
        tip_visual = ("sphere", (tip_r,), (0.0, 0.0, 0.0))
    else:
        tip_collision = ("sphere", (tip_r,), (0.0, 0.0, 0.0))
        tip_visual = ("sphere", (tip_r,), (0.0, 0.0, 0.0))
    links = (
        LinkSpec(
            name="waist",
            joint="revolute",
            axis=(0.0, 0.0, 1.0),
            mass=m1,
            com=(0.0, 0.0, d1 / 2),
            inertia=inertias[0],
            damping=damping[0],
            visual=("cylinder", (0.05, d1), (0.0, 0.0, d1 / 2)),
        ),
        LinkSpec(
            name="upper_arm",
            joint="revolute",
            origin_xyz=(0.0, 0.0, d1),
            axis=(0.0, -1.0, 0.0),
            mass=m2,
            com=(a2 / 2, 0.0, 0.0),
            inertia=inertias[1],
            damping=damping[1],
            visual=("box", (a2, 0.05, 0.05), (a2 / 2, 0.0, 0.0)),
        ),
        LinkSpec(
            name="forearm",
            joint="revolute",
            origin_xyz=(a2, 0.0, 0.0),
            axis=(0.0, -1.0, 0.0),
            mass=m3,
            com=(a3 / 2, 0.0, 0.0),
            inertia=inertias[2],
            damping=damping[2],
            visual=("box", (a3, 0.04, 0.04), (a3 / 2, 0.0, 0.0)),
        ),
        LinkSpec(
            name="tip",
            joint="fixed",
            origin_xyz=(a3, 0.0, 0.0),
            visual=tip_visual,
            collision=tip_collision,
        ),
    )
    return ChainSpec(
        name=name,
        links=links,
        gravity=(0.0, 0.0, -G0),
        notes=notes,
        extra={"torque_limit": torque_limit, "d1": d1, "a2": a2, "a3": a3, "tip_radius": tip_r},
    )


def spatial_a465_spec(tip: str = "sphere") -> ChainSpec:
    """CRS A465 joints 1-3 (placeholder, docs/papers.md A11); a3 spans the locked wrist and tool."""
    return _anthropomorphic_spec(
        "a465_spatial" + ("_pad" if tip == "pad" else ""),
        d1=0.33,
        a2=0.305,
        a3=0.53,
        masses=(10.0, 8.0, 5.0),
        # The link inertias include a placeholder reflected motor/gear inertia (docs/papers.md A11,
        # diag(3, 3, 1.5) kg m^2), lumped into the moment about each joint axis (y for the
        # shoulder and elbow, z for the waist) because PyBullet has no rotor inertia. Without it
        # K_R T_s / lambda_min(H) ~ 4 at the paper's K_R1 = 60, T_s = 9 ms and the sampled
        # velocity loop diverges (docs/papers.md AN4).
        inertias=((1.7, 1.7, 3.3), (0.3, 3.0, 3.0), (0.15, 1.5, 1.5)),
        damping=(5.0, 5.0, 2.0),
        torque_limit=(150.0, 200.0, 100.0),
        tip=tip,
        notes="CRS A465 joints 1-3, placeholder values (docs/papers.md A11)",
    )


def spatial_a255_spec(tip: str = "sphere") -> ChainSpec:
    """CRS A255 joints 1-3 (placeholder, docs/papers.md A11)."""
    return _anthropomorphic_spec(
        "a255_spatial" + ("_pad" if tip == "pad" else ""),
        d1=0.254,
        a2=0.254,
        a3=0.404,
        masses=(4.0, 3.0, 2.0),
        # reflected motor inertia diag(1, 1, 0.5) kg m^2 lumped into the links (see the A465)
        inertias=((0.55, 0.55, 1.05), (0.1, 1.0, 1.0), (0.05, 0.5, 0.5)),
        damping=(2.0, 2.0, 1.0),
        torque_limit=(60.0, 80.0, 40.0),
        tip=tip,
        notes="CRS A255 joints 1-3, placeholder values (docs/papers.md A11)",
    )


def haptic_master_spec() -> ChainSpec:
    """A light Phantom-like 3-DOF haptic master (placeholder: 0.133 m links, ~0.1 kg each)."""
    return _anthropomorphic_spec(
        "haptic_master",
        d1=0.10,
        a2=0.133,
        a3=0.133,
        masses=(0.15, 0.08, 0.06),
        inertias=((2e-4, 2e-4, 2e-4), _rod_inertia(0.08, 0.133), _rod_inertia(0.06, 0.133)),
        damping=(0.002, 0.002, 0.002),
        torque_limit=(0.5, 0.5, 0.5),
        tip="sphere",
        notes="Phantom-like haptic master, placeholder values (touches nothing)",
    )


def drillbot_spec() -> ChainSpec:
    """DRILL-BOT Cartesian PPP robot, z vertical (placeholders of docs/papers.md A15).

    Effective axis masses diag(20, 8, 3) kg: each axis carries the ones mounted on it, so the
    carriages weigh 12 (x), 5 (y) and 3 (z) kg. Viscous friction diag(20, 15, 10) N s/m.
    Actuator limit: 3.18 N m through a 5 mm lead, i.e. 2*pi*3.18/0.005 = 3996 N per axis.
    """
    f_max = 2.0 * np.pi * 3.18 / 0.005
    axes = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    masses = (12.0, 5.0, 3.0)
    damping = (20.0, 15.0, 10.0)
    names = ("carriage_x", "carriage_y", "carriage_z")
    links = tuple(
        LinkSpec(
            name=names[i],
            joint="prismatic",
            axis=axes[i],
            mass=masses[i],
            inertia=(0.05, 0.05, 0.05),
            damping=damping[i],
            visual=("box", (0.08, 0.08, 0.08), (0.0, 0.0, 0.0)),
            limit=(-0.5, 0.5),
        )
        for i in range(3)
    ) + (
        LinkSpec(
            name="tip",
            joint="fixed",
            origin_xyz=(0.0, 0.0, -0.05),
            visual=("sphere", (0.01,), (0.0, 0.0, 0.0)),
        ),
    )
    return ChainSpec(
        name="drillbot",
        links=links,
        gravity=(0.0, 0.0, -G0),
        notes="DRILL-BOT PPP robot, placeholder values (docs/papers.md A15)",
        extra={
            "torque_limit": (f_max, f_max, f_max),
            "coulomb": (5.0, 4.0, 3.0),
            "coulomb_velocity": 1e-3,
            "lead": 0.005,
        },
    )


def slider_spec(mass: float = 10.0, tip_radius: float = 0.02) -> ChainSpec:
    """1-DOF prismatic slider along x (paper 003's 1-DOF case), sphere face for one contact.

    The collision sphere sits on the slider link itself (at the tip frame's offset): PyBullet
    3.2.7 detects contacts of a fixed-joint child of a prismatic joint but never applies their
    impulses (the slider passes through the wall), so the ``tip`` link is a frame and a visual.
    The actuator limit of 1e6 N stands for the ideal force source of paper 003 (impedance masses
    down to 0.01 kg command ~1e5 N at impact).
    """
    offset = 0.03 + tip_radius
    links = (
        LinkSpec(
            name="slider",
            joint="prismatic",
            axis=(1.0, 0.0, 0.0),
            mass=mass,
            inertia=(0.01, 0.01, 0.01),
            visual=("box", (0.06, 0.06, 0.06), (0.0, 0.0, 0.0)),
            collision=("sphere", (tip_radius,), (offset, 0.0, 0.0)),
            limit=(-1.0, 1.0),
        ),
        LinkSpec(
            name="tip",
            joint="fixed",
            origin_xyz=(offset, 0.0, 0.0),
            visual=("sphere", (tip_radius,), (0.0, 0.0, 0.0)),
        ),
    )
    return ChainSpec(
        name="slider",
        links=links,
        gravity=(0.0, 0.0, -G0),
        notes="1-DOF impact slider along x (placeholder, paper 003)",
        extra={"torque_limit": (1.0e6,), "tip_radius": tip_radius},
    )


# --------------------------------------------------------------------------- models


class ArmModel:
    """What a controller may know of a robot: kinematics and dynamics from its table.

    ``task`` selects the task coordinates: "planar" (x, y, phi) for a planar arm with joint axes
    along z, or "position" (tip x, y, z in the world frame). ``base_xyz``/``base_yaw`` place the
    base in the world (the URDF is loaded with the same pose).

    Shapes: q, dq (n,); fk -> (m,); jacobian -> (m, n); mass_matrix -> (n, n).
    """

    def __init__(self, spec: ChainSpec, task: str = "position", base_xyz=(0, 0, 0), base_yaw=0.0):
        if task not in ("planar", "position"):
            raise ValueError(f"task must be 'planar' or 'position', got {task!r}")
        self.spec = spec
        self.chain = ChainModel(spec)
        self.n = self.chain.n
        self.task = task
        self.base_xyz = np.asarray(base_xyz, float)
        self.base_yaw = float(base_yaw)
        c, s = np.cos(base_yaw), np.sin(base_yaw)
        self.base_R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.D = self.chain.D
        self._damping = np.diag(self.D).copy()
        self.torque_limit = np.asarray(spec.extra["torque_limit"], float)
        self.tip_link = len(spec.links) - 1

    # kinematics -------------------------------------------------------------------
    def tip_position(self, q):
        """Tip (last link origin) in the world frame, (3,)."""
        return self.base_xyz + self.base_R @ self.chain.tip_position(q)

    def fk(self, q):
        """Task coordinates: (x, y, phi) for "planar", tip position for "position"."""
        p = self.tip_position(q)
        if self.task == "planar":
            return np.array([p[0], p[1], np.sum(q) + self.base_yaw])
        return p

    def jacobian(self, q):
        """Analytic task Jacobian: rows (vx, vy, wz) for "planar", (vx, vy, vz) otherwise."""
        J = self.chain.point_jacobian(q, self.tip_link)
        Jv = self.base_R @ J[:3]
        if self.task == "planar":
            return np.vstack([Jv[:2], J[5:6]])
        return Jv

    def jacobian_dot(self, q, u):
        """Derivative of the task Jacobian along u (dJ/dt when dq = u), by complex step."""
        qc = np.asarray(q, float).astype(complex) + 1e-30j * np.asarray(u, float)
        Jc = self.chain.point_jacobian(qc, self.tip_link)
        Jv = self.base_R @ Jc[:3]
        Jt = np.vstack([Jv[:2], Jc[5:6]]) if self.task == "planar" else Jv
        return Jt.imag / 1e-30

    # dynamics ---------------------------------------------------------------------
    def mass_matrix(self, q):
        return self.chain.mass_matrix(q)

    def coriolis_matrix(self, q, dq):
        return self.chain.coriolis_matrix(q, dq)

    def gravity(self, q):
        """g(q) = rnea(q, 0, 0), (n,)."""
        z = np.zeros(self.n)
        return self.chain.rnea(q, z, z)

    def inverse_dynamics(self, q, dq, ddq):
        """H ddq + C(q, dq) dq + D dq + g(q) by recursive Newton-Euler, (n,)."""
        # D is diagonal: D dq as the product of its diagonal, the same values as the matmul
        return self.chain.rnea(q, dq, ddq) + self._damping * np.asarray(dq, float)

    def ik(self, x):
        raise NotImplementedError(f"no closed-form IK for {self.spec.name}")

    def max_tip_force(self, q, torque_limit=None) -> float:
        """The largest tip force (N) the actuators can hold statically at q: the force part of
        the wrench J(q)^-T tau over the vertices of the torque box |tau_i| <= limit_i (the
        plausibility bound of the contact envs is a multiple of it)."""
        limit = self.torque_limit if torque_limit is None else np.asarray(torque_limit, float)
        corners = np.array(list(itertools.product(*[(-t, t) for t in limit]))).T
        wrench = np.linalg.lstsq(self.jacobian(q).T, corners, rcond=None)[0]
        force = wrench[:2] if self.task == "planar" else wrench
        return float(np.max(np.linalg.norm(force, axis=0)))


class PlanarA465Model(ArmModel):
    """The thesis's planar A465 in closed form (thesis App. B, docs/papers.md T1-T7).

    Parameters p1..p14 [B.40-B.53] with the corrections p2 = m2 lc2^2 + m3(l2^2 + lc3^2) + J2 + J3
    and p5 = m3 l1 lc3, and the Christoffel C (docs/papers.md T1: the printed C fails Property 2.2).
    ``motors=True`` lumps the DC-motor terms of Table B.3 into p1'-p3', p9'-p11' [B.36-B.39].
    """

    def __init__(self, motors: bool = False, base_xyz=(0, 0, 0)):
        super().__init__(planar_a465_spec(), task="planar", base_xyz=base_xyz)
        self.a = np.asarray(A465_PLANAR["a"], float)
        self._a = tuple(self.a.tolist())  # the floats of the closed forms
        self._bxy = tuple(self.base_xyz.tolist()[:2])
        self.motors = motors
        self.p = self.parameters(motors)
        self.D = np.diag(self.p[8:11])

    @staticmethod
    def parameters(motors: bool = False) -> np.ndarray:
        """theta_R = [p1 ... p14] [B.40-B.53] (corrected p2, p5), optionally motor-lumped."""
        (l1, l2, _), (m1, m2, m3), (c1, c2, c3), (J1, J2, J3) = (
            A465_PLANAR[k] for k in ("a", "m", "lc", "J")
        )
        d = A465_PLANAR["d"]
        p = np.array(
            [
                m1 * c1**2 + m2 * (l1**2 + c2**2) + m3 * (l1**2 + l2**2 + c3**2) + J1 + J2 + J3,
                m2 * c2**2 + m3 * (l2**2 + c3**2) + J2 + J3,  # p2 [CORR] l2^2 (docs/papers.md T3)
                m3 * c3**2 + J3,
                m2 * l1 * c2 + m3 * l1 * l2,
                m3 * l1 * c3,  # p5 [CORR] lc3 (docs/papers.md T2)
                m3 * l2 * c3,
                m2 * c2**2 + m3 * (l2**2 + c3**2) + J2 + J3,
                m3 * c3**2 + J3,
                d[0],
                d[1],
                d[2],
                m1 * c1 + (m2 + m3) * l1,
                m2 * c2 + m3 * l2,
                m3 * c3,
            ]
        )
        if motors:
            reflected_inertia, reflected_damping, _ = motor_terms()
            p[0:3] += reflected_inertia
            p[8:11] += reflected_damping
        return p

    # The closed forms below run on plain floats with the math module (bitwise equal to numpy's
    # cos/sin on this project's machine, several times cheaper on scalars).
    def pose(self, q) -> tuple:
        """[B.4-B.5] (x, y, phi) as a tuple of floats (the closed form :meth:`fk` returns as an
        array)."""
        a1, a2, a3 = self._a
        q1, q2, q3 = floats3(q)
        q12 = q1 + q2
        q123 = q12 + q3
        bx, by = self._bxy
        return (
            bx + a1 * math.cos(q1) + a2 * math.cos(q12) + a3 * math.cos(q123),
            by + a1 * math.sin(q1) + a2 * math.sin(q12) + a3 * math.sin(q123),
            q123,
        )

    def fk(self, q):
        """[B.4-B.5] (x, y, phi), (3,)."""
        return np.array(self.pose(q))

    def tip_position(self, q):
        x = self.fk(q)
        return np.array([x[0], x[1], self.base_xyz[2]])

    def jacobian(self, q):
        """Analytic Jacobian of (x, y, phi) (docs/papers.md TN1); det J = a1 a2 sin q2."""
        a1, a2, a3 = self.a.tolist()
        q1, q2, q3 = floats3(q)
        q12 = q1 + q2
        q123 = q12 + q3
        s1, s12, s123 = math.sin(q1), math.sin(q12), math.sin(q123)
        c1, c12, c123 = math.cos(q1), math.cos(q12), math.cos(q123)
        return np.array(
            [
                [-a1 * s1 - a2 * s12 - a3 * s123, -a2 * s12 - a3 * s123, -a3 * s123],
                [a1 * c1 + a2 * c12 + a3 * c123, a2 * c12 + a3 * c123, a3 * c123],
                [1.0, 1.0, 1.0],
            ]
        )

    def jacobian_dot(self, q, u):
        """Closed-form dJ/dt along u (dq = u) of the analytic Jacobian, (3, 3), on plain floats
        (math.cos/sin equal numpy's here; ~10x cheaper than numpy on scalars)."""
        a1, a2, a3 = self.a.tolist()
        q1, q2, q3 = floats3(q)
        d1, d2, d3 = floats3(u)
        th1, th2 = q1, q1 + q2  # absolute link angles and rates (cumulative sums)
        th3, w1, w2 = th2 + q3, d1, d1 + d2
        w3 = w2 + d3
        rx1, rx2, rx3 = a1 * math.cos(th1) * w1, a2 * math.cos(th2) * w2, a3 * math.cos(th3) * w3
        ry1, ry2, ry3 = a1 * math.sin(th1) * w1, a2 * math.sin(th2) * w2, a3 * math.sin(th3) * w3
        # column j collects the links j..3
        return np.array(
            [
                [-(rx3 + rx2 + rx1), -(rx3 + rx2), -rx3],
                [-(ry3 + ry2 + ry1), -(ry3 + ry2), -ry3],
                [0.0, 0.0, 0.0],
            ]
        )

    def inverse_dynamics(self, q, dq, ddq):
        """H ddq + C dq + D dq + g from the closed forms (2.8)."""
        dq = np.asarray(dq, float)
        return (
            self.mass_matrix(q) @ ddq
            + self.coriolis_matrix(q, dq) @ dq
            + self.D @ dq
            + self.gravity(q)
        )

    def ik(self, x, elbow_up: bool = True):
        """[B.6-B.14] closed-form IK of (x, y, phi); elbow up takes sin q2 < 0."""
        a1, a2, a3 = self.a.tolist()
        x0, x1, phi = floats3(x)
        bx, by, _ = self.base_xyz.tolist()
        xc = x0 - bx - a3 * math.cos(phi)
        yc = x1 - by - a3 * math.sin(phi)
        c2 = (xc**2 + yc**2 - a1**2 - a2**2) / (2 * a1 * a2)
        if abs(c2) > 1.0:
            raise ValueError(f"pose {tuple(np.round(x, 4))} is out of reach")
        s2 = -math.sqrt(1.0 - c2**2) if elbow_up else math.sqrt(1.0 - c2**2)
        q2 = math.atan2(s2, c2)
        q1 = math.atan2(yc, xc) - math.atan2(a2 * s2, a1 + a2 * c2)
        return np.array([q1, q2, phi - q1 - q2])

    def mass_matrix(self, q):
        """[B.16-B.24]."""
        p = self.p.tolist()
        _, q2, q3 = floats3(q)
        c2, c3, c23 = math.cos(q2), math.cos(q3), math.cos(q2 + q3)
        h11 = p[0] + 2 * p[3] * c2 + 2 * p[4] * c23 + 2 * p[5] * c3
        h12 = p[6] + p[3] * c2 + p[4] * c23 + 2 * p[5] * c3
        h13 = p[7] + p[4] * c23 + p[5] * c3
        h22 = p[1] + 2 * p[5] * c3
        h23 = p[7] + p[5] * c3
        return np.array([[h11, h12, h13], [h12, h22, h23], [h13, h23, p[2]]])

    def coriolis_matrix(self, q, dq):
        """Christoffel C, the [CORR] of (B.25)-(B.33) (docs/papers.md T1)."""
        p = self.p.tolist()
        _, q2, q3 = floats3(q)
        s2, s3, s23 = math.sin(q2), math.sin(q3), math.sin(q2 + q3)
        d1, d2, d3 = floats3(dq)
        a = p[3] * s2 + p[4] * s23
        b = p[4] * s23 + p[5] * s3
        c = p[5] * s3
        return np.array(
            [
                [-a * d2 - b * d3, -a * (d1 + d2) - b * d3, -b * (d1 + d2 + d3)],
                [a * d1 - c * d3, -c * d3, -c * (d1 + d2 + d3)],
                [p[4] * s23 * d1 + c * (d1 + d2), c * (d1 + d2), 0.0],
            ]
        )

    def gravity(self, q):
        """[B.35] with g0 = 9.81 along -y."""
        p = self.p.tolist()
        q1, q2, q3 = floats3(q)
        c1, c12, c123 = math.cos(q1), math.cos(q1 + q2), math.cos(q1 + q2 + q3)
        return np.array(
            [
                G0 * (p[11] * c1 + p[12] * c12 + p[13] * c123),
                G0 * (p[12] * c12 + p[13] * c123),
                G0 * (p[13] * c123),
            ]
        )

    def regressor(self, q, dq, v, u):
        """Y(q, dq, v, u) with H u + C(q, dq) v + D v + g = Y theta_R [2.16], (3, 14)."""
        c1, c12, c123 = np.cos(q[0]), np.cos(q[0] + q[1]), np.cos(q[0] + q[1] + q[2])
        c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
        s2, s3, s23 = np.sin(q[1]), np.sin(q[2]), np.sin(q[1] + q[2])
        d1, d2, d3 = dq
        v1, v2, v3 = v
        u1, u2, u3 = u
        Y = np.zeros((3, 14))
        Y[0, 0], Y[1, 1], Y[2, 2] = u1, u2, u3
        Y[0, 3] = c2 * (2 * u1 + u2) - s2 * (d1 * v2 + d2 * v1 + d2 * v2)
        Y[1, 3] = c2 * u1 + s2 * d1 * v1
        Y[0, 4] = c23 * (2 * u1 + u2 + u3) - s23 * (d1 * (v2 + v3) + (d2 + d3) * (v1 + v2 + v3))
        Y[1, 4] = Y[2, 4] = c23 * u1 + s23 * d1 * v1
        Y[0, 5] = Y[1, 5] = c3 * (2 * u1 + 2 * u2 + u3) - s3 * (
            (d1 + d2) * v3 + d3 * (v1 + v2 + v3)
        )
        Y[2, 5] = c3 * (u1 + u2) + s3 * (d1 + d2) * (v1 + v2)
        Y[0, 6], Y[1, 6] = u2, u1
        Y[0, 7], Y[1, 7], Y[2, 7] = u3, u3, u1 + u2
        Y[0, 8], Y[1, 9], Y[2, 10] = v1, v2, v3
        Y[0, 11] = G0 * c1
        Y[0, 12] = Y[1, 12] = G0 * c12
        Y[0, 13] = Y[1, 13] = Y[2, 13] = G0 * c123
        return Y


def motor_terms():
    """Reflected motor inertia r^2 Jm, damping r^2 (fm + Ka Kb / Ra), and volts per N m [B.36-B.39].

    Returns three (3,) arrays; V = volts_per_torque * tau.
    """
    m = {k: np.asarray(v, float) for k, v in A465_MOTORS.items()}
    inertia = m["r"] ** 2 * m["Jm"]
    damping = m["r"] ** 2 * (m["fm"] + m["Ka"] * m["Kb"] / m["Ra"])
    volts_per_torque = m["Ra"] / (m["r"] * m["Ka"])
    return inertia, damping, volts_per_torque


class AnthropomorphicModel(ArmModel):
    """An RRR arm from :func:`_anthropomorphic_spec` with closed-form kinematics and IK (elbow
    up); the tests check them against the table model and PyBullet. The base turns about z only
    (``base_yaw``).

    Arrays (or sequences of 3 floats) in, arrays out; the closed forms run on plain floats inside
    (numpy's per-call cost is several times the arithmetic on 3-vectors).
    """

    def __init__(self, spec: ChainSpec, base_xyz=(0, 0, 0), base_yaw=0.0):
        super().__init__(spec, task="position", base_xyz=base_xyz, base_yaw=base_yaw)
        self.d1, self.a2, self.a3 = (float(spec.extra[k]) for k in ("d1", "a2", "a3"))
        self._base = tuple(self.base_xyz.tolist())
        self._cs = (math.cos(self.base_yaw), math.sin(self.base_yaw))

    def kinematics(self, q, jacobian: bool = True):
        """The closed forms on floats: the tip position p (3 floats) and, with ``jacobian``, the
        rows of d p / d q (3 x 3 floats), from one set of sines and cosines.

        Joint 1 about +z, joints 2-3 about -y: r = a2 c2 + a3 c23 (reach), z = d1 + a2 s2 + a3 s23,
        p = base + R_z(yaw) (r c1, r s1, z)."""
        q1, q2, q3 = floats3(q)
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2 = math.cos(q2), math.sin(q2)
        c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
        a2, a3 = self.a2, self.a3
        r = a2 * c2 + a3 * c23
        px, py = r * c1, r * s1
        (bx, by, bz), (c, s) = self._base, self._cs
        p = (bx + (c * px - s * py), by + (s * px + c * py), bz + (self.d1 + a2 * s2 + a3 * s23))
        if not jacobian:
            return p
        dr2, dr3 = -a2 * s2 - a3 * s23, -a3 * s23  # dr/dq2, dr/dq3
        # rows (x, y) of the arm-frame Jacobian, turned by the base yaw; row z is unturned
        x0, x1, x2 = -r * s1, dr2 * c1, dr3 * c1
        y0, y1, y2 = r * c1, dr2 * s1, dr3 * s1
        J = (
            (c * x0 - s * y0, c * x1 - s * y1, c * x2 - s * y2),
            (s * x0 + c * y0, s * x1 + c * y1, s * x2 + c * y2),
            (0.0, r, a3 * c23),
        )
        return p, J

    def _joint_angles(self, x, elbow_up: bool) -> tuple:
        """The closed-form IK on floats: tip position (world) -> (q1, q2, q3); elbow up has
        q3 < 0 (-y joint axes). ValueError out of reach."""
        (bx, by, bz), (c, s) = self._base, self._cs
        x0, x1, x2 = floats3(x)
        dx, dy = x0 - bx, x1 - by
        px, py, pz = c * dx + s * dy, c * dy - s * dx, x2 - bz
        a2, a3 = self.a2, self.a3
        q1 = math.atan2(py, px)
        r = math.hypot(px, py)
        z = pz - self.d1
        c3 = (r * r + z * z - a2 * a2 - a3 * a3) / (2 * a2 * a3)
        if abs(c3) > 1.0:
            raise ValueError(f"point {tuple(np.round(x, 4))} is out of reach of {self.spec.name}")
        s3 = math.sqrt(1.0 - c3 * c3)
        if elbow_up:
            s3 = -s3
        q2 = math.atan2(z, r) - math.atan2(a3 * s3, a2 + a3 * c3)
        return q1, q2, math.atan2(s3, c3)

    # ------------------------------------------------------------------- the API
    def fk(self, q):
        """Tip position in the world, (3,) (see :meth:`kinematics`)."""
        return np.array(self.kinematics(q, jacobian=False))

    tip_position = fk

    def jacobian(self, q):
        """Closed-form d fk / dq in the world frame, (3, 3)."""
        return np.array(self.kinematics(q)[1])

    def fk_jacobian(self, q):
        """(fk(q), jacobian(q)) from one set of sines and cosines."""
        p, J = self.kinematics(q)
        return np.array(p), np.array(J)

    def ik(self, x, elbow_up: bool = True):
        """Tip position (world) -> q, (3,); elbow up has q3 < 0. ValueError out of reach."""
        return np.array(self._joint_angles(x, elbow_up))

    def ik_velocity(self, x, dx):
        """(q, dq) = (ik(x), jacobian(q)^-1 dx), (3,) each, elbow up; ValueError out of reach,
        ``numpy.linalg.LinAlgError`` where the Jacobian is exactly singular."""
        q = self._joint_angles(x, True)
        return np.array(q), solve3(self.kinematics(q)[1], dx)

    def jacobian_dot(self, q, u):
        """dJ/dt along u (dq = u) of :meth:`jacobian`, in closed form, (3, 3)."""
        q1, q2, q3 = floats3(q)
        u1, u2, u3 = floats3(u)
        c1, s1 = math.cos(q1), math.sin(q1)
        c2, s2 = math.cos(q2), math.sin(q2)
        c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
        a2, a3 = self.a2, self.a3
        r = a2 * c2 + a3 * c23
        dr2, dr3 = -a2 * s2 - a3 * s23, -a3 * s23
        u23 = u2 + u3
        r_dot = dr2 * u2 + dr3 * u3
        dr2_dot = -a2 * c2 * u2 - a3 * c23 * u23
        dr3_dot = -a3 * c23 * u23
        x0, x1, x2 = (
            -r_dot * s1 - r * c1 * u1,
            dr2_dot * c1 - dr2 * s1 * u1,
            dr3_dot * c1 - dr3 * s1 * u1,
        )
        y0, y1, y2 = (
            r_dot * c1 - r * s1 * u1,
            dr2_dot * s1 + dr2 * c1 * u1,
            dr3_dot * s1 + dr3 * c1 * u1,
        )
        c, s = self._cs
        return np.array(
            (
                (c * x0 - s * y0, c * x1 - s * y1, c * x2 - s * y2),
                (s * x0 + c * y0, s * x1 + c * y1, s * x2 + c * y2),
                (0.0, r_dot, -a3 * s23 * u23),
            )
        )


class CartesianModel(ArmModel):
    """DRILL-BOT: constant diagonal M, C = 0, g = (0, 0, m_z g0), J = I (docs/papers.md A15)."""

    def __init__(self, spec: ChainSpec | None = None, base_xyz=(0, 0, 0)):
        super().__init__(spec or drillbot_spec(), task="position", base_xyz=base_xyz)
        masses = [link.mass for link in self.spec.links if link.joint != "fixed"]
        self.M = np.diag([sum(masses[i:]) for i in range(3)])
        self.tip_offset = np.asarray(self.spec.links[-1].origin_xyz, float)
        self.coulomb = np.asarray(self.spec.extra["coulomb"], float)
        self.coulomb_velocity = float(self.spec.extra["coulomb_velocity"])

    def fk(self, q):
        return self.base_xyz + np.asarray(q, float) + self.tip_offset

    def tip_position(self, q):
        return self.fk(q)

    def jacobian(self, q):
        return np.eye(3)

    def jacobian_dot(self, q, u):
        return np.zeros((3, 3))

    def mass_matrix(self, q):
        return self.M.copy()

    def coriolis_matrix(self, q, dq):
        return np.zeros((3, 3))

    def gravity(self, q):
        return np.array([0.0, 0.0, self.M[2, 2] * G0])

    def friction(self, dq):
        """Viscous plus smoothed Coulomb friction f(dq) (docs/papers.md A15 placeholders)."""
        dq = np.asarray(dq, float)
        return self.D @ dq + self.coulomb * np.tanh(dq / self.coulomb_velocity)

    def ik(self, x):
        return np.asarray(x, float) - self.base_xyz - self.tip_offset


class SliderModel(ArmModel):
    """The 1-DOF impact slider: M x'' = u (no gravity along the axis, no damping)."""

    def __init__(self, spec: ChainSpec | None = None, base_xyz=(0, 0, 0)):
        super().__init__(spec or slider_spec(), task="position", base_xyz=base_xyz)
        self.mass = sum(link.mass for link in self.spec.links)
        self.tip_offset = float(self.spec.links[-1].origin_xyz[0])

    def fk(self, q):
        return np.array([self.base_xyz[0] + q[0] + self.tip_offset])

    def jacobian(self, q):
        return np.ones((1, 1))

    def mass_matrix(self, q):
        return np.array([[self.mass]])

    def coriolis_matrix(self, q, dq):
        return np.zeros((1, 1))

    def gravity(self, q):
        return np.zeros(1)

    def ik(self, x):
        return np.array([x[0] - self.base_xyz[0] - self.tip_offset])


#: Every robot with its URDF file name, its ChainSpec factory and its model class.
ROBOTS = {
    "a465_planar": (planar_a465_spec, lambda: PlanarA465Model()),
    "a465_spatial": (spatial_a465_spec, lambda: AnthropomorphicModel(spatial_a465_spec())),
    "a465_spatial_pad": (
        lambda: spatial_a465_spec("pad"),
        lambda: AnthropomorphicModel(spatial_a465_spec("pad")),
    ),
    "a255_spatial": (spatial_a255_spec, lambda: AnthropomorphicModel(spatial_a255_spec())),
    "a255_spatial_pad": (
        lambda: spatial_a255_spec("pad"),
        lambda: AnthropomorphicModel(spatial_a255_spec("pad")),
    ),
    "haptic_master": (haptic_master_spec, lambda: AnthropomorphicModel(haptic_master_spec())),
    "drillbot": (drillbot_spec, lambda: CartesianModel()),
    "slider": (slider_spec, lambda: SliderModel()),
}
