//! Curve fitting as an argmin problem: a [`Model`] written once over [`Real`], data, weights,
//! and positivity by a log transform.

use crate::FitError;
use crate::dual::{Dual, MAX_PARAMETERS, Real};
use argmin::core::{Error, Jacobian, Operator};
use nalgebra::{DMatrix, DVector};

/// A model `y = f(x; p)`, written once over [`Real`] so that its Jacobian is exact.
pub trait Model {
    /// Parameter names, in order.
    fn names(&self) -> &[&'static str];
    /// `f(x; p)`; `x` is one row of predictors.
    fn evaluate<T: Real>(&self, x: &[f64], p: &[T]) -> T;
    /// Which parameters must stay positive. They are fitted as `p = exp(q)`: the solver moves
    /// `q` freely and `p` can never cross zero; uncertainties are computed for `p` itself at
    /// the solution, where the transform plays no part.
    fn positive(&self) -> &[bool] {
        &[]
    }
    /// Fit `ln f` to `ln y` instead of `f` to `y` (power laws over decades).
    fn log_response(&self) -> bool {
        false
    }
}

/// Data and a model: an argmin `Operator` (residuals) and `Jacobian`, on nalgebra's dynamic
/// types, as argmin's Gauss-Newton expects.
#[derive(Debug, Clone)]
pub struct CurveFit<M> {
    /// The model.
    pub model: M,
    x: Vec<f64>,
    stride: usize,
    y: DVector<f64>,
    weights: DVector<f64>,
    transformed: Vec<bool>,
}

impl<M: Model> CurveFit<M> {
    /// `x` has `y.len()` rows of `stride` predictors each. Errors on mismatched lengths,
    /// non-finite data, fewer points than parameters, or data outside a log model's domain.
    pub fn new(model: M, x: Vec<f64>, stride: usize, y: Vec<f64>) -> Result<Self, FitError> {
        let n = model.names().len();
        if stride == 0 || x.len() != y.len() * stride {
            return Err(FitError::LengthMismatch {
                x: x.len() / stride.max(1),
                y: y.len(),
            });
        }
        for (what, values) in [("x", &x), ("y", &y)] {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(FitError::NonFiniteData { what, index, value });
            }
        }
        // At least one degree of freedom: with as many points as parameters the curve passes
        // through every point and the residual variance, hence every error, is undefined.
        if y.len() <= n {
            return Err(FitError::TooFewPoints {
                points: y.len(),
                parameters: n,
            });
        }
        if model.log_response() {
            if let Some((index, &value)) = y.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                return Err(FitError::OutOfDomain {
                    what: "y",
                    index,
                    value,
                    requirement: "a power law needs y > 0",
                });
            }
        }
        let transformed = (0..n)
            .map(|j| model.positive().get(j).copied().unwrap_or(false))
            .collect();
        let m = y.len();
        Ok(Self {
            model,
            x,
            stride,
            y: DVector::from_vec(y),
            weights: DVector::from_element(m, 1.0),
            transformed,
        })
    }

    /// The same fit without the positivity transform (for uncertainties in `p`).
    pub fn untransformed(&self) -> Self
    where
        M: Clone,
    {
        Self {
            transformed: vec![false; self.transformed.len()],
            ..self.clone()
        }
    }

    /// Number of data points.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Whether there is no data.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Observed responses.
    pub fn y(&self) -> &DVector<f64> {
        &self.y
    }

    /// Predictors of row `i`.
    pub fn x_row(&self, i: usize) -> &[f64] {
        self.x
            .get(i * self.stride..(i + 1) * self.stride)
            .unwrap_or(&[])
    }

    /// Set per-point weights (robust reweighting).
    pub fn set_weights(&mut self, weights: DVector<f64>) {
        self.weights = weights;
    }

    /// Solver coordinates `q` from model parameters `p`.
    pub fn to_solver(&self, p: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            p.len(),
            p.iter()
                .zip(&self.transformed)
                .map(|(v, t)| if *t { v.ln() } else { *v }),
        )
    }

    /// Model parameters `p` from solver coordinates `q`.
    pub fn to_model(&self, q: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            q.len(),
            q.iter()
                .zip(&self.transformed)
                .map(|(v, t)| if *t { v.exp() } else { *v }),
        )
    }

    /// The model's prediction at row `i` for parameters `p`.
    pub fn predict(&self, i: usize, p: &DVector<f64>) -> f64 {
        self.model.evaluate(self.x_row(i), p.as_slice())
    }

    fn response(&self, value: f64) -> f64 {
        if self.model.log_response() {
            value.ln()
        } else {
            value
        }
    }

    /// Residuals `w_i (f(x_i; p(q)) - y_i)` (on `ln` for log models).
    pub fn residuals(&self, q: &DVector<f64>) -> DVector<f64> {
        let p = self.to_model(q);
        DVector::from_iterator(
            self.len(),
            (0..self.len()).map(|i| {
                let f = self.response(self.predict(i, &p));
                self.weights[i] * (f - self.response(self.y[i]))
            }),
        )
    }

    /// Exact Jacobian of the residuals in `q`, by forward-mode differentiation.
    pub fn jacobian_matrix(&self, q: &DVector<f64>) -> DMatrix<f64> {
        let n = q.len().min(MAX_PARAMETERS);
        let parameters: Vec<Dual> = (0..n)
            .map(|j| {
                let v = Dual::variable(q[j], j);
                if self.transformed[j] { v.exp() } else { v }
            })
            .collect();
        let mut jacobian = DMatrix::zeros(self.len(), q.len());
        for i in 0..self.len() {
            let mut f = self.model.evaluate(self.x_row(i), &parameters);
            if self.model.log_response() {
                f = f.ln();
            }
            for j in 0..n {
                jacobian[(i, j)] = self.weights[i] * f.gradient[j];
            }
        }
        jacobian
    }
}

impl<M: Model> Operator for CurveFit<M> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, q: &Self::Param) -> Result<Self::Output, Error> {
        Ok(self.residuals(q))
    }
}

impl<M: Model> Jacobian for CurveFit<M> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, q: &Self::Param) -> Result<Self::Jacobian, Error> {
        Ok(self.jacobian_matrix(q))
    }
}

/// Forward-difference Jacobian of `residuals` at `x`, step `sqrt(eps) max(|x_j|, 1e-8)`
/// (MINPACK's fdjac2), for problems that give none.
pub fn forward_difference<F: Fn(&DVector<f64>) -> DVector<f64>>(
    residuals: F,
    x: &DVector<f64>,
) -> DMatrix<f64> {
    let f0 = residuals(x);
    let mut jacobian = DMatrix::zeros(f0.len(), x.len());
    let epsilon = f64::EPSILON.sqrt();
    for j in 0..x.len() {
        let h = epsilon * x[j].abs().max(1e-8);
        let mut shifted = x.clone();
        shifted[j] += h;
        let column = (residuals(&shifted) - &f0) / h;
        jacobian.set_column(j, &column);
    }
    jacobian
}

/// A problem given only by its residuals: an argmin `Operator` whose `Jacobian` is the forward
/// difference of [`forward_difference`].
#[derive(Debug, Clone)]
pub struct ResidualsOnly<F>(pub F);

impl<F: Fn(&DVector<f64>) -> DVector<f64>> Operator for ResidualsOnly<F> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &Self::Param) -> Result<Self::Output, Error> {
        Ok((self.0)(p))
    }
}

impl<F: Fn(&DVector<f64>) -> DVector<f64>> Jacobian for ResidualsOnly<F> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &Self::Param) -> Result<Self::Jacobian, Error> {
        Ok(forward_difference(&self.0, p))
    }
}
