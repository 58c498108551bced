//! A PIL firmware that fails on purpose at sample 100, for the tests of `smcbench pil`'s stop
//! paths: with a TSM it stops answering, with an SOSMC it answers garbage, with an ES-SOSMC
//! it answers a NaN u_sm; other kinds run correctly.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use smcbench_ffi::{SMC_KIND_ES_SOSMC, SMC_KIND_SOSMC, SMC_KIND_TSM};
use smcbench_firmware::{serve, Fault};

#[entry]
fn main() -> ! {
    serve(|p, k| match (p.kind, k) {
        (_, k) if k != 100 => Fault::None,
        (SMC_KIND_TSM, _) => Fault::Silent,
        (SMC_KIND_SOSMC, _) => Fault::Garbage,
        (SMC_KIND_ES_SOSMC, _) => Fault::NonFinite,
        _ => Fault::None,
    })
}
