//! Optimal assignment on `f64` scores, exact on floating-point scores (no rounding to
//! integers, so near-ties are decided by the scores): SciPy's `linear_sum_assignment`
//! (shortest augmenting paths, Crouse 2016, `rectangular_lsap.cpp`) step for step, so that
//! exact ties are broken as TrackEval and py-motmetrics, which call it, break them.

/// The assignment of rows to columns that maximises the total score, over a `rows × cols`
/// matrix given by `score(i, j)`. Returns `(row, col)` pairs for every row when `rows ≤ cols`
/// (else every column), in row order. Scores must be finite. Ties are broken as SciPy's
/// `linear_sum_assignment(-score)` breaks them.
pub fn max_score_assignment(
    rows: usize,
    cols: usize,
    score: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    // SciPy transposes a matrix with more rows than columns, and minimises the negated score.
    let transpose = cols < rows;
    let (nr, nc) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let mut cost = vec![0.0f64; nr * nc];
    for i in 0..nr {
        for j in 0..nc {
            let s = if transpose { score(j, i) } else { score(i, j) };
            cost[i * nc + j] = if s.is_finite() { -s } else { 0.0 };
        }
    }
    let col4row = solve(nr, nc, &cost);
    let mut out: Vec<(usize, usize)> = col4row
        .iter()
        .enumerate()
        .filter_map(|(i, &j)| j.map(|j| if transpose { (j, i) } else { (i, j) }))
        .collect();
    out.sort_unstable();
    out
}

/// The shortest augmenting path from row `i` (SciPy's `augmenting_path`): the sink column
/// and the path's cost, or `None` when no column can be reached.
#[allow(clippy::too_many_arguments)]
fn augmenting_path(
    nc: usize,
    cost: &[f64],
    u: &[f64],
    v: &[f64],
    path: &mut [usize],
    row4col: &[Option<usize>],
    shortest: &mut [f64],
    mut i: usize,
    sr: &mut [bool],
    sc: &mut [bool],
    remaining: &mut [usize],
) -> Option<(usize, f64)> {
    let mut min_val = 0.0f64;
    let mut num_remaining = nc;
    for (it, r) in remaining.iter_mut().enumerate() {
        // Filled in reverse order: a constant matrix gives the identity.
        *r = nc - it - 1;
    }
    sr.fill(false);
    sc.fill(false);
    shortest.fill(f64::INFINITY);
    loop {
        let mut index = usize::MAX;
        let mut lowest = f64::INFINITY;
        sr[i] = true;
        for (it, &j) in remaining.iter().enumerate().take(num_remaining) {
            let r = min_val + cost[i * nc + j] - u[i] - v[j];
            if r < shortest[j] {
                path[j] = i;
                shortest[j] = r;
            }
            if shortest[j] < lowest || (shortest[j] == lowest && row4col[j].is_none()) {
                lowest = shortest[j];
                index = it;
            }
        }
        min_val = lowest;
        if min_val == f64::INFINITY || index == usize::MAX {
            return None;
        }
        let j = remaining[index];
        sc[j] = true;
        num_remaining -= 1;
        remaining[index] = remaining[num_remaining];
        match row4col[j] {
            None => return Some((j, min_val)),
            Some(r) => i = r,
        }
    }
}

/// SciPy's `solve` for `nr ≤ nc`: the column of each row.
fn solve(nr: usize, nc: usize, cost: &[f64]) -> Vec<Option<usize>> {
    let mut u = vec![0.0f64; nr];
    let mut v = vec![0.0f64; nc];
    let mut shortest = vec![f64::INFINITY; nc];
    let mut path = vec![usize::MAX; nc];
    let mut col4row: Vec<Option<usize>> = vec![None; nr];
    let mut row4col: Vec<Option<usize>> = vec![None; nc];
    let mut sr = vec![false; nr];
    let mut sc = vec![false; nc];
    let mut remaining = vec![0usize; nc];
    for cur_row in 0..nr {
        let Some((sink, min_val)) = augmenting_path(
            nc,
            cost,
            &u,
            &v,
            &mut path,
            &row4col,
            &mut shortest,
            cur_row,
            &mut sr,
            &mut sc,
            &mut remaining,
        ) else {
            break;
        };
        u[cur_row] += min_val;
        for i in 0..nr {
            if sr[i] && i != cur_row {
                if let Some(c) = col4row[i] {
                    u[i] += min_val - shortest[c];
                }
            }
        }
        for j in 0..nc {
            if sc[j] {
                v[j] -= min_val - shortest[j];
            }
        }
        let mut j = sink;
        loop {
            let i = path[j];
            row4col[j] = Some(i);
            let previous = col4row[i].replace(j);
            if i == cur_row {
                break;
            }
            match previous {
                Some(p) => j = p,
                None => break,
            }
        }
    }
    col4row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_best_total_not_the_greedy_one() {
        // Greedy takes (0,0)=0.9 then (1,1)=0.1: 1.0. Optimal: (0,1)+(1,0) = 0.8+0.7 = 1.5.
        let s = [[0.9, 0.8], [0.7, 0.1]];
        assert_eq!(
            max_score_assignment(2, 2, |i, j| s[i][j]),
            vec![(0, 1), (1, 0)]
        );
    }

    #[test]
    fn rectangular_both_ways() {
        let s = [[0.1, 0.5, 0.9]];
        assert_eq!(max_score_assignment(1, 3, |i, j| s[i][j]), vec![(0, 2)]);
        assert_eq!(max_score_assignment(3, 1, |i, j| s[j][i]), vec![(2, 0)]);
        assert!(max_score_assignment(0, 3, |_, _| 1.0).is_empty());
    }

    #[test]
    fn brute_force_agreement() {
        // Pseudo-random 4x5 matrices: the total equals the best over all injections.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..50 {
            let s: Vec<Vec<f64>> = (0..4).map(|_| (0..5).map(|_| rnd()).collect()).collect();
            let got: f64 = max_score_assignment(4, 5, |i, j| s[i][j])
                .iter()
                .map(|&(i, j)| s[i][j])
                .sum();
            let mut best = f64::MIN;
            for a in 0..5 {
                for b in 0..5 {
                    for c in 0..5 {
                        for d in 0..5 {
                            let cols = [a, b, c, d];
                            if (0..4).all(|x| (0..x).all(|y| cols[x] != cols[y])) {
                                best = best.max((0..4).map(|r| s[r][cols[r]]).sum());
                            }
                        }
                    }
                }
            }
            assert!((got - best).abs() < 1e-12, "{got} {best}");
        }
    }
}
