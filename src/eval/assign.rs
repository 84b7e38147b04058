//! Optimal assignment on `f64` scores (the Hungarian method, shortest augmenting paths), exact
//! on floating-point scores: no rounding to integers, so near-ties are decided by the scores.

/// The assignment of rows to columns that maximises the total score, over a `rows × cols`
/// matrix given by `score(i, j)`. Returns `(row, col)` pairs for every row when `rows ≤ cols`
/// (else every column), in row order. Scores must be finite. Ties are decided by the order of
/// rows and columns, deterministically.
pub fn max_score_assignment(
    rows: usize,
    cols: usize,
    score: impl Fn(usize, usize) -> f64,
) -> Vec<(usize, usize)> {
    solve(rows, cols, &score)
}

fn solve(rows: usize, cols: usize, score: &dyn Fn(usize, usize) -> f64) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 {
        return Vec::new();
    }
    if rows > cols {
        let mut t = solve(cols, rows, &|i, j| score(j, i));
        for p in &mut t {
            *p = (p.1, p.0);
        }
        t.sort_unstable();
        return t;
    }
    // Minimise cost = -score. Classic O(n²m) potentials formulation, 1-based helpers.
    let (n, m) = (rows, cols);
    let cost = |i: usize, j: usize| -score(i - 1, j - 1);
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut p = vec![0usize; m + 1]; // p[j]: the row assigned to column j (0 = none)
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![f64::INFINITY; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost(i0, j) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            if j1 == 0 {
                // Only with non-finite scores; stop rather than loop.
                break;
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out: Vec<(usize, usize)> = (1..=m)
        .filter(|&j| p[j] != 0)
        .map(|j| (p[j] - 1, j - 1))
        .collect();
    out.sort_unstable();
    out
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
