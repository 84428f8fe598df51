//! A complete problem, its forward covariance pass, the matrix adjoint and the control gradient.

use nalgebra::{DMatrix, DVector};

use crate::error::*;
use crate::*;

/// The field transitions `A_k` (into step k, k = 1..F) of a problem.
pub(crate) struct Transitions<'a> {
    a: &'a DMatrix<f64>,
    /// The growth model and its open-loop forecast `fhat_0..fhat_{F-1}`.
    growth: Option<(&'a Growth, Vec<DVector<f64>>)>,
}

impl Transitions<'_> {
    /// `A_k`, the transition from step k - 1 to step k (k >= 1).
    pub(crate) fn get(&self, k: usize) -> std::borrow::Cow<'_, DMatrix<f64>> {
        match &self.growth {
            None => std::borrow::Cow::Borrowed(self.a),
            Some((g, fhat)) => std::borrow::Cow::Owned(g.jacobian(self.a, &fhat[k - 1])),
        }
    }
}

/// A complete DAO problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The field.
    pub field: Field,
    /// Horizon K (controls k = 0..K-1, measurements k = 1..K).
    pub horizon: usize,
    /// Forecast time F >= K.
    pub forecast: usize,
    /// The vehicles.
    pub vehicles: Vec<Vehicle>,
    /// Routine sensors.
    pub fixed: Vec<FixedSensor>,
    /// Logistic growth of the field (`None`: the linear field `f+ = A f`).
    pub growth: Option<Growth>,
}

/// Everything one evaluation produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// `J = trace_term + effort`.
    pub cost: f64,
    /// `trace(T P_F)`.
    pub trace_term: f64,
    /// Sum over vehicles of their running costs (control effort and state penalties) and
    /// terminal costs.
    pub effort: f64,
    /// `dJ/du`, `[vehicle][k = 0..K-1][component]`.
    pub gradient: Controls,
    /// Diagonal of `P_F` (forecast variance map).
    pub forecast_variance: Vec<f64>,
    /// Diagonal of `S_0 = dJ/dP0` (sensitivity map).
    pub sensitivity: Vec<f64>,
    /// Vehicle positions `[vehicle][k = 0..=K]`.
    pub positions: Vec<Vec<Point>>,
    /// Vehicle states `[vehicle][k = 0..=K][component]`.
    pub states: Vec<Vec<Vec<f64>>>,
    /// Diagonal of `P+_k`, `[k = 0..=K][cell]` (k = 0 is `P0`).
    pub posterior_variance: Vec<Vec<f64>>,
    /// Diagonal of `S_k = dJ/dP+_k`, `[k = 0..=K][cell]`.
    pub adjoint_diagonal: Vec<Vec<f64>>,
    /// `dJ/dr` per sensor, step and cell, `[sensor][k = 0..=K][cell]`; sensors are the
    /// vehicles in order followed by the fixed sensors; zero where the sensor is inactive (and
    /// at k = 0).
    pub noise_sensitivity: Vec<Vec<Vec<f64>>>,
    /// Position sensitivity `d_k = dJ/dpos` of each vehicle's measurement,
    /// `[vehicle][k = 0..=K]` (zero where inactive and at k = 0).
    pub position_gradient: Vec<Vec<Point>>,
}

/// A sensor active at one step.
struct ActiveSensor<'a> {
    /// Global sensor number (vehicles first, then fixed).
    sensor: usize,
    position: Point,
    model: &'a SensorModel,
}

/// The stacked observation of the sensors active at one step.
struct Stack {
    /// Stacked observation matrix (m x n).
    h: DMatrix<f64>,
    /// Diagonal of the block-diagonal noise covariance (m).
    r: DVector<f64>,
    /// Row offset of each active sensor in the stack.
    offsets: Vec<usize>,
}

/// What the adjoint pass needs of one measurement update.
struct StepTape {
    /// Kalman gain `L_k` (n x m).
    gain: DMatrix<f64>,
    /// Row offset of each active sensor in the stack.
    offsets: Vec<usize>,
}

