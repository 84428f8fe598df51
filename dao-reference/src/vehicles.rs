//! Vehicle dynamics (linear, point mass, unicycle), running and terminal costs, one vehicle.

use nalgebra::{DMatrix, DVector};

use crate::error::*;
use crate::*;

/// Vehicle dynamics `q_{k+1} = f_k(q_k, u_k)` with Jacobians `F_k = df/dq`, `G_k = df/du`.
#[derive(Debug, Clone, PartialEq)]
pub enum Dynamics {
    /// `q_{k+1} = F q_k + G u_k`.
    Linear {
        /// State matrix (nq x nq).
        f: DMatrix<f64>,
        /// Control matrix (nq x nu).
        g: DMatrix<f64>,
    },
    /// The unicycle, state `(x, y, heading, speed)`, control `(acceleration, turn rate)`,
    /// explicit Euler over `dt`: `x+ = x + dt v cos th`, `y+ = y + dt v sin th`,
    /// `th+ = th + dt w`, `v+ = v + dt a`. Nonlinear: its Jacobians depend on the state.
    Unicycle {
        /// Time step.
        dt: f64,
    },
}

impl Dynamics {
    /// Validated linear dynamics.
    pub fn linear(f: DMatrix<f64>, g: DMatrix<f64>) -> Result<Self> {
        let d = Dynamics::Linear { f, g };
        d.validate()?;
        Ok(d)
    }

    /// The paper's point mass with linear drag, state `(x, xdot, y, ydot)`, control
    /// `(ux, uy)`, discretised by exact zero-order hold with step `dt` (docs/math.md section 9).
    pub fn point_mass_drag(dt: f64) -> Result<Self> {
        if !(dt.is_finite() && dt > 0.0) {
            return param_err("point mass needs dt > 0");
        }
        let e = (-dt).exp();
        let mut f = DMatrix::zeros(4, 4);
        let mut g = DMatrix::zeros(4, 2);
        for axis in 0..2 {
            let o = 2 * axis;
            f[(o, o)] = 1.0;
            f[(o, o + 1)] = 1.0 - e;
            f[(o + 1, o + 1)] = e;
            g[(o, axis)] = dt - (1.0 - e);
            g[(o + 1, axis)] = 1.0 - e;
        }
        Dynamics::linear(f, g)
    }

    /// The unicycle with time step `dt > 0` (position indices `[0, 1]`).
    pub fn unicycle(dt: f64) -> Result<Self> {
        let d = Dynamics::Unicycle { dt };
        d.validate()?;
        Ok(d)
    }

    /// State dimension nq.
    pub fn state_dim(&self) -> usize {
        match self {
            Dynamics::Linear { f, .. } => f.nrows(),
            Dynamics::Unicycle { .. } => 4,
        }
    }

    /// Control dimension nu.
    pub fn control_dim(&self) -> usize {
        match self {
            Dynamics::Linear { g, .. } => g.ncols(),
            Dynamics::Unicycle { .. } => 2,
        }
    }

    /// One step from `q_k` with `u_k`.
    pub fn step(&self, _k: usize, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        match self {
            Dynamics::Linear { f, g } => f * q + g * u,
            Dynamics::Unicycle { dt } => {
                let (th, v) = (q[2], q[3]);
                DVector::from_column_slice(&[
                    q[0] + dt * v * th.cos(),
                    q[1] + dt * v * th.sin(),
                    th + dt * u[1],
                    v + dt * u[0],
                ])
            }
        }
    }

    /// `(F_k, G_k)` at `(q_k, u_k)`.
    pub fn jacobians(&self, _k: usize, q: &DVector<f64>, _u: &DVector<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        match self {
            Dynamics::Linear { f, g } => (f.clone(), g.clone()),
            Dynamics::Unicycle { dt } => {
                let (th, v) = (q[2], q[3]);
                #[rustfmt::skip]
                let f = DMatrix::from_row_slice(4, 4, &[
                    1.0, 0.0, -dt * v * th.sin(), dt * th.cos(),
                    0.0, 1.0,  dt * v * th.cos(), dt * th.sin(),
                    0.0, 0.0,  1.0,               0.0,
                    0.0, 0.0,  0.0,               1.0,
                ]);
                #[rustfmt::skip]
                let g = DMatrix::from_row_slice(4, 2, &[
                    0.0, 0.0,
                    0.0, 0.0,
                    0.0, *dt,
                    *dt, 0.0,
                ]);
                (f, g)
            }
        }
    }

