//! What a law reads at each sample, formed from the encoder's integer counts.
//!
//! Two forms, one per kind of reference:
//!
//! * [`Reference::Meters`]: the simulator's. The measured position is `counts · resolution`
//!   (m) (exactly niasa-core's quantised reading, `round(x / resolution) · resolution`), the
//!   error `reference - measured` (m) and the measured increment `measured - previous` (m), in
//!   that order: the f64 path reproduces niasa-core's arithmetic bit for bit.
//! * [`Reference::Counts`]: a drive's. The error `(reference - measured) · resolution` and the
//!   increment `(measured - previous) · resolution` are formed in integer counts before any
//!   float arithmetic, so 100 mm of travel at 61 pm (1.6e9 counts) loses nothing in f32.

use crate::Real;

/// The reference position at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference<T> {
    /// In metres (the simulator's form).
    Meters(T),
    /// In whole encoder counts (a drive's form).
    Counts(i64),
}

/// The encoder's memory: the previous reading, in counts and in metres.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct Sensor<T> {
    /// Previous measured position (counts).
    pub prev_counts: i64,
    /// Previous measured position (m).
    pub prev_measured: T,
}

/// One sample's input to a law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<T> {
    /// Position error `reference - measured` (m).
    pub error: T,
    /// Measured increment since the previous sample (m).
    pub step: T,
    /// The reference as a value whose equality is the reference's own (end-of-move
    /// detection): metres or counts, widened to f64 (exact for both).
    pub reference_key: f64,
    /// Measured position (m).
    pub measured: T,
    /// Measured position (counts).
    pub counts: i64,
    /// Whether the reference came in counts (a law forming differences of positions does so
    /// in integers then).
    pub in_counts: bool,
}

/// The measured position `counts · resolution` (m).
#[inline(always)]
pub fn position<T: Real>(counts: i64, resolution: T) -> T {
    T::from_i64(counts) * resolution
}

impl<T: Real> Sensor<T> {
    /// A sensor whose previous reading is `counts` at `resolution` (m).
    #[inline(always)]
    pub fn new(counts: i64, resolution: T) -> Self {
        Self {
            prev_counts: counts,
            prev_measured: position(counts, resolution),
        }
    }

    /// A sensor whose previous reading is `measured` (m) (the metre-fed form, no counts).
    #[inline(always)]
    pub fn at(measured: T) -> Self {
        Self {
            prev_counts: 0,
            prev_measured: measured,
        }
    }

    /// This sample's measurement for reference `reference` (m) and measured position
    /// `measured` (m), as niasa-core forms it from metres (a stage may have no encoder): the
    /// error `reference - measured`, the increment `measured - previous`, in that order (the
    /// same operations as [`Sensor::read`]'s metre form, bit for bit in f64). No counts: a law
    /// reads them only for a counts reference.
    #[inline(always)]
    pub fn read_meters(&mut self, reference: T, measured: T) -> Measurement<T> {
        let m = Measurement {
            error: reference - measured,
            step: measured - self.prev_measured,
            reference_key: reference.to_f64(),
            measured,
            counts: 0,
            in_counts: false,
        };
        self.prev_measured = measured;
        m
    }

    /// The error (m) at a first reading `counts` (no increment).
    #[inline(always)]
    pub fn error(reference: Reference<T>, counts: i64, resolution: T) -> T {
        match reference {
            Reference::Meters(r) => r - position(counts, resolution),
            Reference::Counts(r) => T::from_i64(r.wrapping_sub(counts)) * resolution,
        }
    }

    /// This sample's measurement for reference `reference` and reading `counts`; remembers the
    /// reading.
    #[inline(always)]
    pub fn read(&mut self, reference: Reference<T>, counts: i64, resolution: T) -> Measurement<T> {
        let m = match reference {
            Reference::Meters(r) => {
                let measured = position(counts, resolution);
                let m = Measurement {
                    error: r - measured,
                    step: measured - self.prev_measured,
                    reference_key: r.to_f64(),
                    measured,
                    counts,
                    in_counts: false,
                };
                self.prev_measured = measured;
                m
            }
            Reference::Counts(r) => {
                let measured = position(counts, resolution);
                let m = Measurement {
                    error: T::from_i64(r.wrapping_sub(counts)) * resolution,
                    step: T::from_i64(counts.wrapping_sub(self.prev_counts)) * resolution,
                    reference_key: r as f64,
                    measured,
                    counts,
                    in_counts: true,
                };
                self.prev_measured = measured;
                m
            }
        };
        self.prev_counts = counts;
        m
    }
}
