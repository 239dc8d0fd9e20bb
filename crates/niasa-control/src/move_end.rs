//! The end-of-move detector (niasa-core's `control/move_end.rs`): a move ends at the first
//! sample at which the reference stops changing after it has moved, `r[k] == r[k-1] != r[k-2]`.

/// The two previous references (NaN before the run has them), as
/// [`Measurement::reference_key`](crate::Measurement::reference_key)s.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct MoveEnd {
    /// References of the two previous samples.
    pub refs: [f64; 2],
}

impl Default for MoveEnd {
    fn default() -> Self {
        Self {
            refs: [f64::NAN; 2],
        }
    }
}

impl MoveEnd {
    /// Whether a move ends at reference `key`; remembers it.
    #[inline(always)]
    pub fn update(&mut self, key: f64) -> bool {
        let ended = key == self.refs[0] && self.refs[0] != self.refs[1] && !self.refs[1].is_nan();
        self.refs = [key, self.refs[0]];
        ended
    }
}
