//! The end-of-move detector the laws that act after a move share (dither, reset once per move,
//! impulsive control).
//!
//! A move ends at the first sample at which the reference stops changing after it has moved:
//! `r[k] == r[k-1] != r[k-2]`. The first two samples of a run never end a move.

/// Remembers the two previous references and reports each end of a move.
#[derive(Debug, Clone, Copy)]
pub struct MoveEnd {
    /// References of the two previous samples \[m\] (NaN before the run has them).
    refs: [f64; 2],
}

impl Default for MoveEnd {
    fn default() -> Self {
        Self {
            refs: [f64::NAN; 2],
        }
    }
}

impl MoveEnd {
    /// Whether a move ends at this sample's reference `reference` \[m\]; remembers it.
    #[inline(always)]
    pub fn update(&mut self, reference: f64) -> bool {
        let ended =
            reference == self.refs[0] && self.refs[0] != self.refs[1] && !self.refs[1].is_nan();
        self.refs = [reference, self.refs[0]];
        ended
    }
}
