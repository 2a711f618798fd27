//! The flight's small-deviation form: a shot's mean impact point at each range from its
//! launch angles and its muzzle-velocity and crosswind deviations, by the flight table's
//! Taylor terms (`shoulderfire.models.ballistics.FlightTable`, whose `impacts` calls this).
//! In one pass per shot, written in the layout the hit kernel reads (range-major), where
//! numpy made a temporary per term and then copied the points twice.

use rayon::prelude::*;

use crate::error::CoreError;

/// The table's terms the form reads, in the order the caller passes them (m, m/rad,
/// m/rad^2, m per m/s, m per (m/s)^2): each (tables, ranges).
pub const TERMS: [&str; 14] = [
    "drop",
    "drift",
    "dv_dangle",
    "dh_dangle",
    "d2v_dangle2",
    "d2v_dhangle2",
    "dh_dvangle",
    "d2h_dvangle2",
    "dv_dv0",
    "dh_dv0",
    "d2v_dv02",
    "d2h_dv02",
    "dh_dwind",
    "dh_dwind_dv0",
];
const DROP: usize = 0;
const DRIFT: usize = 1;
const DV_DA: usize = 2;
const DH_DA: usize = 3;
const D2V_DA2: usize = 4;
const D2V_DHA2: usize = 5;
const DH_DVA: usize = 6;
const D2H_DVA2: usize = 7;
const DV_DV0: usize = 8;
const DH_DV0: usize = 9;
const D2V_DV02: usize = 10;
const D2H_DV02: usize = 11;
const DH_DW: usize = 12;
const DH_DW_DV0: usize = 13;

/// Shots per parallel task.
const TASK: usize = 2048;

/// The flight table's terms: `terms[t]` holds (tables, ranges) values of [`TERMS`]`[t]`.
/// One table serves every shot, or each of `tables` serves an equal run of consecutive
/// shots (a burst's rounds, its row's table).
pub struct FlightForm<'a> {
    pub terms: [&'a [f64]; TERMS.len()],
    pub tables: usize,
    pub ranges: usize,
}

/// The shots (one value each): launch angles from the zeroed bore (rad) and the
/// deviations of muzzle velocity and crosswind (m/s; `None`: zero).
pub struct Departures<'a> {
    pub v_angles: &'a [f64],
    pub h_angles: &'a [f64],
    pub dv0: Option<&'a [f64]>,
    pub dwind: Option<&'a [f64]>,
}

/// Where the points go in `out` and from what they are measured.
#[derive(Clone, Copy, Debug)]
pub struct Layout {
    /// (ranges, shots, 2) when true, else (shots, ranges, 2); the pair is (h, v) in m.
    pub range_major: bool,
    /// From the nominal shot's point (sights set for the range and the mean wind: the
    /// drop and drift left out) when true, else from the point of aim.
    pub from_nominal: bool,
}

/// Mean impact points of `shots` through `form`, written to `out` in `layout`. A
/// non-finite angle or deviation gives a non-finite point (a round not fired stays NaN).
pub fn impacts(
    form: &FlightForm<'_>,
    shots: &Departures<'_>,
    layout: Layout,
    out: &mut [f64],
) -> Result<(), CoreError> {
    let n = shots.v_angles.len();
    let r = form.ranges;
    let bad = |what: String| Err(CoreError::InvalidInput(format!("flight impacts: {what}")));
    if form.tables == 0 || form.terms.iter().any(|t| t.len() != form.tables * r) {
        return bad(format!("every term needs (tables >= 1, ranges {r}) values for {} tables", form.tables));
    }
    if n % form.tables != 0 {
        return bad(format!("{n} shots do not share {} tables equally", form.tables));
    }
    let deviations = [Some(shots.h_angles), shots.dv0, shots.dwind];
    if deviations.iter().flatten().any(|d| d.len() != n) {
        return bad(format!("the angles and deviations need one value per shot ({n})"));
    }
    if out.len() != 2 * n * r {
        return bad(format!("`out` needs (shots {n}) x (ranges {r}) x 2 values, got {}", out.len()));
    }
    if n == 0 || r == 0 {
        return Ok(());
    }
    let per_table = n / form.tables;
    // The angles' tangents once per shot, not once per range.
    let mut tans = crate::error::try_filled("the launch angles' tangents (shots x 2)", 2 * n, 0.0)?;
    tans.par_chunks_mut(2 * TASK).enumerate().for_each(|(t, o)| {
        for (k, pair) in o.chunks_exact_mut(2).enumerate() {
            let i = t * TASK + k;
            pair[0] = shots.v_angles[i].tan();
            pair[1] = shots.h_angles[i].tan();
        }
    });
    let at = |i: usize, j: usize, o: &mut [f64]| {
        let (h, v) = point(form, shots, (tans[2 * i], tans[2 * i + 1]), layout.from_nominal, i / per_table, i, j);
        o[0] = h;
        o[1] = v;
    };
    if layout.range_major {
        out.par_chunks_mut(2 * n).enumerate().for_each(|(j, per_range)| {
            per_range.par_chunks_mut(2 * TASK).enumerate().for_each(|(t, o)| {
                for (k, pair) in o.chunks_exact_mut(2).enumerate() {
                    at(t * TASK + k, j, pair);
                }
            })
        });
    } else {
        out.par_chunks_mut(2 * r * TASK).enumerate().for_each(|(t, o)| {
            for (k, per_shot) in o.chunks_exact_mut(2 * r).enumerate() {
                for (j, pair) in per_shot.chunks_exact_mut(2).enumerate() {
                    at(t * TASK + k, j, pair);
                }
            }
        });
    }
    Ok(())
}