struct Forward {
    states: Vec<Vec<DVector<f64>>>,
    controls: Vec<Vec<DVector<f64>>>,
    /// The update of step k = 1..=K at index k - 1, `None` without measurements (only when a
    /// tape was requested).
    tape: Vec<Option<StepTape>>,
    posterior_variance: Vec<Vec<f64>>,
    /// `P+_k` whole, `k = 0..=K` (only when asked for: `n^2 (K + 1)` numbers).
    posterior: Vec<DMatrix<f64>>,
    p_forecast: DMatrix<f64>,
    trace_term: f64,
    effort: f64,
}

impl Problem {
    /// A validated problem.
    pub fn new(
        field: Field,
        horizon: usize,
        forecast: usize,
        vehicles: Vec<Vehicle>,
        fixed: Vec<FixedSensor>,
    ) -> Result<Self> {
        let p = Problem { field, horizon, forecast, vehicles, fixed, growth: None };
        p.validate()?;
        Ok(p)
    }

    /// The same problem with a logistically growing field.
    pub fn with_growth(mut self, growth: Growth) -> Result<Self> {
        self.growth = Some(growth);
        self.validate()?;
        Ok(self)
    }

    /// Checks every size and parameter.
    pub fn validate(&self) -> Result<()> {
        self.field.validate()?;
        if self.forecast < self.horizon {
            return param_err(format!("forecast time {} is before the horizon {}", self.forecast, self.horizon));
        }
        for (i, v) in self.vehicles.iter().enumerate() {
            v.validate(i)?;
        }
        for (i, s) in self.fixed.iter().enumerate() {
            if !s.position.iter().all(|x| x.is_finite()) {
                return Err(RefError::NonFinite(format!("fixed sensor {i}: position")));
            }
            s.model.validate()?;
            s.schedule.validate()?;
        }
        if let Some(g) = &self.growth {
            g.validate(self.field.len())?;
        }
        Ok(())
    }

    /// The open-loop forecast `fhat_0..=fhat_F` of the growth model's estimate (`None` without
    /// growth).
    pub fn estimate_forecast(&self) -> Result<Option<Vec<DVector<f64>>>> {
        let Some(g) = &self.growth else { return Ok(None) };
        let mut out = Vec::with_capacity(self.forecast + 1);
        out.push(DVector::from_column_slice(&g.estimate));
        for k in 1..=self.forecast {
            let next = g.step(&self.field.a, &out[k - 1]);
            if !next.iter().all(|x| x.is_finite()) {
                return Err(RefError::NonFinite(format!("growth forecast at step {k}")));
            }
            out.push(next);
        }
        Ok(Some(out))
    }

