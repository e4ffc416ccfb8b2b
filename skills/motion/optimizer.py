"""TrajOpt-style trajectory optimisation by sequential convex programming (one QP per step).

The thesis' cost (ch. 5): sum_t (q_{t+1}-q_t)' Q1 (q_{t+1}-q_t) + (q_t-q_nom)' Q2 (q_t-q_nom),
with joint limits and per-step velocity limits as hard linear constraints, and the nonconvex
parts linearised around the current iterate with analytic Jacobians from pinocchio:

- goal pose (6-D, or 5-D with a free axis) and per-waypoint poses (Cartesian moves): L1
  penalties of the linearised residual (TrajOpt's exact penalty);
- path orientation constraints on every waypoint: keep a tool axis along a world axis within a
  tolerance ("keep the spoon level"), or rotate only about one world axis ("turn a handle");
- collision avoidance: a hinge on the signed distance (pybullet closest points in the planning
  scene) below a safety margin, at the waypoints and at the midpoints between them.

Each QP is sparse and solved by Clarabel (interior point, sparse LDL); a box trust region is
grown or shrunk on the ratio of true to predicted merit improvement; the penalty weight grows
when the constraints are still violated.  The result states its constraint violations in numbers.
"""

from __future__ import annotations

import time

import clarabel
import numpy as np
import scipy.sparse as sp

from adl_exec.geometry import unit
from skills.motion.kinematics import RobotKinematics
from skills.motion.opt_problem import OptResult, PathConstraint, PoseTarget, Problem, Settings
from skills.motion.opt_terms import (
    _basis_perpendicular,
    _cross,
    _error_but_about,
    _left_jacobian_inverse,
    _rotation_log,
    _Rows,
    resample,
)
from skills.motion.scene import PlanningScene

__all__ = ["OptResult", "PathConstraint", "PoseTarget", "Problem", "Settings",
           "TrajectoryOptimiser", "resample"]

_CLARABEL = clarabel.DefaultSettings()
_CLARABEL.verbose = False














# --- the linearised pieces ---------------------------------------------------------------------










