//! Settling metrics on an error record.
//!
//! A record is an error sequence `e[k]` \[m\] at times `time(k)` \[s\] (the trace's `t`, or `k·T`
//! within one step of a chain — the same numbers) and the time `move_end` at which the commanded
//! move ends. Every metric is computed by the functions here, for single traces (through the
//! Python `Trace` methods) and for the steps of a campaign alike.

/// Whether an error `e` \[m\] is inside the band ±`tol` \[m\] (NaN is not).
#[inline]
pub fn inside(e: f64, tol: f64) -> bool {
    e.abs() <= tol
}

/// Index of the first sample of the final in-band stretch: from it on `|e| <= tol` holds to the
/// end of the record; `None` when the last sample is outside the band.
fn final_entry(error: &[f64], tol: f64) -> Option<usize> {
    final_entries(error, &[tol])[0]
}

/// [`final_entry`] of each of `tols` (each a number, not NaN) in one backward pass over `error`:
/// taken from the smallest band up, a sample outside a band is outside every smaller one, so
/// the last sample outside each band is met in that order.
fn final_entries(error: &[f64], tols: &[f64]) -> Vec<Option<usize>> {
    let mut order: Vec<usize> = (0..tols.len()).collect();
    order.sort_by(|&a, &b| tols[a].total_cmp(&tols[b]));
    let mut last_outside = vec![None; tols.len()];
    // `order[found..]`: the bands not yet left; the samples from `end` on are inside them all.
    let (mut found, mut end) = (0, error.len());
    while let Some(&smallest) = order.get(found) {
        let Some(k) = error[..end]
            .iter()
            .rposition(|&e| !inside(e, tols[smallest]))
        else {
            break;
        };
        while let Some(&i) = order.get(found) {
            if inside(error[k], tols[i]) {
                break;
            }
            last_outside[i] = Some(k);
            found += 1;
        }
        end = k;
    }
    let n = error.len();
    last_outside
        .into_iter()
        .map(|last| match last {
            None => Some(0),
            Some(k) if k + 1 >= n => None,
            Some(k) => Some(k + 1),
        })
        .collect()
}

/// The final entry `entry` ([`final_entry`]), but not before the end of the move: the start
/// of the in-position window.
fn settle_index(
    time: impl Fn(usize) -> f64,
    error: &[f64],
    move_end: f64,
    entry: Option<usize>,
) -> Option<usize> {
    let mut k = entry?;
    while k < error.len() && time(k) < move_end {
        k += 1;
    }
    Some(k.min(error.len().saturating_sub(1)))
}

/// Time \[s\] from `move_end` until `|error|` stays within `tol` \[m\] for the rest of the record,
/// or `None` when the last sample is outside the band (not settled within the record).
///
/// `t` and `error` are sampled together; a record already inside the band from `move_end`
/// on settles at 0.
pub fn settling_time(t: &[f64], error: &[f64], move_end: f64, tol: f64) -> Option<f64> {
    settling_time_at(|k| t[k], error, move_end, tol)
}

/// [`settling_time`] with sample times given by `time(k)` \[s\].
pub fn settling_time_at(
    time: impl Fn(usize) -> f64,
    error: &[f64],
    move_end: f64,
    tol: f64,
) -> Option<f64> {
    settling_from(time, move_end, final_entry(error, tol))
}

/// [`settling_time_at`] of the final entry `entry` ([`final_entry`]).
fn settling_from(time: impl Fn(usize) -> f64, move_end: f64, entry: Option<usize>) -> Option<f64> {
    match entry? {
        0 => Some(0.0),
        k => Some((time(k) - move_end).max(0.0)),
    }
}

/// Time \[s\] from `move_end` until `|error|` first enters ±`tol` \[m\] (at or after `move_end`);
/// `None` if it never does.
pub fn entry_time(
    time: impl Fn(usize) -> f64,
    error: &[f64],
    move_end: f64,
    tol: f64,
) -> Option<f64> {
    entry_times(time, error, move_end, &[tol])[0]
}

