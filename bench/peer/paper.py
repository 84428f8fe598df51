"""The paper example of docs/math.md (sections 1, 2, 9 and 13) in numpy: J and its adjoint gradient.

Written independently of dao from the project's mathematics document. Everything is float64.

Shapes: `n = G * G` cells numbered `j = iy * G + ix` (x fastest), `K` steps, `N = 2` vehicles.
Controls are an array `u` of shape `(N, K, 2)` (vehicle, step, (ux, uy)); the gradient has the
same shape. Positions are in the grid's length units, variances in field units squared.

Two evaluators give the same numbers:

- `Paper.evaluate_step_major`: the textbook recursions of sections 3 and 4, step-major over k
  with arrays of n cells, storing the K x n history of p+ for the adjoint pass, and the vehicle
  adjoint as the backward recursion of section 4.
- `Paper.evaluate`: the same J and gradient in information form, which is exact when the field
  has no process noise (w = 0, as in the paper preset). Then `1/p+_K = 1/(a^(2K) p0) +
  sum_k a^(-2(K-k)) rho_k` is a weighted sum over the steps, and the field adjoint collapses to
  `dJ/drho_{k,j} = -t_j a_j^(2(F-K)) p+_{K,j}^2 a_j^(-2(K-k))`: no history and no step loop, only
  whole-array operations and matrix products over blocks of steps (a is uniform in the preset,
  so the step weights are one vector). The vehicles' linear
  dynamics become one K x K matrix per axis (positions = M u), and their adjoint is its
  transpose.
"""

import math

import numpy as np

#: The cameras' eps, in length units squared.
EPS = 1e-3
#: The arc's push (control magnitude) of the initial controls.
ARC_PUSH = 0.35
#: The bumps of the `bumps` and `sum` priors: amplitude, centre (x, y), width.
BUMPS = ((3.0, (30.0, 60.0), 10.0), (2.0, (65.0, 35.0), 8.0), (1.0, (80.0, 80.0), 5.0))
#: The priors of the paper preset.
PRIORS = ("uniform", "bumps", "sum")
#: The cameras' beta of the paper's two views.
BETAS = (0.1, 1.0)


def prior_variance(prior, xs, ys):
    """The prior variance p0 per cell (shape (n,)) for grid coordinates `xs`, `ys` (shape (G,))."""
    if prior not in PRIORS:
        raise ValueError(f"prior: expected one of {PRIORS}, got {prior!r}")
    x = np.tile(xs, len(ys))
    y = np.repeat(ys, len(xs))
    bumps = np.zeros_like(x)
    for amplitude, (cx, cy), width in BUMPS:
        bumps += amplitude * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2.0 * width * width))
    if prior == "uniform":
        return np.ones_like(x)
    if prior == "bumps":
        return bumps
    return 1.0 + bumps


def arc_controls(steps):
    """The arc initial controls of section 8, shape (2, steps, 2)."""
    th = (math.pi / 2.0) * np.arange(steps) / max(steps - 1, 1)
    u = np.empty((2, steps, 2))
    u[0, :, 0] = ARC_PUSH * np.cos(th)
    u[0, :, 1] = ARC_PUSH * np.sin(th)
    u[1, :, 0] = ARC_PUSH * np.sin(th)
    u[1, :, 1] = ARC_PUSH * np.cos(th)
    return u