class TrajectoryOptimiser:
    """Sequential convex optimisation of a joint path for the arm in a planning scene."""

    def __init__(self, kin: RobotKinematics, scene: PlanningScene,
                 settings: Settings | None = None) -> None:
        self.kin, self.scene = kin, scene
        self.s = settings or Settings()
        # the scene's robot link (pybullet index) -> the model's frame of that link
        self._link_frames = {i: kin.model.getFrameId(name)
                             for i, name in scene.link_names.items()
                             if i >= 0 and kin.model.existFrame(name)}

    # --- residuals ----------------------------------------------------------------------------
    def _equalities(self, X: np.ndarray, prob: Problem, var: np.ndarray) -> _Rows:
        rows = _Rows()
        for target in prob.poses:
            t = target.index % len(X)
            T, J = self.kin.fk(X[t]), self.kin.jacobian(X[t])
            e_p = T[:3, 3] - target.T[:3, 3]
            Jr = J[3:]
            if target.free_axis is None:
                e_r = _rotation_log(T[:3, :3] @ target.T[:3, :3].T)
                Jr = _left_jacobian_inverse(e_r) @ Jr
            else:
                e_r, M = _error_but_about(T[:3, :3], target.T[:3, :3], unit(target.free_axis))
                Jr = M @ Jr
            for k in range(3):
                if var[t] >= 0:
                    rows.add(e_p[k], [(var[t], J[k])])
                    rows.add(e_r[k], [(var[t], Jr[k])])
        return rows

    def _inequalities(self, X: np.ndarray, prob: Problem, var: np.ndarray) -> tuple[_Rows, float]:
        """g + J dx <= 0 rows: path orientation and collision; also the least signed distance."""
        rows = _Rows()
        for c in prob.path:
            u1, u2 = _basis_perpendicular(c.world_axis)
            bound = np.sin(c.tolerance) / np.sqrt(2.0)
            for t in range(len(X)):
                if var[t] < 0:
                    continue
                T, J = self.kin.fk(X[t]), self.kin.jacobian(X[t])
                Jw = J[3:]
                if c.kind == "level":
                    a = T[:3, :3] @ c.tool_axis
                    if a @ c.world_axis < 0:     # keep the axis pointing along, not against
                        a = -a
                    for u in (u1, u2):
                        e, g = u @ a, _cross(a, u) @ Jw
                        rows.add(e - bound, [(var[t], g)])
                        rows.add(-e - bound, [(var[t], -g)])
                else:   # rotate only about world_axis
                    r, M = _error_but_about(T[:3, :3], c.reference, unit(c.world_axis))
                    MJ = M @ Jw
                    for u in (u1, u2):
                        e, g = u @ r, u @ MJ
                        rows.add(e - bound, [(var[t], g)])
                        rows.add(-e - bound, [(var[t], -g)])
        min_sd = np.inf
        checks = [(t, None) for t in range(len(X))] + [(t, t + 1) for t in range(len(X) - 1)]
        for t0, t1 in checks:
            q = X[t0] if t1 is None else 0.5 * (X[t0] + X[t1])
            for link, sd, normal, point in self.scene.closest(q, prob.allowed,
                                                              prob.safety + 0.03):
                min_sd = min(min_sd, sd)
                frame = self._link_frames.get(link)
                if frame is None:
                    continue
                g = -(normal @ self.kin.point_jacobian(q, frame, point))
                value = prob.safety - sd
                if t1 is None:
                    blocks = [(var[t0], g)] if var[t0] >= 0 else []
                else:
                    blocks = [(var[i], 0.5 * g) for i in (t0, t1) if var[i] >= 0]
                if blocks:
                    rows.add(value, blocks)
        return rows, min_sd

    # --- merit --------------------------------------------------------------------------------
    def _smooth_cost(self, X: np.ndarray, q_nom: np.ndarray) -> float:
        d = np.diff(X, axis=0)
        return float(self.s.q1 * np.sum(d * d) + self.s.q2 * np.sum((X - q_nom) ** 2))

    def _merit(self, X: np.ndarray, prob: Problem, var: np.ndarray, q_nom: np.ndarray,
               mu: float) -> tuple[float, dict[str, float]]:
        eq = self._equalities(X, prob, var)
        ineq, min_sd = self._inequalities(X, prob, var)
        v_eq = float(np.sum(np.abs(eq.r)))
        v_in = float(np.sum(np.clip(ineq.r, 0, None)))
        viol = {"pose": float(np.max(np.abs(eq.r))) if eq.r else 0.0,
                "ineq": float(np.max(np.clip(ineq.r, 0, None))) if ineq.r else 0.0,
                "min_clearance": float(min_sd) if np.isfinite(min_sd) else 1.0}
        return self._smooth_cost(X, q_nom) + mu * (v_eq + v_in), viol

    # --- the SCP loop -------------------------------------------------------------------------
    def optimise(self, prob: Problem, seed: np.ndarray) -> OptResult:
        """Optimise from ``seed`` (any number of waypoints; resampled to ``n_waypoints``)."""
        t_start = time.perf_counter()
        s = self.s
        X = resample(np.asarray(seed, float), prob.n_waypoints)
        X[0] = prob.q_start
        if prob.q_goal is not None:
            X[-1] = prob.q_goal
        N, dof = X.shape
        free = [t for t in range(1, N) if not (t == N - 1 and prob.q_goal is not None)]
        var = -np.ones(N, dtype=int)
        for k, t in enumerate(free):
            var[t] = k * dof
        n = len(free) * dof
        q_nom = prob.q_nom if prob.q_nom is not None else X[0]
        P_smooth, c_smooth = self._smooth_qp(N, var, X, q_nom)
        G_step, h_step_fn = self._step_limits(N, var)
        mu, trust = s.penalty, s.trust
        merit, viol = self._merit(X, prob, var, q_nom, mu)
        iterations = qps = 0
        reason = "converged"
        for _round in range(s.max_penalty_rounds + 1):
            while iterations < s.max_iterations:
                if time.perf_counter() - t_start > s.time_budget:
                    reason = f"time budget of {s.time_budget:.1f} s exhausted"
                    break
                iterations += 1
                eq = self._equalities(X, prob, var)
                ineq, _ = self._inequalities(X, prob, var)
                x0 = np.concatenate([X[t] for t in free])
                improved = False
                while trust > s.min_trust:
                    qps += 1
                    dx = self._solve_qp(x0, n, P_smooth, c_smooth, eq, ineq, G_step, h_step_fn(X),
                                        mu, trust)
                    if dx is None:
                        trust *= 0.5
                        continue
                    X_new = X.copy()
                    for k, t in enumerate(free):
                        X_new[t] = np.clip(X[t] + dx[k * dof:(k + 1) * dof], self.kin.lower,
                                           self.kin.upper)
                    new_merit, new_viol = self._merit(X_new, prob, var, q_nom, mu)
                    predicted = merit - self._model_merit(x0 + dx, x0, P_smooth, c_smooth, eq,
                                                         ineq, mu, X, var, q_nom)
                    actual = merit - new_merit
                    if predicted > 0 and actual / predicted > s.improve_ratio:
                        X, merit, viol = X_new, new_merit, new_viol
                        trust = min(trust * 1.5, 1.0) if actual / predicted > 0.75 else trust
                        improved = actual > s.tol * max(abs(merit), 1e-3)
                        break
                    trust *= 0.5
                if not improved:
                    break
            if viol["pose"] < 2e-3 and viol["ineq"] < 1e-3:
                break
            if reason != "converged" or _round == s.max_penalty_rounds:
                break
            mu *= s.penalty_growth
            trust = max(trust, 0.1)
            merit, viol = self._merit(X, prob, var, q_nom, mu)
        ok = viol["pose"] < 2e-3 and viol["ineq"] < 1e-3
        if not ok and reason == "converged":
            reason = (f"constraints violated after {iterations} iterations: pose residual "
                      f"{viol['pose']:.4f}, inequality {viol['ineq']:.4f} (clearance "
                      f"{viol['min_clearance'] * 1000:.1f} mm)")
        elif not ok:
            reason += f" with constraints violated (pose {viol['pose']:.4f}, ineq " \
                      f"{viol['ineq']:.4f})"
        return OptResult(X, ok, "ok" if ok else reason, iterations, qps,
                         (time.perf_counter() - t_start) * 1e3, viol)

    def _smooth_qp(self, N: int, var: np.ndarray, X: np.ndarray,
                   q_nom: np.ndarray) -> tuple[sp.csc_matrix, np.ndarray]:
        """The quadratic cost 0.5 x'Px + c'x over the free waypoints (fixed ones folded in)."""
        dof = X.shape[1]
        n = int(np.sum(var >= 0)) * dof
        rows, cols, vals = [], [], []
        c = np.zeros(n)
        idx = np.arange(dof)

        def add(i: int, j: int, w: float) -> None:
            rows.extend(var[i] + idx)
            cols.extend(var[j] + idx)
            vals.extend([w] * dof)

        for t in range(N - 1):
            a, b = t, t + 1
            for i, j, w in ((a, a, 1), (b, b, 1), (a, b, -1), (b, a, -1)):
                if var[i] >= 0 and var[j] >= 0:
                    add(i, j, 2 * self.s.q1 * w)
            for i, j in ((a, b), (b, a)):      # a free waypoint next to a fixed one
                if var[i] >= 0 and var[j] < 0:
                    c[var[i]:var[i] + dof] -= 2 * self.s.q1 * X[j]
        for t in range(N):
            if var[t] >= 0:
                add(t, t, 2 * self.s.q2)
                c[var[t]:var[t] + dof] -= 2 * self.s.q2 * q_nom
        return sp.csc_matrix((vals, (rows, cols)), shape=(n, n)), c

    def _step_limits(self, N: int, var: np.ndarray):
        """|q_{t+1} - q_t| <= max_step as G x <= h (fixed neighbours go to h)."""
        dof = self.kin.lower.shape[0]
        n = int(np.sum(var >= 0)) * dof
        rows, cols, vals = [], [], []
        k = 0
        pairs = []
        for t in range(N - 1):
            for sign in (1.0, -1.0):
                for j in range(dof):
                    if var[t + 1] >= 0:
                        rows.append(k), cols.append(var[t + 1] + j), vals.append(sign)
                    if var[t] >= 0:
                        rows.append(k), cols.append(var[t] + j), vals.append(-sign)
                    pairs.append((t, j, sign))
                    k += 1
        G = sp.csc_matrix((vals, (rows, cols)), shape=(k, n))

        def h(X: np.ndarray) -> np.ndarray:
            out = np.full(k, self.s.max_step)
            for i, (t, j, sign) in enumerate(pairs):
                if var[t + 1] < 0:
                    out[i] -= sign * X[t + 1, j]
                if var[t] < 0:
                    out[i] += sign * X[t, j]
            return out

        return G, h

    def _model_merit(self, x: np.ndarray, x0: np.ndarray, P, c, eq: _Rows, ineq: _Rows,
                     mu: float, X: np.ndarray, var: np.ndarray, q_nom: np.ndarray) -> float:
        n = len(x)
        dx = x - x0
        lin_eq = np.asarray(eq.r) + (eq.matrix(n) @ dx if eq.r else 0.0)
        lin_in = np.asarray(ineq.r) + (ineq.matrix(n) @ dx if ineq.r else 0.0)
        const = self._smooth_cost(X, q_nom) - (0.5 * x0 @ (P @ x0) + c @ x0)
        return float(0.5 * x @ (P @ x) + c @ x + const + mu * (np.sum(np.abs(lin_eq))
                                                                 + np.sum(np.clip(lin_in, 0,
                                                                                  None))))

    def _solve_qp(self, x0, n, P, c, eq: _Rows, ineq: _Rows, G_step, h_step, mu: float,
                  trust: float) -> np.ndarray | None:
        """min 0.5 x'Px + c'x + mu (sum s_eq + sum s_in) over dx and slacks, in a trust box."""
        m_eq, m_in = len(eq.r), len(ineq.r)
        ns = m_eq + m_in
        Px = sp.block_diag([P, sp.csc_matrix((ns, ns))], format="csc")
        # x = x0 + dx: the cost in dx
        cx = np.concatenate([P @ x0 + c, mu * np.ones(ns)])
        blocks_G, blocks_h = [], []
        if m_eq:
            Je, re = eq.matrix(n), np.asarray(eq.r)
            S = sp.eye(m_eq, format="csc")
            Z = sp.csc_matrix((m_eq, m_in))
            blocks_G += [sp.hstack([Je, -S, Z]), sp.hstack([-Je, -S, Z])]
            blocks_h += [-re, re]
        if m_in:
            Ji, ri = ineq.matrix(n), np.asarray(ineq.r)
            S = sp.eye(m_in, format="csc")
            Z = sp.csc_matrix((m_in, m_eq))
            blocks_G += [sp.hstack([Ji, Z, -S])]
            blocks_h += [-ri]
        blocks_G += [sp.hstack([G_step, sp.csc_matrix((G_step.shape[0], ns))])]
        blocks_h += [h_step - G_step @ x0]
        n_x = n + ns
        lo_q = np.tile(self.kin.lower, n // self.kin.dof) - x0
        hi_q = np.tile(self.kin.upper, n // self.kin.dof) - x0
        lb = np.concatenate([np.maximum(-trust, lo_q), np.zeros(ns)])
        ub = np.concatenate([np.minimum(trust, hi_q), np.full(ns, np.inf)])
        finite = np.isfinite(ub)
        # bounds as rows of the inequality block: -x <= -lb, x <= ub (finite ones)
        eye = sp.eye(n_x, format="csc")
        blocks_G += [-eye, eye[finite]]
        blocks_h += [-lb, ub[finite]]
        G = sp.vstack(blocks_G, format="csc")
        h = np.concatenate(blocks_h)
        solver = clarabel.DefaultSolver(sp.triu(Px, format="csc"), cx, G, h,
                                        [clarabel.NonnegativeConeT(G.shape[0])], _CLARABEL)
        sol = solver.solve()
        if str(sol.status) not in ("Solved", "AlmostSolved"):
            return None
        x = np.asarray(sol.x)
        if not np.all(np.isfinite(x)):
            return None
        return x[:n]


