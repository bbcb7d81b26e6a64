//! An iterate with its scaled values and gradients.

use crate::optim::merit::Scaling;
use crate::optim::{Gradients, Values};

/// A point with its values (unscaled, as the problem gave them) and its scaled objective,
/// constraints, gradient and Jacobian (the quantities the QP sees).
pub(super) struct Point {
    pub x: Vec<f64>,
    pub values: Values,
    pub f: f64,
    pub c: Vec<f64>,
    pub g: Vec<f64>,
    pub jac: Vec<Vec<f64>>,
}

impl Point {
    pub fn new(x: Vec<f64>, values: Values, grads: Gradients, scaling: &Scaling) -> Point {
        let f = scaling.objective * values.objective;
        let c = values
            .constraints
            .iter()
            .zip(&scaling.constraints)
            .map(|(v, s)| v * s)
            .collect();
        let g = grads
            .objective
            .iter()
            .map(|v| v * scaling.objective)
            .collect();
        let jac = grads
            .jacobian
            .iter()
            .zip(&scaling.constraints)
            .map(|(row, s)| row.iter().map(|v| v * s).collect())
            .collect();
        Point {
            x,
            values,
            f,
            c,
            g,
            jac,
        }
    }
}