    pub(crate) fn transitions(&self) -> Result<Transitions<'_>> {
        let growth = match (&self.growth, self.estimate_forecast()?) {
            (Some(g), Some(fhat)) => Some((g, fhat)),
            _ => None,
        };
        Ok(Transitions { a: &self.field.a, growth })
    }

    /// `J` only (forward pass, no tape).
    pub fn cost(&self, controls: &[Vec<Vec<f64>>]) -> Result<f64> {
        self.validate()?;
        let fw = self.forward(controls, false, false)?;
        Ok(fw.trace_term + fw.effort)
    }

    /// `J`, its gradient and the diagnostic maps (forward and adjoint pass).
    pub fn evaluate(&self, controls: &[Vec<Vec<f64>>]) -> Result<Evaluation> {
        self.validate()?;
        let fw = self.forward(controls, true, false)?;
        self.backward(fw)
    }

    /// The analysis covariances `P+_k` whole, `k = 0..=K` (`P+_0 = P0`), of the filter the
    /// evaluation runs at `controls` (Joseph form): `n x n` each, so `n^2 (K + 1)` numbers; for
    /// checking other filters on small problems.
    ///
    /// # Errors
    ///
    /// As [`Self::evaluate`].
    pub fn covariances(&self, controls: &[Vec<Vec<f64>>]) -> Result<Vec<DMatrix<f64>>> {
        self.validate()?;
        Ok(self.forward(controls, false, true)?.posterior)
    }

    fn check_controls(&self, controls: &[Vec<Vec<f64>>]) -> Result<Vec<Vec<DVector<f64>>>> {
        if controls.len() != self.vehicles.len() {
            return size_err(format!("controls for {} vehicles, expected {}", controls.len(), self.vehicles.len()));
        }
        let mut out = Vec::with_capacity(controls.len());
        for (i, (v, c)) in self.vehicles.iter().zip(controls).enumerate() {
            if c.len() != self.horizon {
                return size_err(format!("vehicle {i}: {} control steps, expected {}", c.len(), self.horizon));
            }
            let nu = v.dynamics.control_dim();
            let mut row = Vec::with_capacity(c.len());
            for (k, u) in c.iter().enumerate() {
                if u.len() != nu {
                    return size_err(format!(
                        "vehicle {i} step {k}: control has {} components, expected {nu}",
                        u.len()
                    ));
                }
                if !u.iter().all(|x| x.is_finite()) {
                    return Err(RefError::NonFinite(format!("vehicle {i} step {k}: control")));
                }
                row.push(DVector::from_column_slice(u));
            }
            out.push(row);
        }
        Ok(out)
    }

    fn active_sensors<'a>(&'a self, k: usize, states: &[Vec<DVector<f64>>]) -> Vec<ActiveSensor<'a>> {
        let mut act = Vec::new();
        for (i, v) in self.vehicles.iter().enumerate() {
            if v.schedule.is_active(k) {
                act.push(ActiveSensor { sensor: i, position: v.position(&states[i][k]), model: &v.sensor });
            }
        }
        let nv = self.vehicles.len();
        for (i, s) in self.fixed.iter().enumerate() {
            if s.schedule.is_active(k) {
                act.push(ActiveSensor { sensor: nv + i, position: s.position, model: &s.model });
            }
        }
        act
    }

    /// The stacked `H_k` and `R_k` of the active sensors at step `k`, `None` if none is active.
    /// Every current sensor kind has one measurement row per cell, in cell order.
    fn stack(&self, k: usize, active: &[ActiveSensor<'_>]) -> Result<Option<Stack>> {
        if active.is_empty() {
            return Ok(None);
        }
        let n = self.field.len();
        let blocks: Vec<DMatrix<f64>> = active.iter().map(|s| s.model.observation_matrix(n)).collect();
        let m: usize = blocks.iter().map(|b| b.nrows()).sum();
        let mut h = DMatrix::zeros(m, n);
        let mut r = DVector::zeros(m);
        let mut offsets = Vec::with_capacity(active.len());
        let mut o = 0;
        for (s, b) in active.iter().zip(&blocks) {
            offsets.push(o);
            h.view_mut((o, 0), (b.nrows(), n)).copy_from(b);
            for row in 0..b.nrows() {
                let rv = s.model.noise(s.position, self.field.positions[row]);
                if !(rv.is_finite() && rv > 0.0) {
                    return Err(RefError::NonFinite(format!(
                        "sensor {} noise at step {k} cell {row} is {rv}",
                        s.sensor
                    )));
                }
                r[o + row] = rv;
            }
            o += b.nrows();
        }
        Ok(Some(Stack { h, r, offsets }))
    }

    /// The Kalman update of `p_minus` at step `k`: `(L_k, P+_k)`.
    fn update(&self, k: usize, p_minus: &DMatrix<f64>, st: &Stack) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        let n = self.field.len();
        let (h, r) = (&st.h, &st.r);
        let hp = h * p_minus; // m x n
        let mut innov = sym(&(&hp * h.transpose()));
        for (i, ri) in r.iter().enumerate() {
            innov[(i, i)] += ri;
        }
        let chol = innov.cholesky().ok_or(RefError::NotPositiveDefinite { step: k })?;
        let gain = chol.solve(&hp).transpose(); // (M^{-1} H P-)^T = P- H^T M^{-1}
        let c = DMatrix::identity(n, n) - &gain * h;
        let mut lr = gain.clone();
        for (col, mut v) in lr.column_iter_mut().enumerate() {
            v *= r[col];
        }
        let p_plus = sym(&(&c * p_minus * c.transpose() + &lr * gain.transpose()));
        Ok((gain, p_plus))
    }

    fn forward(&self, controls: &[Vec<Vec<f64>>], tape: bool, whole: bool) -> Result<Forward> {
        let controls = self.check_controls(controls)?;
        let kk = self.horizon;
        // Vehicle rollout.
        let mut states = Vec::with_capacity(self.vehicles.len());
        let mut effort = 0.0;
        for (v, us) in self.vehicles.iter().zip(&controls) {
            let mut qs = Vec::with_capacity(kk + 1);
            qs.push(v.q0.clone());
            for (k, u) in us.iter().enumerate() {
                effort += v.running_value(&qs[k], u);
                let next = v.dynamics.step(k, &qs[k], u);
                if !next.iter().all(|x| x.is_finite()) {
                    return Err(RefError::NonFinite(format!("vehicle state at step {}", k + 1)));
                }
                qs.push(next);
            }
            effort += v.terminal_value(&qs[kk]);
            states.push(qs);
        }
        // Covariance.
        let f = &self.field;
        let transitions = self.transitions()?;
        let w = sym(&f.w);
        let mut p = sym(&f.p0);
        let mut steps = Vec::new();
        let mut posterior_variance = Vec::with_capacity(kk + 1);
        posterior_variance.push(diag_vec(&p));
        let mut posterior = Vec::new();
        if whole {
            posterior.push(p.clone());
        }
        for k in 1..=kk {
            let a = transitions.get(k);
            let pm = sym(&(&*a * &p * a.transpose() + &w));
            check_finite_matrix(&format!("P- at step {k}"), &pm)?;
            let active = self.active_sensors(k, &states);
            let step = match self.stack(k, &active)? {
                Some(st) => {
                    let (gain, p_plus) = self.update(k, &pm, &st)?;
                    p = p_plus;
                    Some(StepTape { gain, offsets: st.offsets })
                }
                None => {
                    p = pm;
                    None
                }
            };
            check_finite_matrix(&format!("P+ at step {k}"), &p)?;
            posterior_variance.push(diag_vec(&p));
            if whole {
                posterior.push(p.clone());
            }
            if tape {
                steps.push(step);
            }
        }
        for k in kk + 1..=self.forecast {
            let a = transitions.get(k);
            p = sym(&(&*a * &p * a.transpose() + &w));
        }
        check_finite_matrix("P_F", &p)?;
        let t = sym(&f.t);
        let trace_term = t.component_mul(&p).sum(); // trace(T P) for symmetric P
        if !(trace_term.is_finite() && effort.is_finite()) {
            return Err(RefError::NonFinite("cost".into()));
        }
        Ok(Forward { states, controls, tape: steps, posterior_variance, posterior, p_forecast: p, trace_term, effort })
    }

    fn backward(&self, fw: Forward) -> Result<Evaluation> {
        let kk = self.horizon;
        let n = self.field.len();
        let transitions = self.transitions()?;
        let nv = self.vehicles.len();
        let nsens = nv + self.fixed.len();

        // S_F = T, S_{k-1} = A_k^T S_k A_k down to S_K = Phi^T T Phi, Phi = A_F ... A_{K+1}.
        let mut s = sym(&self.field.t);
        for k in (kk + 1..=self.forecast).rev() {
            let a = transitions.get(k);
            s = sym(&(a.transpose() * &s * &*a));
        }
        let mut adjoint_diagonal = vec![Vec::new(); kk + 1];
        adjoint_diagonal[kk] = diag_vec(&s);
        let mut noise_sensitivity = vec![vec![vec![0.0; n]; kk + 1]; nsens];
        for k in (1..=kk).rev() {
            let active = self.active_sensors(k, &fw.states);
            let s_minus = match (&fw.tape[k - 1], self.stack(k, &active)?) {
                (Some(u), Some(st)) => {
                    // dJ/dR = L^T S L: only the diagonal entries are needed.
                    let sl = &s * &u.gain;
                    for (act, &o) in active.iter().zip(&u.offsets) {
                        let dst = &mut noise_sensitivity[act.sensor][k];
                        for (j, d) in dst.iter_mut().enumerate() {
                            *d = u.gain.column(o + j).dot(&sl.column(o + j));
                        }
                    }
                    // dJ/dP- = (I - L H)^T S (I - L H).
                    let c = DMatrix::identity(n, n) - &u.gain * &st.h;
                    c.transpose() * &s * c
                }
                (None, None) => s.clone(),
                _ => return Err(RefError::Size(format!("tape and sensors disagree at step {k}"))),
            };
            let a = transitions.get(k);
            s = sym(&(a.transpose() * s_minus * &*a));
            check_finite_matrix(&format!("adjoint at step {}", k - 1), &s)?;
            adjoint_diagonal[k - 1] = diag_vec(&s);
        }

        // Vehicle adjoint.
        let mut gradient = Vec::with_capacity(nv);
        let mut position_gradient = Vec::with_capacity(nv);
        for (i, v) in self.vehicles.iter().enumerate() {
            let qs = &fw.states[i];
            let us = &fw.controls[i];
            let nq = v.dynamics.state_dim();
            let mut dpos = vec![[0.0; 2]; kk + 1];
            let mut d = vec![DVector::zeros(nq); kk + 1];
            for k in 1..=kk {
                if !v.schedule.is_active(k) {
                    continue;
                }
                let pos = v.position(&qs[k]);
                let mut g = [0.0; 2];
                for (j, &dr) in noise_sensitivity[i][k].iter().enumerate() {
                    let gr = v.sensor.noise_gradient(pos, self.field.positions[j]);
                    g[0] += dr * gr[0];
                    g[1] += dr * gr[1];
                }
                dpos[k] = g;
                d[k][v.position_index[0]] += g[0];
                d[k][v.position_index[1]] += g[1];
            }
            let mut grad = vec![Vec::new(); kk];
            if kk > 0 {
                let mut lambda = &d[kk] + v.terminal_grad(&qs[kk]);
                for k in (0..kk).rev() {
                    let (fk, gk) = v.dynamics.jacobians(k, &qs[k], &us[k]);
                    let gu = gk.tr_mul(&lambda) + v.running_grad_u(&qs[k], &us[k]);
                    if !gu.iter().all(|x| x.is_finite()) {
                        return Err(RefError::NonFinite(format!("gradient of vehicle {i} step {k}")));
                    }
                    grad[k] = gu.iter().copied().collect();
                    if k >= 1 {
                        lambda = &d[k] + v.running_grad_q(&qs[k], &us[k]) + fk.tr_mul(&lambda);
                    }
                }
            }
            gradient.push(grad);
            position_gradient.push(dpos);
        }

        let positions =
            self.vehicles.iter().zip(&fw.states).map(|(v, qs)| qs.iter().map(|q| v.position(q)).collect()).collect();
        let states = fw.states.iter().map(|qs| qs.iter().map(|q| q.iter().copied().collect()).collect()).collect();
        Ok(Evaluation {
            cost: fw.trace_term + fw.effort,
            trace_term: fw.trace_term,
            effort: fw.effort,
            gradient,
            forecast_variance: diag_vec(&fw.p_forecast),
            sensitivity: adjoint_diagonal[0].clone(),
            positions,
            states,
            posterior_variance: fw.posterior_variance,
            adjoint_diagonal,
            noise_sensitivity,
            position_gradient,
        })
    }
}
