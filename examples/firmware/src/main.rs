//! The paper's ES-SOSMC loop (velocity estimator, terminal surface, stall detector, law) in
//! single precision on a Cortex-M4F, over a recorded error sequence.
//!
//! `errors.txt` is the error sequence e = x_meas − x_ref of a closed-loop run (the C example's
//! f32 run, one f32 as 8 hex digits of its bits per line). The firmware prints one line per
//! sample over semihosting, in the format of the host's replay (`e u_sm sigma w sigma_m branch
//! valid`), so run.sh can compare them byte for byte; then, on lines starting with `#`, the
//! SysTick counts of the update (QEMU `-icount shift=0` makes one instruction one virtual
//! nanosecond, and SysTick counts the 25 MHz CPU clock: one tick is 40 instructions).
#![no_std]
#![no_main]

use core::fmt::Write;
use core::hint::black_box;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use smcbench_core::controller::{ControlLoop, EsSosmc as EsSosmcG, Step};
use smcbench_core::{DetectorKind, EsSosmc, EsSosmcParams, EstimatorParams, Surface};

/// The ES-SOSMC loop alone (no dispatch over the other kinds): what a firmware would embed.
type Loop32 = ControlLoop<EsSosmcG<f32>, f32>;

static ERRORS: &str = include_str!("../errors.txt");

/// The paper's ES-SOSMC, built and validated in f64 as on the host, then rounded to f32 once.
fn paper_loop() -> Option<Loop32> {
    let law = EsSosmc::new(
        EsSosmcParams {
            detector: DetectorKind::Stall {
                window: 100,
                band: 5e-4,
            },
            ..EsSosmcParams::default()
        },
        Surface::terminal(1.2, 0.538, 3.28, 0.8).ok()?,
    )
    .ok()?;
    let estimator = EstimatorParams::default().cast::<f32>();
    ControlLoop::new(estimator, law.cast::<f32>().ok()?).ok()
}

/// One control update: the function whose size and instruction count are reported.
#[inline(never)]
#[no_mangle]
pub fn smc_update_f32(l: &mut Loop32, e: f32) -> Step<f32> {
    l.update(e)
}

fn hex(s: &str) -> Option<u32> {
    if s.len() != 8 {
        return None;
    }
    let mut v = 0u32;
    for c in s.bytes() {
        let d = (c as char).to_digit(16)?;
        v = (v << 4) | d;
    }
    Some(v)
}

fn errors() -> impl Iterator<Item = Option<f32>> {
    ERRORS
        .lines()
        .map(|l| hex(l.split_whitespace().next()?).map(f32::from_bits))
}

fn fail(out: &mut hio::HostStream, msg: &str) -> ! {
    let _ = writeln!(out, "# FAIL {msg}");
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// SysTick ticks (24-bit down-counter) elapsed between two reads.
fn ticks(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00ff_ffff
}

#[entry]
fn main() -> ! {
    let Ok(mut out) = hio::hstdout() else {
        debug::exit(debug::EXIT_FAILURE);
        halt()
    };
    let Some(mut ctl) = paper_loop() else {
        fail(&mut out, "the paper's loop does not build in f32")
    };
    let _ = writeln!(
        out,
        "# loop state: {} bytes",
        core::mem::size_of::<Loop32>()
    );

    // pass 1: every output, for the comparison with the host
    let mut n = 0u32;
    for e in errors() {
        let Some(e) = e else {
            fail(&mut out, "errors.txt: a line is not 8 hex digits")
        };
        let s = smc_update_f32(&mut ctl, e);
        let _ = writeln!(
            out,
            "{:08x} {:08x} {:08x} {:08x} {:08x} {} {}",
            e.to_bits(),
            s.u_sm.to_bits(),
            s.sigma.to_bits(),
            s.w.to_bits(),
            s.sigma_m.to_bits(),
            s.branch.code(),
            s.valid as i32
        );
        n += 1;
    }

    // pass 2: time the updates alone (errors decoded beforehand into a buffer)
    let Some(p) = cortex_m::Peripherals::take() else {
        fail(&mut out, "peripherals taken twice")
    };
    let mut syst = p.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00ff_ffff);
    syst.clear_current();
    syst.enable_counter();
    const N: usize = 2000;
    let mut buf = [0f32; N];
    for (b, e) in buf.iter_mut().zip(errors()) {
        *b = e.unwrap_or(0.0);
    }
    ctl.reset();
    // baseline: the same loop without the update
    let t0 = cortex_m::peripheral::SYST::get_current();
    for &e in buf.iter() {
        black_box(black_box(e) + 1.0);
    }
    let t1 = cortex_m::peripheral::SYST::get_current();
    let mut acc = 0u32;
    for &e in buf.iter() {
        let s = smc_update_f32(&mut ctl, black_box(e));
        acc = acc.wrapping_add(s.u_sm.to_bits());
    }
    let t2 = cortex_m::peripheral::SYST::get_current();
    black_box(acc);
    // the slowest single update (each one timed: ±1 tick, plus the two SysTick reads)
    ctl.reset();
    let mut worst = 0u32;
    for &e in buf.iter() {
        let a = cortex_m::peripheral::SYST::get_current();
        let s = smc_update_f32(&mut ctl, black_box(e));
        let b = cortex_m::peripheral::SYST::get_current();
        black_box(s);
        worst = worst.max(ticks(a, b));
    }
    // calibration: a loop of exactly 2 instructions (subs, bne) per iteration
    const CAL: u32 = 100_000;
    let c0 = cortex_m::peripheral::SYST::get_current();
    // SAFETY: a register-only countdown loop, no memory or stack access
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, #1",
            "bne 2b",
            inout(reg) CAL => _,
            options(nomem, nostack)
        );
    }
    let c1 = cortex_m::peripheral::SYST::get_current();
    let _ = writeln!(
        out,
        "# samples {n}; timed {N} updates: {} SysTick ticks, baseline loop {} ticks; slowest update {} ticks; calibration {} instructions: {} ticks",
        ticks(t1, t2),
        ticks(t0, t1),
        worst,
        2 * CAL,
        ticks(c0, c1)
    );
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Waits forever (after a semihosting exit QEMU has already stopped).
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
