//! The embedded replay: firmware for QEMU's mps2-an386 (Cortex-M4F, semihosting) with the input
//! built in (`NIASA_REPLAY_INPUT` at build time), or a host program reading it from a file. With
//! the `cost` feature the firmware counts instructions per update instead (src/cost.rs).
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(all(target_os = "none", feature = "cost"))]
mod cost;
#[cfg(not(all(target_os = "none", feature = "cost")))]
mod replay;

#[cfg(target_os = "none")]
mod firmware {
    use core::fmt::Write;
    use cortex_m_rt::entry;
    use cortex_m_semihosting::{debug, hio};

    #[cfg(not(feature = "cost"))]
    static INPUT: &[u8] = include_bytes!(env!("NIASA_REPLAY_INPUT"));

    /// Semihosting stdout in 4 KiB writes (one host call per write).
    struct Buffered {
        out: hio::HostStream,
        buf: [u8; 4096],
        len: usize,
    }

    impl Buffered {
        fn flush(&mut self) -> core::fmt::Result {
            self.out
                .write_all(&self.buf[..self.len])
                .map_err(|_| core::fmt::Error)?;
            self.len = 0;
            Ok(())
        }
    }

    impl Write for Buffered {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            for &b in s.as_bytes() {
                if self.len == self.buf.len() {
                    self.flush()?;
                }
                self.buf[self.len] = b;
                self.len += 1;
            }
            Ok(())
        }
    }

    #[entry]
    fn main() -> ! {
        let ok = match hio::hstdout() {
            Ok(out) => {
                let mut w = Buffered {
                    out,
                    buf: [0; 4096],
                    len: 0,
                };
                #[cfg(not(feature = "cost"))]
                let ran = super::replay::run(INPUT, &mut w).is_ok();
                #[cfg(feature = "cost")]
                let ran = super::cost::run(&mut w).is_ok();
                ran && w.flush().is_ok()
            }
            Err(()) => false,
        };
        debug::exit(if ok {
            debug::EXIT_SUCCESS
        } else {
            debug::EXIT_FAILURE
        });
        loop {
            cortex_m::asm::wfi();
        }
    }

    #[panic_handler]
    fn panic(_: &core::panic::PanicInfo) -> ! {
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    }
}

#[cfg(not(target_os = "none"))]
fn main() -> std::process::ExitCode {
    let Some(path) = std::env::args_os().nth(1) else {
        eprintln!("usage: niasa-control-qemu INPUT");
        return std::process::ExitCode::FAILURE;
    };
    let input = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{}: {e}", path.to_string_lossy());
            return std::process::ExitCode::FAILURE;
        }
    };
    let mut out = String::new();
    match replay::run(&input, &mut out) {
        Ok(()) => {
            print!("{out}");
            std::process::ExitCode::SUCCESS
        }
        Err(_) => {
            eprintln!("niasa-control-qemu: malformed input or invalid parameters");
            std::process::ExitCode::FAILURE
        }
    }
}
