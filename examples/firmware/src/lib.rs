//! What the processor-in-the-loop firmwares share (`src/bin/pil.rs`, `src/bin/pil-faulty.rs`):
//! the MPS2 board's first UART, the SysTick timer, and the target's side of the PIL protocol
//! (`smcbench_ffi::pil`, docs/pil.md) around the C ABI's `smc_loop_init_f32` and
//! `smc_loop_update_f32`, the calls a C firmware makes.
#![no_std]

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::debug;
use smcbench_ffi::pil::{
    self, SMC_PIL_ERROR, SMC_PIL_HELLO, SMC_PIL_PARAMS, SMC_PIL_PARAMS_BYTES, SMC_PIL_QUIT,
    SMC_PIL_READY, SMC_PIL_STEP,
};
use smcbench_ffi::{SmcLoopF32, SmcParams, SMC_ERR_PARAM};

/// The CMSDK APB UART0 of the MPS2 boards (QEMU's `-serial`, the first one).
mod uart {
    const BASE: usize = 0x4000_4000;
    const DATA: *mut u32 = BASE as *mut u32;
    const STATE: *mut u32 = (BASE + 0x4) as *mut u32;
    const CTRL: *mut u32 = (BASE + 0x8) as *mut u32;
    const BAUDDIV: *mut u32 = (BASE + 0x10) as *mut u32;
    const TX_FULL: u32 = 1;
    const RX_FULL: u32 = 2;

    /// Transmit and receive on (the divisor is the smallest the UART accepts).
    pub fn init() {
        // SAFETY: the UART's registers, memory-mapped at BASE on the MPS2 boards
        unsafe {
            BAUDDIV.write_volatile(16);
            CTRL.write_volatile(0b11);
        }
    }

    /// One byte, waiting for it.
    pub fn read() -> u8 {
        // SAFETY: as in init
        unsafe {
            while STATE.read_volatile() & RX_FULL == 0 {}
            DATA.read_volatile() as u8
        }
    }

    /// Sends `bytes`, waiting for room.
    pub fn write(bytes: &[u8]) {
        for &b in bytes {
            // SAFETY: as in init
            unsafe {
                while STATE.read_volatile() & TX_FULL != 0 {}
                DATA.write_volatile(b as u32);
            }
        }
    }

    /// Fills `buf`.
    pub fn read_exact(buf: &mut [u8]) {
        for b in buf {
            *b = read();
        }
    }
}

/// What a deliberately faulty firmware does instead of answering (for the host's tests).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Answer the step (a correct firmware).
    None,
    /// Never answer: the host's deadline must stop the run.
    Silent,
    /// Answer a frame that is not a step.
    Garbage,
    /// Answer a step whose u_sm is NaN.
    NonFinite,
}

/// SysTick ticks (24-bit down-counter) elapsed between two reads.
fn ticks(start: u32, end: u32) -> u32 {
    start.wrapping_sub(end) & 0x00ff_ffff
}

/// The timer's ticks for a loop of exactly 2·`n` instructions (subs, bne): the hello's
/// calibration, from which the host converts ticks to instructions.
fn calibrate(n: u32) -> u32 {
    let c0 = SYST::get_current();
    // SAFETY: a register-only countdown loop, no memory or stack access
    unsafe {
        core::arch::asm!(
            "2:",
            "subs {0}, #1",
            "bne 2b",
            inout(reg) n => _,
            options(nomem, nostack)
        );
    }
    ticks(c0, SYST::get_current())
}

/// Serves the PIL protocol until the host quits (then exits QEMU with success); `fault`
/// chooses, from the parameters and the sample index, what to answer.
pub fn serve(fault: impl Fn(&SmcParams, u32) -> Fault) -> ! {
    uart::init();
    let Some(p) = cortex_m::Peripherals::take() else {
        exit(false)
    };
    let mut syst = p.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00ff_ffff);
    syst.clear_current();
    syst.enable_counter();

    const CAL: u32 = 100_000;
    uart::write(&[SMC_PIL_HELLO]);
    uart::write(&pil::hello_bytes(2 * CAL, calibrate(CAL)));

    let mut ctl = SmcLoopF32 {
        magic: 0,
        storage: [0; smcbench_ffi::SMC_LOOP_F32_WORDS],
    };
    let mut params = smcbench_ffi::paper_params();
    let mut k = 0u32;
    loop {
        match uart::read() {
            SMC_PIL_PARAMS => {
                let mut len = [0u8; 2];
                uart::read_exact(&mut len);
                let len = u16::from_le_bytes(len) as usize;
                let code = if len == SMC_PIL_PARAMS_BYTES {
                    let mut b = [0u8; SMC_PIL_PARAMS_BYTES];
                    uart::read_exact(&mut b);
                    params = pil::params_from_bytes(&b);
                    k = 0;
                    // SAFETY: both pointers are to live, writable/readable locals
                    unsafe { smcbench_ffi::smc_loop_init_f32(&mut ctl, &params) }
                } else {
                    for _ in 0..len {
                        uart::read();
                    }
                    SMC_ERR_PARAM
                };
                uart::write(&[SMC_PIL_READY]);
                uart::write(&code.to_le_bytes());
            }
            SMC_PIL_ERROR => {
                let mut e = [0u8; 4];
                uart::read_exact(&mut e);
                let e = f32::from_le_bytes(e);
                let t0 = SYST::get_current();
                // SAFETY: ctl is a live local (initialized or not: the call checks)
                let mut s = unsafe { smcbench_ffi::smc_loop_update_f32(&mut ctl, e) };
                let t = ticks(t0, SYST::get_current());
                match fault(&params, k) {
                    Fault::None => {}
                    Fault::Silent => loop {
                        cortex_m::asm::nop();
                    },
                    Fault::Garbage => {
                        uart::write(b"garbage!");
                        k += 1;
                        continue;
                    }
                    Fault::NonFinite => s.u_sm = f32::NAN,
                }
                uart::write(&[SMC_PIL_STEP]);
                uart::write(&pil::step_to_bytes(&s, t));
                k = k.wrapping_add(1);
            }
            SMC_PIL_QUIT => exit(true),
            // not a frame of the protocol: the host is not speaking it, stop
            _ => exit(false),
        }
    }
}

/// Stops QEMU (semihosting) with success or failure.
pub fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}