    pub(crate) fn validate(&self) -> Result<()> {
        match self {
            Dynamics::Linear { f, g } => {
                let nq = f.nrows();
                if nq == 0 {
                    return size_err("vehicle state dimension is zero");
                }
                check_shape("vehicle F", f, nq, nq)?;
                check_shape("vehicle G", g, nq, g.ncols())
            }
            Dynamics::Unicycle { dt } => {
                if dt.is_finite() && *dt > 0.0 {
                    Ok(())
                } else {
                    param_err("unicycle needs dt > 0")
                }
            }
        }
    }
}

/// `weight/2 * (distance of x outside [lo, hi])^2` and its derivative in `x`.
fn outside_penalty(x: f64, lo: f64, hi: f64, weight: f64) -> (f64, f64) {
    let below = (lo - x).max(0.0);
    let above = (x - hi).max(0.0);
    (0.5 * weight * (below * below + above * above), weight * (above - below))
}

/// One running cost `g(q_k, u_k)`, charged at every step k = 0..K-1 (at k = 0 it depends on the
/// fixed `q_0` only through its state part, a constant). A vehicle's running cost is the sum of
/// its list of them.
#[derive(Debug, Clone, PartialEq)]
pub enum RunningCost {
    /// `1/2 u^T Qu u` (symmetric part of `Qu` used).
    Effort {
        /// The control weight (nu x nu).
        qu: DMatrix<f64>,
    },
    /// `1/2 (q - target)^T weight (q - target)` (symmetric part of `weight` used); a diagonal
    /// `weight` on the velocity components with a zero target is a speed penalty.
    StateQuadratic {
        /// Weight (nq x nq).
        weight: DMatrix<f64>,
        /// Reference state (nq).
        target: DVector<f64>,
    },
    /// Soft keep-in rectangle on the position: `weight/2 * e^2` per axis, `e` the distance of the
    /// coordinate outside `[min, max]` (zero inside).
    KeepIn {
        /// Lower-left corner.
        min: Point,
        /// Upper-right corner.
        max: Point,
        /// Weight `>= 0`.
        weight: f64,
    },
}

impl RunningCost {
    /// Value at `(q, u)`; `position_index` gives the position components of `q`.
    pub fn value(&self, position_index: [usize; 2], q: &DVector<f64>, u: &DVector<f64>) -> f64 {
        match self {
            RunningCost::Effort { qu } => 0.5 * u.dot(&(qu * u)),
            RunningCost::StateQuadratic { weight, target } => {
                let e = q - target;
                0.5 * e.dot(&(weight * &e))
            }
            RunningCost::KeepIn { min, max, weight } => {
                (0..2).map(|axis| outside_penalty(q[position_index[axis]], min[axis], max[axis], *weight).0).sum()
            }
        }
    }

    /// `dg/dq`.
    pub fn grad_q(&self, position_index: [usize; 2], q: &DVector<f64>, _u: &DVector<f64>) -> DVector<f64> {
        match self {
            RunningCost::Effort { .. } => DVector::zeros(q.len()),
            RunningCost::StateQuadratic { weight, target } => sym(weight) * (q - target),
            RunningCost::KeepIn { min, max, weight } => {
                let mut g = DVector::zeros(q.len());
                for axis in 0..2 {
                    let c = position_index[axis];
                    g[c] += outside_penalty(q[c], min[axis], max[axis], *weight).1;
                }
                g
            }
        }
    }

    /// `dg/du`.
    pub fn grad_u(&self, _q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        match self {
            RunningCost::Effort { qu } => sym(qu) * u,
            RunningCost::StateQuadratic { .. } | RunningCost::KeepIn { .. } => DVector::zeros(u.len()),
        }
    }