/// Shot `i`'s point (h, v) at range `j` of table `table`: the Taylor form in `tv`, `th`,
/// the tangents of its angles (the operations in `FlightTable.impacts`' order, which
/// numpy's used).
#[inline(always)]
fn point(
    form: &FlightForm<'_>,
    shots: &Departures<'_>,
    (tv, th): (f64, f64),
    from_nominal: bool,
    table: usize,
    i: usize,
    j: usize,
) -> (f64, f64) {
    let c = |term: usize| form.terms[term][table * form.ranges + j];
    let dv0 = shots.dv0.map_or(0.0, |d| d[i]);
    let dwind = shots.dwind.map_or(0.0, |d| d[i]);
    let (drop, drift) = if from_nominal { (0.0, 0.0) } else { (c(DROP), c(DRIFT)) };
    let v = drop
        + (c(DV_DA) + 0.5 * c(D2V_DA2) * tv) * tv
        + 0.5 * c(D2V_DHA2) * th * th
        + (c(DV_DV0) + 0.5 * c(D2V_DV02) * dv0) * dv0;
    let h = drift
        + c(DH_DA) * th
        + (c(DH_DVA) + 0.5 * c(D2H_DVA2) * tv) * tv
        + (c(DH_DW) + c(DH_DW_DV0) * dv0) * dwind
        + (c(DH_DV0) + 0.5 * c(D2H_DV02) * dv0) * dv0;
    (h, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One table, two ranges, each term a distinct value: the form against its terms
    /// written out by hand for one shot.
    #[test]
    fn one_shot_matches_the_terms_written_out() {
        let vals: Vec<[f64; 2]> = (0..TERMS.len()).map(|t| [1.0 + t as f64, 0.5 - 0.1 * t as f64]).collect();
        let terms: [&[f64]; TERMS.len()] = std::array::from_fn(|t| &vals[t][..]);
        let form = FlightForm { terms, tables: 1, ranges: 2 };
        let (a_v, a_h, dv0, dw) = (0.01_f64, -0.02_f64, 3.0_f64, -1.5_f64);
        let shots = Departures { v_angles: &[a_v], h_angles: &[a_h], dv0: Some(&[dv0]), dwind: Some(&[dw]) };
        let mut out = [0.0; 4];
        impacts(&form, &shots, Layout { range_major: false, from_nominal: false }, &mut out).unwrap();
        for j in 0..2 {
            let c = |t: usize| vals[t][j];
            let (tv, th) = (a_v.tan(), a_h.tan());
            let v = c(DROP)
                + c(DV_DA) * tv
                + 0.5 * c(D2V_DA2) * tv * tv
                + 0.5 * c(D2V_DHA2) * th * th
                + c(DV_DV0) * dv0
                + 0.5 * c(D2V_DV02) * dv0 * dv0;
            let h = c(DRIFT)
                + c(DH_DA) * th
                + c(DH_DVA) * tv
                + 0.5 * c(D2H_DVA2) * tv * tv
                + c(DH_DW) * dw
                + c(DH_DW_DV0) * dv0 * dw
                + c(DH_DV0) * dv0
                + 0.5 * c(D2H_DV02) * dv0 * dv0;
            assert!((out[2 * j] - h).abs() < 1e-12 * h.abs().max(1.0), "h at range {j}");
            assert!((out[2 * j + 1] - v).abs() < 1e-12 * v.abs().max(1.0), "v at range {j}");
        }
    }

    /// Range-major is the transpose of shot-major, and a table per run of shots reads its
    /// own terms; from the nominal shot drops exactly the drop and drift.
    #[test]
    fn layouts_and_tables_agree() {
        let (tables, per, ranges) = (3, 5, 4);
        let n = tables * per;
        let vals: Vec<Vec<f64>> = (0..TERMS.len())
            .map(|t| (0..tables * ranges).map(|k| ((t * 7 + k * 3) % 11) as f64 - 5.0).collect())
            .collect();
        let terms: [&[f64]; TERMS.len()] = std::array::from_fn(|t| &vals[t][..]);
        let form = FlightForm { terms, tables, ranges };
        let va: Vec<f64> = (0..n).map(|i| 1e-3 * i as f64).collect();
        let ha: Vec<f64> = (0..n).map(|i| -2e-3 * i as f64).collect();
        let shots = Departures { v_angles: &va, h_angles: &ha, dv0: None, dwind: None };
        let mut by_shot = vec![0.0; 2 * n * ranges];
        let mut by_range = by_shot.clone();
        let mut nominal = by_shot.clone();
        impacts(&form, &shots, Layout { range_major: false, from_nominal: false }, &mut by_shot).unwrap();
        impacts(&form, &shots, Layout { range_major: true, from_nominal: false }, &mut by_range).unwrap();
        impacts(&form, &shots, Layout { range_major: true, from_nominal: true }, &mut nominal).unwrap();
        for i in 0..n {
            for j in 0..ranges {
                let (s, r) = (2 * (i * ranges + j), 2 * (j * n + i));
                assert_eq!(by_shot[s..s + 2], by_range[r..r + 2]);
                let t = (i / per) * ranges + j;
                assert!((by_range[r] - vals[DRIFT][t] - nominal[r]).abs() < 1e-12);
                assert!((by_range[r + 1] - vals[DROP][t] - nominal[r + 1]).abs() < 1e-12);
            }
        }
        let mut short = vec![0.0; 3];
        assert!(impacts(&form, &shots, Layout { range_major: true, from_nominal: false }, &mut short).is_err());
        let odd = Departures { v_angles: &va[..n - 1], h_angles: &ha[..n - 1], dv0: None, dwind: None };
        assert!(impacts(&form, &odd, Layout { range_major: true, from_nominal: false }, &mut by_range).is_err());
    }
}
