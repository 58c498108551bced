//! The smallest complete no_std use of the core (docs/microcontroller.md).
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use smcbench_core::f32::{ControlLoop, EsSosmc, EsSosmcParams, EstimatorParams, Surface};

#[entry]
fn main() -> ! {
    // the paper's ES-SOSMC in single precision, validated once here
    let surface = Surface::terminal(1.2, 0.538, 3.28, 0.8).unwrap();
    let law = EsSosmc::new(EsSosmcParams::default(), surface).unwrap();
    let mut ctl = ControlLoop::new(EstimatorParams::default(), law).unwrap();
    let (mut x, mut v, dt) = (0.0f32, 0.0f32, 1e-4f32); // stand-in plant: 0.538 kg, 3.28 N/V
    for _ in 0..5000 {
        let step = ctl.update(x - 0.015); // the 10 kHz interrupt: e = x_meas - x_ref [m]
        v += dt * 3.28 * step.u_sm / 0.538;
        x += dt * v;
    }
    hprintln!("x = {} mm after 0.5 s", x * 1e3);
    let ok = (x - 0.015).abs() < 5e-4;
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