    pub(crate) fn validate(&self, nq: usize, nu: usize) -> Result<()> {
        match self {
            RunningCost::Effort { qu } => check_shape("Qu", qu, nu, nu),
            RunningCost::StateQuadratic { weight, target } => {
                check_shape("state penalty weight", weight, nq, nq)?;
                check_vector("state penalty target", target, nq)
            }
            RunningCost::KeepIn { min, max, weight } => {
                if !(min.iter().chain(max).all(|x| x.is_finite()) && weight.is_finite()) {
                    return Err(RefError::NonFinite("keep-in rectangle".into()));
                }
                if *weight < 0.0 || min[0] > max[0] || min[1] > max[1] {
                    return param_err("keep-in needs weight >= 0 and min <= max");
                }
                Ok(())
            }
        }
    }
}

fn check_vector(name: &str, v: &DVector<f64>, len: usize) -> Result<()> {
    if v.len() != len {
        return size_err(format!("{name} has {} entries, expected {len}", v.len()));
    }
    if !v.iter().all(|x| x.is_finite()) {
        return Err(RefError::NonFinite(name.into()));
    }
    Ok(())
}

/// One terminal cost `h(q_K)`; a vehicle's terminal cost is the sum of its list of them.
#[derive(Debug, Clone, PartialEq)]
pub enum TerminalCost {
    /// `h = 1/2 (q - target)^T weight (q - target)` (symmetric part of `weight` used).
    Quadratic {
        /// Weight (nq x nq).
        weight: DMatrix<f64>,
        /// Target state (nq).
        target: DVector<f64>,
    },
    /// `h = weight/2 |pos(q) - point|^2`: return to a point.
    ReturnTo {
        /// Where to end.
        point: Point,
        /// Weight `>= 0`.
        weight: f64,
    },
}

impl TerminalCost {
    /// Value at `q_K`; `position_index` gives the position components of `q`.
    pub fn value(&self, position_index: [usize; 2], q: &DVector<f64>) -> f64 {
        match self {
            TerminalCost::Quadratic { weight, target } => {
                let e = q - target;
                0.5 * e.dot(&(weight * &e))
            }
            TerminalCost::ReturnTo { point, weight } => {
                let dx = q[position_index[0]] - point[0];
                let dy = q[position_index[1]] - point[1];
                0.5 * weight * (dx * dx + dy * dy)
            }
        }
    }

    /// `dh/dq` at `q_K`.
    pub fn grad(&self, position_index: [usize; 2], q: &DVector<f64>) -> DVector<f64> {
        match self {
            TerminalCost::Quadratic { weight, target } => sym(weight) * (q - target),
            TerminalCost::ReturnTo { point, weight } => {
                let mut g = DVector::zeros(q.len());
                for axis in 0..2 {
                    g[position_index[axis]] += weight * (q[position_index[axis]] - point[axis]);
                }
                g
            }
        }
    }

    pub(crate) fn validate(&self, nq: usize) -> Result<()> {
        match self {
            TerminalCost::Quadratic { weight, target } => {
                check_shape("terminal weight", weight, nq, nq)?;
                check_vector("terminal target", target, nq)
            }
            TerminalCost::ReturnTo { point, weight } => {
                if !(point.iter().all(|x| x.is_finite()) && weight.is_finite()) {
                    return Err(RefError::NonFinite("return-to point".into()));
                }
                if *weight < 0.0 {
                    return param_err("return-to needs weight >= 0");
                }
                Ok(())
            }
        }
    }
}

/// A sensor vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Its dynamics.
    pub dynamics: Dynamics,
    /// Initial state `q_0`.
    pub q0: DVector<f64>,
    /// Indices of x and y in the state.
    pub position_index: [usize; 2],
    /// Its sensor.
    pub sensor: SensorModel,
    /// When its sensor measures.
    pub schedule: Schedule,
    /// Running costs, summed.
    pub running: Vec<RunningCost>,
    /// Terminal costs, summed (none: `h = 0`).
    pub terminal: Vec<TerminalCost>,
}

