//! The optimal one-to-one assignment of the tracker, and the distances it uses.
//!
//! There are two assignment solvers in the crate, on purpose: this one ([`assign`]: most pairs
//! first, then least total cost, costs rounded to 1/1000 and solved in integers by
//! `pathfinding`'s Kuhn–Munkres) decides the paper's association, merges and splits, and its
//! rounding and tie-breaking are part of the outputs the paper preset must reproduce byte for
//! byte; [`crate::eval::assign`] (exact on `f64` scores) is the evaluation's, where near-ties
//! must be decided by the scores themselves as the reference tools do. Replacing either by the
//! other would change results (tracks.txt of the paper's method, or CLEAR MOT figures).

use crate::pipeline::blobs::BBox;
use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;

pub(super) fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// Distance from a point to a box (0 inside or on it).
pub(super) fn box_dist(b: &BBox, p: (f64, f64)) -> f64 {
    let dx = (b.x - p.0).max(p.0 - (b.x + b.w)).max(0.0);
    let dy = (b.y - p.1).max(p.1 - (b.y + b.h)).max(0.0);
    dx.hypot(dy)
}

/// Optimal one-to-one assignment: `feasible(i, j)` gives a cost or `None`; returns pairs that
/// maximise the number of matches and then minimise the total cost.
pub fn assign(
    rows: usize,
    cols: usize,
    cost: impl Fn(usize, usize) -> Option<f64>,
) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    const BIG: i64 = 1_000_000_000_000;
    let n = rows.max(cols);
    let mut m = Matrix::new(n, n, 0i64);
    let mut any = false;
    for i in 0..rows {
        for j in 0..cols {
            if let Some(c) = cost(i, j) {
                let c = (c.max(0.0) * 1000.0).round().min(1e9) as i64;
                m[(i, j)] = BIG - c;
                any = true;
            }
        }
    }
    if !any {
        return Vec::new();
    }
    let (_, cols_of_rows) = kuhn_munkres(&m);
    cols_of_rows
        .into_iter()
        .enumerate()
        .filter(|&(i, j)| i < rows && j < cols && m[(i, j)] > 0)
        .collect()
}