/// [`entry_time`] of each band of `tols` \[m\] (each a number, not NaN), in one pass.
fn entry_times(
    time: impl Fn(usize) -> f64,
    error: &[f64],
    move_end: f64,
    tols: &[f64],
) -> Vec<Option<f64>> {
    match move_end_index(&time, error.len(), move_end) {
        Some(from) => first_entries(error, from, tols)
            .into_iter()
            .map(|k| k.map(|k| time(k) - move_end))
            .collect(),
        None => vec![None; tols.len()],
    }
}

/// The first sample at or after `move_end` \[s\] (`error.len()` when none is), found by
/// bisection: sample times rise with `k`. `None` when `move_end` is NaN (no sample is before
/// it, none at or after it).
fn move_end_index(time: impl Fn(usize) -> f64, n: usize, move_end: f64) -> Option<usize> {
    if move_end.is_nan() {
        return None;
    }
    let (mut lo, mut hi) = (0, n);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if time(mid) < move_end {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// The first sample from `from` on inside each band of `tols` (each a number, not NaN), in one
/// forward pass over `error`: taken from the widest band down, a sample inside a band is inside
/// every wider one, so each band is entered no later than every narrower one.
fn first_entries(error: &[f64], from: usize, tols: &[f64]) -> Vec<Option<usize>> {
    let mut order: Vec<usize> = (0..tols.len()).collect();
    order.sort_by(|&a, &b| tols[b].total_cmp(&tols[a]));
    let mut first = vec![None; tols.len()];
    // `order[found..]`: the bands not yet entered.
    let mut found = 0;
    for (k, &e) in error.iter().enumerate().skip(from) {
        while let Some(&i) = order.get(found) {
            if !inside(e, tols[i]) {
                break;
            }
            first[i] = Some(k);
            found += 1;
        }
        if found == order.len() {
            break;
        }
    }
    first
}

/// RMS error \[m\] over `window` \[s\] (`round(window/period)` samples) starting where the error
/// settles to ±`tol` \[m\] (the paper's Table 3 in-position noise: 0.5 s after settling to
/// ±3 nm). `None` when the record never settles or ends before the window does.
pub fn in_position_noise(
    time: impl Fn(usize) -> f64,
    period: f64,
    error: &[f64],
    move_end: f64,
    tol: f64,
    window: f64,
) -> Option<f64> {
    noise_from(
        time,
        period,
        error,
        move_end,
        final_entry(error, tol),
        window,
    )
}

/// [`in_position_noise`] of the final entry `entry` ([`final_entry`]) into its band.
fn noise_from(
    time: impl Fn(usize) -> f64,
    period: f64,
    error: &[f64],
    move_end: f64,
    entry: Option<usize>,
    window: f64,
) -> Option<f64> {
    let k0 = settle_index(&time, error, move_end, entry)?;
    let nw = (window / period).round().max(1.0) as usize;
    let w = error.get(k0..k0 + nw)?;
    Some((w.iter().map(|e| e * e).sum::<f64>() / nw as f64).sqrt())
}

/// Largest excursion \[m\] past the target after `move_end` for a move in `direction` (±1; 0 gives
/// 0): `max(0, max(-direction·e))`, since `e = reference - measured`.
pub fn overshoot(time: impl Fn(usize) -> f64, error: &[f64], move_end: f64, direction: f64) -> f64 {
    let from = move_end_index(time, error.len(), move_end).unwrap_or(error.len());
    let d = direction.signum() * (direction != 0.0) as u8 as f64;
    error[from..].iter().map(|&e| -d * e).fold(0.0, f64::max)
}

/// Largest `|error|` \[m\] while the move runs (`time < move_end`); 0 for an empty move.
pub fn peak_error(time: impl Fn(usize) -> f64, error: &[f64], move_end: f64) -> f64 {
    let end = move_end_index(time, error.len(), move_end).unwrap_or(0);
    error[..end].iter().map(|e| e.abs()).fold(0.0, f64::max)
}

/// What a campaign measures on each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricSettings {
    /// Band of the in-position window's start \[m\] (paper: 3 nm).
    pub in_position_tol: f64,
    /// Length of the in-position window \[s\] (paper: 0.5 s).
    pub in_position_window: f64,
}

/// Metrics of one step (SI units; `NaN` where undefined: not settled, never entered, window
/// beyond the record).
#[derive(Debug, Clone, PartialEq)]
pub struct StepMetrics {
    /// Settling time per tolerance \[s\].
    pub settling: Vec<f64>,
    /// First entry into the band per tolerance \[s after the move's end\].
    pub entry: Vec<f64>,
    /// In-position noise \[m rms\].
    pub in_position_noise: f64,
    /// Overshoot past the target \[m\].
    pub overshoot: f64,
    /// Peak error during the move \[m\].
    pub peak_error: f64,
}

impl StepMetrics {
    /// All metrics of an error record at times `time(k)` \[s\], sampled every `period` \[s\].
    pub fn of(
        time: impl Fn(usize) -> f64 + Copy,
        error: &[f64],
        period: f64,
        move_end: f64,
        direction: f64,
        tolerances: &[f64],
        settings: &MetricSettings,
    ) -> Self {
        let nan = |o: Option<f64>| o.unwrap_or(f64::NAN);
        // Every band's final entry in one pass, the in-position band's last.
        let mut bands = tolerances.to_vec();
        bands.push(settings.in_position_tol);
        let mut entries = final_entries(error, &bands);
        let in_position = entries.pop().flatten();
        Self {
            settling: entries
                .into_iter()
                .map(|k| nan(settling_from(time, move_end, k)))
                .collect(),
            entry: entry_times(time, error, move_end, tolerances)
                .into_iter()
                .map(nan)
                .collect(),
            in_position_noise: nan(noise_from(
                time,
                period,
                error,
                move_end,
                in_position,
                settings.in_position_window,
            )),
            overshoot: overshoot(time, error, move_end, direction),
            peak_error: peak_error(time, error, move_end),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An error record for the one-pass tests: samples in and out of the bands, a NaN, a
    /// negative zero at the end.
    const RECORD: [f64; 12] = [
        5.0,
        -0.2,
        3.0,
        0.05,
        f64::NAN,
        0.5,
        -0.04,
        0.3,
        0.01,
        -0.02,
        0.6,
        -0.0,
    ];

    /// Bands \[m\] in no order, one repeated.
    const BANDS: [f64; 8] = [0.5, 0.03, 10.0, 0.25, 0.5, 1e-3, 0.7, 0.3];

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

    #[test]
    fn one_pass_final_entries_are_each_bands_own() {
        // Fails if the backward pass over several bands gives any band another final entry
        // than a scan for that band alone (bands in any order, repeated, NaN samples, a record
        // ending outside some bands, an empty record).
        let e = RECORD;
        let alone = |err: &[f64], tol: f64| match err.iter().rposition(|&x| !inside(x, tol)) {
            None => Some(0),
            Some(k) if k + 1 >= err.len() => None,
            Some(k) => Some(k + 1),
        };
        let bands = BANDS;
        for n in 0..=e.len() {
            for tols in [&bands[..], &bands[..1], &bands[2..5], &[]] {
                let got = final_entries(&e[..n], tols);
                let want: Vec<_> = tols.iter().map(|&t| alone(&e[..n], t)).collect();
                assert_eq!(got, want, "{n} samples, bands {tols:?}");
            }
        }
    }

    /// Fails if the bisection for the move's end or the one forward pass over the bands gives
    /// any step another entry time, overshoot or peak error than a scan of every sample, as
    /// the metrics were first written (a move ending before the record, inside it, on a sample,
    /// after it, or NaN; bands in any order, repeated; NaN samples; empty records).
    #[test]
    fn one_pass_entries_overshoot_and_peak_are_the_scans() {
        let scan_entry = |err: &[f64], move_end: f64, tol: f64| {
            (0..err.len())
                .find(|&k| k as f64 * 0.5 >= move_end && inside(err[k], tol))
                .map(|k| k as f64 * 0.5 - move_end)
        };
        let scan_overshoot = |err: &[f64], move_end: f64, direction: f64| {
            let d = direction.signum() * (direction != 0.0) as u8 as f64;
            (0..err.len())
                .filter(|&k| k as f64 * 0.5 >= move_end)
                .map(|k| -d * err[k])
                .fold(0.0, f64::max)
        };
        let scan_peak = |err: &[f64], move_end: f64| {
            (0..err.len())
                .take_while(|&k| (k as f64 * 0.5) < move_end)
                .map(|k| err[k].abs())
                .fold(0.0, f64::max)
        };
        let e = RECORD;
        let time = |k: usize| k as f64 * 0.5;
        let bands = BANDS;
        let ends = [-1.0, 0.0, 0.25, 1.0, 2.5, 2.75, 5.5, 6.0, 100.0, f64::NAN];
        for n in 0..=e.len() {
            let err = &e[..n];
            for move_end in ends {
                for tols in [&bands[..], &bands[..1], &bands[2..5]] {
                    let m = StepMetrics::of(
                        time,
                        err,
                        0.5,
                        move_end,
                        1.0,
                        tols,
                        &MetricSettings {
                            in_position_tol: 0.3,
                            in_position_window: 1.0,
                        },
                    );
                    for (got, &tol) in m.entry.iter().zip(tols) {
                        let want = scan_entry(err, move_end, tol).unwrap_or(f64::NAN);
                        assert_eq!(got.to_bits(), want.to_bits(), "{n} {move_end} {tol}");
                    }
                    let tol = tols[0];
                    let alone = entry_time(time, err, move_end, tol);
                    assert_eq!(
                        alone,
                        scan_entry(err, move_end, tol),
                        "{n} {move_end} {tol}"
                    );
                }
                for direction in [1.0, -1.0, 0.0] {
                    let got = overshoot(time, err, move_end, direction);
                    let want = scan_overshoot(err, move_end, direction);
                    assert_eq!(got.to_bits(), want.to_bits(), "{n} {move_end} {direction}");
                }
                let got = peak_error(time, err, move_end);
                assert_eq!(
                    got.to_bits(),
                    scan_peak(err, move_end).to_bits(),
                    "{n} {move_end}"
                );
            }
        }
    }

    #[test]
    fn entry_overshoot_peak_and_window() {
        let time = |k: usize| k as f64;
        // Move ends at 3: the error shrinks, crosses the target (overshoot 0.5 for +1), settles.
        let e = [5.0, 4.0, 3.0, 2.0, 0.8, -0.5, 0.2, 0.1, 0.1, 0.1];
        assert_eq!(entry_time(time, &e, 3.0, 1.0), Some(1.0));
        assert_eq!(entry_time(time, &e, 3.0, 0.01), None);
        assert_eq!(overshoot(time, &e, 3.0, 1.0), 0.5);
        assert_eq!(overshoot(time, &e, 3.0, -1.0), 2.0);
        assert_eq!(overshoot(time, &e, 3.0, 0.0), 0.0);
        assert_eq!(peak_error(time, &e, 3.0), 5.0);
        // Settles to ±0.3 at k = 6: a 3-sample window fits, a 5-sample one does not.
        let rms = in_position_noise(time, 1.0, &e, 3.0, 0.3, 3.0).unwrap();
        assert!((rms - (0.06f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(in_position_noise(time, 1.0, &e, 3.0, 0.3, 5.0), None);
        assert_eq!(in_position_noise(time, 1.0, &e, 3.0, 0.01, 1.0), None);
        // Inside the band from the start: the window starts at the move's end.
        let quiet = [0.1; 10];
        let rms = in_position_noise(time, 1.0, &quiet, 3.0, 0.3, 2.0).unwrap();
        assert!((rms - 0.1).abs() < 1e-15);
    }
}