class Paper:
    """The paper preset: G x G cells over [0,100]^2, K = F = steps, two point-mass vehicles
    at rest at (0, 0), cameras of the same `beta`, Qu = I, a = sqrt(1.01), w = 0, t = 1."""

    def __init__(self, prior="bumps", beta=0.1, grid=101, steps=300, block=20):
        if grid < 2 or steps < 1 or not beta > 0 or block < 1:
            raise ValueError("need grid >= 2, steps >= 1, beta > 0, block >= 1")
        self.prior, self.beta, self.grid, self.steps = prior, float(beta), grid, steps
        #: Steps per block of the information-form evaluator (its temporaries are block x n).
        self.block = block
        spacing = 100.0 / (grid - 1)
        #: Grid coordinates along one axis, shape (G,).
        self.axis = spacing * np.arange(grid)
        n = grid * grid
        #: Cell positions, shape (n,) each.
        self.x = np.tile(self.axis, grid)
        self.y = np.repeat(self.axis, grid)
        a = math.sqrt(1.01)
        #: a^2 and w, uniform over the cells (scalars); p0 and t per cell, shape (n,) each.
        self.a2 = a * a
        self.w = 0.0
        self.p0 = prior_variance(prior, self.axis, self.axis)
        self.t = np.ones(n)
        #: Forecast horizon F (= K in the preset).
        self.forecast = steps
        #: Each vehicle's camera information numerator: 1/r = c / (d^2 + eps), c = 2 / beta.
        self.c = np.full(2, 2.0 / self.beta)
        #: Control weight Qu (2 x 2) and the initial states (x, xdot, y, ydot) of both vehicles.
        self.qu = np.eye(2)
        self.q0 = np.zeros((2, 4))
        dt = 1.0
        e = math.exp(-dt)
        #: One axis of the zero-order-hold dynamics (section 6): state (position, velocity).
        self.f_axis = np.array([[1.0, 1.0 - e], [0.0, e]])
        self.g_axis = np.array([dt - (1.0 - e), 1.0 - e])
        self._positions_matrix()

    def _positions_matrix(self):
        """M (K x K, lower triangular) with positions q_{1..K} = free + M u_{0..K-1} per axis."""
        k = self.steps
        h = np.empty(k)
        v = self.g_axis.copy()
        for m in range(k):
            h[m] = v[0]
            v = self.f_axis @ v
        rows = np.arange(k)[:, None]
        cols = np.arange(k)[None, :]
        lag = rows - cols
        self.m = np.where(lag >= 0, h[np.clip(lag, 0, k - 1)], 0.0)
        # The free response of each vehicle's initial state: (2 vehicles, K, 2 axes).
        free = np.empty((2, k, 2))
        for i in range(2):
            for axis in range(2):
                s = self.q0[i, 2 * axis : 2 * axis + 2].copy()
                for step in range(k):
                    s = self.f_axis @ s
                    free[i, step, axis] = s[0]
        self.free = free

    def positions(self, u):
        """Positions at steps 1..K, shape (2, K, 2), from controls `u` of shape (2, K, 2)."""
        return self.free + np.einsum("kl,ila->ika", self.m, u)

    def effort(self, u):
        """sum_i sum_k 1/2 u^T Qu u, and its gradient Qu u (shape of `u`)."""
        qu_u = u @ self.qu.T
        return 0.5 * float(np.sum(u * qu_u)), qu_u

    def _check(self, u):
        u = np.asarray(u, dtype=np.float64)
        if u.shape != (2, self.steps, 2):
            raise ValueError(f"controls: expected shape {(2, self.steps, 2)}, got {u.shape}")
        return u

    def evaluate(self, u, gradient=True):
        """J (float) and, if `gradient`, dJ/du (shape (2, K, 2)), in information form (w = 0).

        Returns `(J, grad)` with `grad = None` when not asked for. Works on blocks of
        `self.block` steps; the squared distances of a block are the separable sum of a y part
        and an x part, and `1/(d^2 + eps)` of each block is computed twice (once for J, once for
        the gradient) rather than stored: storing all of it (2 x K x n floats) measured no
        faster here, and this keeps the temporaries small.
        """
        u = self._check(u)
        if self.w != 0:
            raise ValueError("the information-form evaluator needs w = 0")
        K, G, n = self.steps, self.grid, self.grid * self.grid
        pos = self.positions(u)
        # Weight of step k (1..K) in 1/p+_K: a^(-2(K-k)).
        decay = self.a2 ** -(K - np.arange(1.0, K + 1.0))
        buf = np.empty((self.block, G, G))

        def inverse_distances(i, b0, b1):
            """1/(d^2 + eps) of vehicle i at steps b0+1..b1, shape (b1-b0, n), in `buf`."""
            dx2 = (pos[i, b0:b1, 0:1] - self.axis[None, :]) ** 2 + EPS
            dy2 = (pos[i, b0:b1, 1:2] - self.axis[None, :]) ** 2
            out = buf[: b1 - b0]
            np.add(dy2[:, :, None], dx2[:, None, :], out=out)
            np.reciprocal(out, out=out)
            return out.reshape(b1 - b0, n)

        blocks = [(b0, min(b0 + self.block, K)) for b0 in range(0, K, self.block)]
        info = 1.0 / (self.a2**K * self.p0)  # 1/p+_K before any measurement
        for i in range(2):
            for b0, b1 in blocks:
                info += self.c[i] * (decay[b0:b1] @ inverse_distances(i, b0, b1))
        pk = 1.0 / info  # p+_K
        fk = self.a2 ** (self.forecast - K)  # pF = a^(2(F-K)) p+_K when w = 0
        effort, g_effort = self.effort(u)
        cost = float(fk * np.dot(self.t, pk)) + effort
        if not gradient:
            return cost, None
        sigma = self.t * fk * pk * pk  # s_K p+_K^2; dJ/drho_k = -sigma a^(-2(K-k))
        moments = np.stack((sigma, sigma * self.x, sigma * self.y), axis=1)  # (n, 3)
        dpos = np.empty((2, K, 2))
        for i in range(2):
            for b0, b1 in blocks:
                e = inverse_distances(i, b0, b1)
                np.square(e, out=e)
                sums = (e @ moments) * (2.0 * self.c[i] * decay[b0:b1, None])
                # dJ/dx = sum_j 2 c sigma_j a^(-2(K-k)) (x - x_j) / (d^2 + eps)^2, likewise y.
                dpos[i, b0:b1, 0] = pos[i, b0:b1, 0] * sums[:, 0] - sums[:, 1]
                dpos[i, b0:b1, 1] = pos[i, b0:b1, 1] * sums[:, 0] - sums[:, 2]
        grad = np.einsum("kl,ika->ila", self.m, dpos) + g_effort
        return cost, grad

    def evaluate_step_major(self, u, gradient=True):
        """J and, if `gradient`, dJ/du by the recursions of sections 3 and 4 as written.

        Forward over k = 1..K with arrays of n cells, storing p+ (K x n); backward over
        k = K..1 with the field adjoint s; then the vehicle adjoint recursion.
        """
        u = self._check(u)
        K, n = self.steps, self.x.size
        pos = self.positions(u)
        a2, w = self.a2, self.w
        hist = np.empty((K + 1, n))
        hist[0] = self.p0
        p = self.p0
        for k in range(1, K + 1):
            prior = a2 * p + w
            rho = np.zeros(n)
            for i in range(2):
                rho += self.c[i] / ((pos[i, k - 1, 0] - self.x) ** 2 + (pos[i, k - 1, 1] - self.y) ** 2 + EPS)
            p = prior / (1.0 + prior * rho)
            hist[k] = p
        pf = p.copy()
        for _ in range(self.forecast - K):
            pf = a2 * pf + w
        effort, g_effort = self.effort(u)
        cost = float(np.dot(self.t, pf)) + effort
        if not gradient:
            return cost, None
        s = self.t * a2 ** (self.forecast - K)
        d = np.empty((2, K, 2))
        for k in range(K, 0, -1):
            g = s * hist[k] ** 2  # -dJ/drho_k
            prior = a2 * hist[k - 1] + w
            rho = np.zeros(n)
            for i in range(2):
                dx = pos[i, k - 1, 0] - self.x
                dy = pos[i, k - 1, 1] - self.y
                r = 1.0 / (dx * dx + dy * dy + EPS)
                rho += self.c[i] * r
                # d(1/r_i)/dq = -2 c (q - z) / (d^2 + eps)^2, times dJ/drho = -g.
                wgt = 2.0 * self.c[i] * g * r * r
                d[i, k - 1, 0] = np.dot(wgt, dx)
                d[i, k - 1, 1] = np.dot(wgt, dy)
            s = s * a2 / (1.0 + prior * rho) ** 2
        grad = np.empty((2, K, 2))
        ft, g_axis = self.f_axis.T, self.g_axis
        for i in range(2):
            for axis in range(2):
                lam = np.array([d[i, K - 1, axis], 0.0])  # lambda_K (h = 0)
                for k in range(K - 1, -1, -1):
                    # dJ/du_k = G^T lambda_{k+1}; then lambda_k = d_k + F^T lambda_{k+1}
                    # (g has no q dependence).
                    grad[i, k, axis] = g_axis @ lam
                    if k > 0:
                        lam = ft @ lam
                        lam[0] += d[i, k - 1, axis]
        return cost, grad + g_effort
