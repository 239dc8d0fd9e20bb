//! The replay of `tests/c/replay.c` on niasa-control's laws without `std`: the same code on
//! the host and on the Cortex-M4F.
//!
//! Input, case after case (written by tests/test_embedded.py): the law's name; its f64 and f32
//! parameter structs as the C ABI's `_init` filled them on the host (the bytes in hex, as a
//! drive loads exported coefficients); `reference_m counts reference_counts integral
//! friction_model` (doubles as hex bits); `n`; n lines `reference_m counts reference_counts
//! vff aff`. Output: per sample the f64 command (metre reference) as 16 hex digits and the f32
//! command (count reference) as 8.

use core::fmt::Write;
use core::mem::size_of;

use niasa_control::{
    update, DisturbanceObserverParams, DitherParams, FrictionFeedforwardParams,
    FrictionObserverParams, HigsParams, ImpulsiveParams, Law, NiasaParams, NpidParams, PidParams,
    Real, Reference, ResetPidParams, Start, VariableGainParams,
};

/// A malformed input or a law's refusal.
#[derive(Debug)]
pub struct Error;

impl From<core::fmt::Error> for Error {
    fn from(_: core::fmt::Error) -> Self {
        Error
    }
}

impl From<niasa_control::InvalidParameter> for Error {
    fn from(_: niasa_control::InvalidParameter) -> Self {
        Error
    }
}

type Tokens<'a> =
    core::iter::Filter<core::slice::Split<'a, u8, fn(&u8) -> bool>, fn(&&'a [u8]) -> bool>;

fn tokens(input: &[u8]) -> Tokens<'_> {
    let ws: fn(&u8) -> bool = |b| b.is_ascii_whitespace();
    let non_empty: fn(&&[u8]) -> bool = |t| !t.is_empty();
    input.split(ws).filter(non_empty)
}

fn text<'a>(t: &mut Tokens<'a>) -> Result<&'a str, Error> {
    core::str::from_utf8(t.next().ok_or(Error)?).map_err(|_| Error)
}

fn float(t: &mut Tokens<'_>) -> Result<f64, Error> {
    Ok(f64::from_bits(
        u64::from_str_radix(text(t)?, 16).map_err(|_| Error)?,
    ))
}

fn int(t: &mut Tokens<'_>) -> Result<i64, Error> {
    text(t)?.parse().map_err(|_| Error)
}

/// A parameter struct from its bytes in hex (a `repr(C)` struct of the same layout on both
/// CPUs: little-endian, doubles aligned to 8).
fn params<P: Copy>(t: &mut Tokens<'_>) -> Result<P, Error> {
    let hex = t.next().ok_or(Error)?;
    let mut buf = [0u8; 4096];
    let n = size_of::<P>();
    if hex.len() != 2 * n || n > buf.len() {
        return Err(Error);
    }
    for (b, pair) in buf.iter_mut().zip(hex.chunks(2)) {
        let s = core::str::from_utf8(pair).map_err(|_| Error)?;
        *b = u8::from_str_radix(s, 16).map_err(|_| Error)?;
    }
    // SAFETY: `buf` holds `size_of::<P>()` bytes written by the host's C ABI for a `P`.
    Ok(unsafe { core::ptr::read_unaligned(buf.as_ptr() as *const P) })
}

/// One case: the f64 law on metre references, the f32 law on count references.
fn case<A: Law<f64>, B: Law<f32>, W: Write>(t: &mut Tokens<'_>, out: &mut W) -> Result<(), Error> {
    let a: A = params(t)?;
    let b: B = params(t)?;
    let (r0, c0, rc0, i0, f0) = (float(t)?, int(t)?, int(t)?, float(t)?, float(t)?);
    let mut sa = a.start(&Start {
        reference: Reference::Meters(r0),
        counts: c0,
        measured: None,
        integral: i0,
        friction_model: f0,
    })?;
    let mut sb = b.start(&Start {
        reference: Reference::Counts(rc0),
        counts: c0,
        measured: None,
        integral: f32::from_f64(i0),
        friction_model: f32::from_f64(f0),
    })?;
    let n = int(t)?;
    for _ in 0..n {
        let (r, c, rc, vff, aff) = (float(t)?, int(t)?, int(t)?, float(t)?, float(t)?);
        let u = update(&a, &mut sa, Reference::Meters(r), c, vff, aff);
        let (v32, a32) = (f32::from_f64(vff), f32::from_f64(aff));
        let v = update(&b, &mut sb, Reference::Counts(rc), c, v32, a32);
        writeln!(out, "{:016x} {:08x}", u.to_bits(), v.to_bits())?;
    }
    Ok(())
}

/// Replays every case of `input` into `out`.
pub fn run<W: Write>(input: &[u8], out: &mut W) -> Result<(), Error> {
    let mut t = tokens(input);
    while let Some(law) = t.next() {
        match law {
            b"pid" => case::<PidParams<f64>, PidParams<f32>, W>(&mut t, out)?,
            b"niasa" => case::<NiasaParams<f64>, NiasaParams<f32>, W>(&mut t, out)?,
            b"disturbance_observer" => {
                case::<DisturbanceObserverParams<f64>, DisturbanceObserverParams<f32>, W>(
                    &mut t, out,
                )?
            }
            b"dither" => case::<DitherParams<f64>, DitherParams<f32>, W>(&mut t, out)?,
            b"friction_observer" => {
                case::<FrictionObserverParams<f64>, FrictionObserverParams<f32>, W>(&mut t, out)?
            }
            b"friction_feedforward" => {
                case::<FrictionFeedforwardParams<f64>, FrictionFeedforwardParams<f32>, W>(
                    &mut t, out,
                )?
            }
            b"variable_gain" => {
                case::<VariableGainParams<f64>, VariableGainParams<f32>, W>(&mut t, out)?
            }
            b"npid" => case::<NpidParams<f64>, NpidParams<f32>, W>(&mut t, out)?,
            b"higs" => case::<HigsParams<f64>, HigsParams<f32>, W>(&mut t, out)?,
            b"reset_pid" => case::<ResetPidParams<f64>, ResetPidParams<f32>, W>(&mut t, out)?,
            b"impulsive" => case::<ImpulsiveParams<f64>, ImpulsiveParams<f32>, W>(&mut t, out)?,
            _ => return Err(Error),
        }
    }
    Ok(())
}
