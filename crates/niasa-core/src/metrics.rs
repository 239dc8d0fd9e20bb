//! Settling metrics on an error record.

/// Whether an error `e` [m] is inside the band ±`tol` [m] (NaN is not).
#[inline]
pub fn inside(e: f64, tol: f64) -> bool {
    e.abs() <= tol
}

/// Time [s] from `move_end` until `|error|` stays within `tol` [m] for the rest of the record,
/// or `None` when the last sample is outside the band (not settled within the record).
///
/// `t` and `error` are sampled together; a record already inside the band from `move_end`
/// on settles at 0.
pub fn settling_time(t: &[f64], error: &[f64], move_end: f64, tol: f64) -> Option<f64> {
    let last_out = error.iter().rposition(|&e| !inside(e, tol));
    match last_out {
        None => Some(0.0),
        Some(k) if k + 1 >= error.len() => None,
        Some(k) => Some((t[k + 1] - move_end).max(0.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settling_edge_cases() {
        let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let inside = vec![0.0; 10];
        assert_eq!(settling_time(&t, &inside, 2.0, 1.0), Some(0.0));
        let mut late = inside.clone();
        late[6] = 2.0;
        assert_eq!(settling_time(&t, &late, 2.0, 1.0), Some(5.0));
        let mut never = inside.clone();
        never[9] = 2.0;
        assert_eq!(settling_time(&t, &never, 2.0, 1.0), None);
        let mut early = inside;
        early[1] = 5.0;
        assert_eq!(settling_time(&t, &early, 2.0, 1.0), Some(0.0));
        let mut nan = vec![0.0; 10];
        nan[4] = f64::NAN;
        assert_eq!(settling_time(&t, &nan, 0.0, 1.0), Some(5.0));
    }
}