impl Vehicle {
    /// A vehicle with running cost `1/2 u^T u` (`Qu = I`), schedule [`Schedule::Always`] and no
    /// terminal cost.
    pub fn new(dynamics: Dynamics, q0: DVector<f64>, position_index: [usize; 2], sensor: SensorModel) -> Result<Self> {
        let nu = dynamics.control_dim();
        let v = Vehicle {
            dynamics,
            q0,
            position_index,
            sensor,
            schedule: Schedule::Always,
            running: vec![RunningCost::Effort { qu: DMatrix::identity(nu, nu) }],
            terminal: Vec::new(),
        };
        v.validate(0)?;
        Ok(v)
    }

    /// The paper's point mass with drag ([`Dynamics::point_mass_drag`]) at rest at `start`.
    pub fn point_mass(start: Point, dt: f64, sensor: SensorModel) -> Result<Self> {
        let q0 = DVector::from_column_slice(&[start[0], 0.0, start[1], 0.0]);
        Vehicle::new(Dynamics::point_mass_drag(dt)?, q0, [0, 2], sensor)
    }

    /// A unicycle ([`Dynamics::unicycle`]) starting at `start` with `heading` and `speed`.
    pub fn unicycle(start: Point, heading: f64, speed: f64, dt: f64, sensor: SensorModel) -> Result<Self> {
        let q0 = DVector::from_column_slice(&[start[0], start[1], heading, speed]);
        Vehicle::new(Dynamics::unicycle(dt)?, q0, [0, 1], sensor)
    }

    /// With another schedule.
    pub fn with_schedule(mut self, schedule: Schedule) -> Self {
        self.schedule = schedule;
        self
    }

    /// With another control weight `Qu` (replacing the effort term).
    pub fn with_control_weight(mut self, qu: DMatrix<f64>) -> Self {
        self.running.retain(|r| !matches!(r, RunningCost::Effort { .. }));
        self.running.insert(0, RunningCost::Effort { qu });
        self
    }

    /// With one more running cost.
    pub fn with_running(mut self, running: RunningCost) -> Self {
        self.running.push(running);
        self
    }

    /// With one more terminal cost.
    pub fn with_terminal(mut self, terminal: TerminalCost) -> Self {
        self.terminal.push(terminal);
        self
    }

    /// Position `(q[ix], q[iy])` of state `q` (indices must be valid).
    pub fn position(&self, q: &DVector<f64>) -> Point {
        [q[self.position_index[0]], q[self.position_index[1]]]
    }

    /// Sum of the running costs at `(q, u)`.
    pub fn running_value(&self, q: &DVector<f64>, u: &DVector<f64>) -> f64 {
        self.running.iter().map(|r| r.value(self.position_index, q, u)).sum()
    }

    /// Sum of the terminal costs at `q`.
    pub fn terminal_value(&self, q: &DVector<f64>) -> f64 {
        self.terminal.iter().map(|h| h.value(self.position_index, q)).sum()
    }

    pub(crate) fn running_grad_q(&self, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        self.running.iter().fold(DVector::zeros(q.len()), |acc, r| acc + r.grad_q(self.position_index, q, u))
    }

    pub(crate) fn running_grad_u(&self, q: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        self.running.iter().fold(DVector::zeros(u.len()), |acc, r| acc + r.grad_u(q, u))
    }

    pub(crate) fn terminal_grad(&self, q: &DVector<f64>) -> DVector<f64> {
        self.terminal.iter().fold(DVector::zeros(q.len()), |acc, h| acc + h.grad(self.position_index, q))
    }

    pub(crate) fn validate(&self, i: usize) -> Result<()> {
        self.dynamics.validate()?;
        let nq = self.dynamics.state_dim();
        let nu = self.dynamics.control_dim();
        if self.q0.len() != nq {
            return size_err(format!("vehicle {i}: q0 has {} entries, expected {nq}", self.q0.len()));
        }
        if !self.q0.iter().all(|x| x.is_finite()) {
            return Err(RefError::NonFinite(format!("vehicle {i}: q0")));
        }
        if self.position_index.iter().any(|&p| p >= nq) {
            return size_err(format!("vehicle {i}: position index outside the state"));
        }
        self.sensor.validate()?;
        self.schedule.validate()?;
        for r in &self.running {
            r.validate(nq, nu)?;
        }
        for h in &self.terminal {
            h.validate(nq)?;
        }
        Ok(())
    }
}
