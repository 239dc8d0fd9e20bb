//! The [`Law`](crate::Law) items that every law writes alike, written once: a law's base PID is
//! its field `pid`, its state's encoder memory and PID part are the state's fields `sensor` and
//! `pid`.

/// Inside `impl<T: Real> Law<T> for SomeParams<T>`:
///
/// * `law_parts!(SomeState)`: `type State = SomeState<T>`, `base`, `base_mut` (the field `pid`),
///   `sensor` and `pid` (the state's fields `sensor` and `pid`);
/// * `law_parts!(PidState, start)`: the same and `start`, the base PID's own (a law whose state
///   is a plain PID's);
/// * `law_parts!(@state SomeState)`: the state type, `sensor` and `pid` only (the PID itself,
///   whose base is itself).
macro_rules! law_parts {
    (@state $state:ident) => {
        type State = $state<T>;

        #[inline(always)]
        fn sensor(state: &mut $state<T>) -> &mut $crate::input::Sensor<T> {
            &mut state.sensor
        }

        #[inline(always)]
        fn pid(state: &$state<T>) -> &$crate::pid::PidCore<T> {
            &state.pid
        }
    };
    ($state:ident) => {
        law_parts!(@state $state);

        fn base(&self) -> &$crate::pid::PidParams<T> {
            &self.pid
        }

        fn base_mut(&mut self) -> &mut $crate::pid::PidParams<T> {
            &mut self.pid
        }
    };
    ($state:ident, start) => {
        law_parts!($state);

        fn start(&self, start: &$crate::Start<T>) -> $crate::Result<$state<T>> {
            $crate::Law::start(&self.pid, start)
        }
    };
}
