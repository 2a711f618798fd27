//! Group statistics of bursts on a target face, over each burst's rounds fired (a round
//! with a NaN coordinate was not fired): the mean point of impact, the mean radius about
//! it and the extreme spread, in one pass per burst (the range card's group columns, for
//! every shooter at every range). The Python home of the statistics is
//! `shoulderfire.metrics.group`, which calls this.

use rayon::prelude::*;

use crate::error::CoreError;

/// The values per burst: MPI h, MPI v, mean radius, extreme spread (m).
pub const GROUP_COLUMNS: usize = 4;
/// Bursts per parallel task.
const TASK: usize = 2048;

/// `out` (bursts, [`GROUP_COLUMNS`]) for `points` (bursts, rounds, 2: h, v in m): over the
/// rounds fired, MPI (h, v), mean distance from it, largest distance between two impacts;
/// the spreads 0 for one round fired, every value NaN for none.
pub fn group_columns(points: &[f64], rounds: usize, out: &mut [f64]) -> Result<(), CoreError> {
    let n = out.len() / GROUP_COLUMNS;
    if out.len() != n * GROUP_COLUMNS || points.len() != n * rounds * 2 {
        return Err(CoreError::InvalidInput(format!(
            "group statistics: {} values are not (bursts, rounds {rounds}, 2) for {n} bursts",
            points.len()
        )));
    }
    out.par_chunks_mut(TASK * GROUP_COLUMNS).enumerate().for_each(|(t, o)| {
        for (i, row) in o.chunks_mut(GROUP_COLUMNS).enumerate() {
            let b = t * TASK + i;
            row.copy_from_slice(&burst(&points[b * rounds * 2..(b + 1) * rounds * 2]));
        }
    });
    Ok(())
}

/// One burst's columns (`p`: rounds x (h, v)).
fn burst(p: &[f64]) -> [f64; GROUP_COLUMNS] {
    let fired = |r: &&[f64]| !(r[0].is_nan() || r[1].is_nan());
    let (mut n, mut sh, mut sv) = (0usize, 0.0, 0.0);
    for r in p.chunks_exact(2).filter(fired) {
        n += 1;
        sh += r[0];
        sv += r[1];
    }
    if n == 0 {
        return [f64::NAN; GROUP_COLUMNS];
    }
    let (mh, mv) = (sh / n as f64, sv / n as f64);
    let mut radius = 0.0;
    let mut spread: f64 = 0.0;
    for (k, a) in p.chunks_exact(2).enumerate().filter(|(_, r)| fired(r)) {
        radius += (a[0] - mh).hypot(a[1] - mv);
        for b in p[2 * (k + 1)..].chunks_exact(2).filter(fired) {
            spread = spread.max((b[0] - a[0]).hypot(b[1] - a[1]));
        }
    }
    [mh, mv, radius / n as f64, spread]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_burst_of_three_and_its_unfired_rounds() {
        // (0, 0), (3, 4), (6, 0): MPI (3, 4/3), ES 6.
        let p = [0.0, 0.0, 3.0, 4.0, f64::NAN, 1.0, 6.0, 0.0];
        let mut out = [0.0; 4];
        group_columns(&p, 4, &mut out).unwrap();
        let (mh, mv): (f64, f64) = (3.0, 4.0 / 3.0);
        let r = [(0.0 - mh).hypot(-mv), (0.0f64).hypot(4.0 - mv), (3.0f64).hypot(-mv)];
        assert_eq!(out[..2], [mh, mv]);
        assert!((out[2] - r.iter().sum::<f64>() / 3.0).abs() < 1e-15);
        assert_eq!(out[3], 6.0);
        let mut one = [0.0; 4];
        group_columns(&[1.0, 2.0, f64::NAN, f64::NAN], 2, &mut one).unwrap();
        assert_eq!(one, [1.0, 2.0, 0.0, 0.0]);
        group_columns(&[f64::NAN, 0.0], 1, &mut one).unwrap();
        assert!(one.iter().all(|v| v.is_nan()));
        assert!(group_columns(&[0.0; 3], 2, &mut one).is_err());
    }
}
